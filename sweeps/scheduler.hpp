#pragma once
// The sweep scheduler: independent single-threaded runs spread over OpenMP threads with a
// dynamic schedule, the longest expected first; every outcome is handed to one writer thread
// (HDF5 is written from that thread only). Results do not depend on the thread count: each run
// is serial and deterministic, and a settled packing is computed once per key.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "engine/system/placement.hpp"
#include "engine/run/run.hpp"
#include "sweeps/run_columns.hpp"

namespace gds::sweep {

// What a worker hands to the writer.
struct Outcome {
  std::size_t index = 0;  // into the plan's runs
  enum class Kind { result, failed, interrupted } kind = Kind::result;
  RunResult result;       // Kind::result: completed, converged_early or unstable
  std::string status;     // Kind::failed: "invalid" or "error"
  std::string reason;
  std::shared_ptr<const SettledState> new_settled;  // settled by this run's worker: persist it
  std::optional<RunRow> synthetic;                  // SweepOptions::synthetic's row (tests): stored as it is
};

// Indices of `cost` sorted by decreasing cost, ties in index order.
std::vector<std::size_t> longest_first(const std::vector<double>& cost);

struct ScheduleHooks {
  std::function<bool()> stop;        // checked before each task: once true, the rest are skipped
  std::function<void()> tick;        // on the writer thread, about every tick_s
  double tick_s = 0.5;
};

// Runs work(i) for every i in `order` on `threads` threads (OpenMP, schedule(dynamic, 1), so
// tasks start in `order`) and passes every outcome to `sink` on one writer thread, in
// completion order. Returns the number of tasks skipped because stop() became true. An
// exception thrown by `sink` stops the schedule and is rethrown here.
std::size_t run_parallel(const std::vector<std::size_t>& order, int threads, const std::function<Outcome(std::size_t)>& work,
                         const std::function<void(Outcome&&)>& sink, const ScheduleHooks& hooks = {});

// A task that hands on several outcomes (a continuation path: one per point, as each finishes).
using Emit = std::function<void(Outcome&&)>;
using MultiWork = std::function<void(std::size_t, const Emit&)>;
// run_parallel for such tasks; with `next_task` (MPI), tasks are taken from it as below.
std::size_t run_tasks(const std::vector<std::size_t>& order, int threads, const MultiWork& work, const std::function<void(Outcome&&)>& sink,
                      const ScheduleHooks& hooks, const std::function<std::size_t()>& next_task = {});

// The same with tasks taken from `next_task()` (a counter shared by several processes, MPI):
// each thread takes k = next_task() and runs order[k] until k >= order.size().
std::size_t run_parallel_global(const std::vector<std::size_t>& order, int threads, const std::function<Outcome(std::size_t)>& work,
                                const std::function<void(Outcome&&)>& sink, const ScheduleHooks& hooks,
                                const std::function<std::size_t()>& next_task);

// Settled packings shared by runs with the same settle_key: computed once (the first worker
// that needs one settles; others wait for it), or preloaded from the sweep folder.
class SettledCache {
 public:
  void preload(const SettledState& st);
  // The packing for this scene; `fresh` tells whether this call computed it. Throws
  // std::runtime_error (with the settling failure) if settling failed, for every caller.
  std::shared_ptr<const SettledState> get(const Scene& scene, bool& fresh);
  bool has(std::uint64_t key);

 private:
  struct Entry {
    std::once_flag once;
    std::shared_ptr<const SettledState> state;
    std::string error;
  };
  std::mutex m_;
  std::map<std::uint64_t, std::shared_ptr<Entry>> entries_;
};

}  // namespace gds::sweep
