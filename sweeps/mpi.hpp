#pragma once
// Optional MPI distribution (-DGDSWEEP_MPI=ON): `mpirun -np K gdsweep sweep PLAN -o DIR` runs
// the same task list on every rank; a global counter on rank 0 (MPI one-sided fetch-and-add)
// hands out the tasks in longest-first order to every thread of every rank, each rank writes
// its own run files (temporary file + rename, on the shared folder) and rank 0 prepares the
// folder and builds the store. Without MPI (or without mpirun) it is a one-rank session.
#include "sweeps/sweep.hpp"

namespace gds::sweep {

class MpiSession {
 public:
  MpiSession();   // MPI_Init_thread when built with MPI and started by mpirun
  ~MpiSession();  // MPI_Finalize
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  // Sets rank, ranks, next_task and barrier in the options (no-op for one rank).
  void configure(SweepOptions& opt);
  static bool built_with_mpi();

 private:
  int rank_ = 0, ranks_ = 1;
  bool owns_ = false;
  struct Impl;
  Impl* impl_ = nullptr;
};

}  // namespace gds::sweep
