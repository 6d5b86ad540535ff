#include "sweeps/mpi.hpp"

#ifdef GDSWEEP_WITH_MPI
#include <mpi.h>

#include <cstdio>
#include <mutex>
#endif

namespace gds::sweep {

#ifdef GDSWEEP_WITH_MPI

struct MpiSession::Impl {
  MPI_Win win = MPI_WIN_NULL;
  long long* counter = nullptr;
  std::mutex m;  // MPI_THREAD_SERIALIZED: one thread in MPI at a time
};

MpiSession::MpiSession() {
  int init = 0;
  MPI_Initialized(&init);
  if (!init) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    owns_ = true;
    if (provided < MPI_THREAD_SERIALIZED) {
      std::fprintf(stderr, "gdsweep: the MPI library does not support MPI_THREAD_SERIALIZED; use --threads 1 per rank\n");
    }
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
}

MpiSession::~MpiSession() {
  if (impl_) {
    if (impl_->win != MPI_WIN_NULL) MPI_Win_free(&impl_->win);
    delete impl_;
  }
  if (owns_) MPI_Finalize();
}

void MpiSession::configure(SweepOptions& opt) {
  opt.rank = rank_;
  opt.ranks = ranks_;
  if (ranks_ <= 1) return;
  impl_ = new Impl;
  const MPI_Aint size = rank_ == 0 ? static_cast<MPI_Aint>(sizeof(long long)) : 0;
  MPI_Win_allocate(size, sizeof(long long), MPI_INFO_NULL, MPI_COMM_WORLD, &impl_->counter, &impl_->win);
  if (rank_ == 0) {
    MPI_Win_lock(MPI_LOCK_EXCLUSIVE, 0, 0, impl_->win);
    *impl_->counter = 0;
    MPI_Win_unlock(0, impl_->win);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  Impl* impl = impl_;
  opt.next_task = [impl]() -> std::size_t {
    std::lock_guard<std::mutex> l(impl->m);
    const long long one = 1;
    long long got = 0;
    MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, impl->win);
    MPI_Fetch_and_op(&one, &got, MPI_LONG_LONG, 0, 0, MPI_SUM, impl->win);
    MPI_Win_unlock(0, impl->win);
    return static_cast<std::size_t>(got);
  };
  opt.reset_tasks = [impl, root = rank_ == 0] {
    if (!root) return;  // (called between two levels: no rank takes a task until the next level's first barrier)
    std::lock_guard<std::mutex> l(impl->m);
    const long long zero = 0;
    long long old = 0;
    MPI_Win_lock(MPI_LOCK_EXCLUSIVE, 0, 0, impl->win);
    MPI_Fetch_and_op(&zero, &old, MPI_LONG_LONG, 0, 0, MPI_REPLACE, impl->win);
    MPI_Win_unlock(0, impl->win);
  };
  opt.barrier = [impl] {
    std::lock_guard<std::mutex> l(impl->m);
    MPI_Barrier(MPI_COMM_WORLD);
  };
}

bool MpiSession::built_with_mpi() { return true; }

#else

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;
void MpiSession::configure(SweepOptions& opt) {
  opt.rank = 0;
  opt.ranks = 1;
}
bool MpiSession::built_with_mpi() { return false; }

#endif

}  // namespace gds::sweep
