#pragma once
// A whole sweep: check the output folder against the plan (resume, added points, conflicting
// base), run what is not done, store every finished run, keep the store up to date, stop cleanly
// on SIGINT/SIGTERM or at the wall-time limit. Rerunning the same command resumes.
#include <functional>
#include <iosfwd>
#include <string>

#include <memory>

#include "engine/common/exit_codes.hpp"
#include "sweeps/lock.hpp"
#include "sweeps/plan.hpp"
#include "sweeps/store.hpp"

namespace gds::sweep {

using gds::kExitInterrupted;  // engine/common/exit_codes.hpp

struct SweepOptions {
  std::string dir;
  int threads = 0;               // 0: all cores (omp_get_max_threads)
  bool force = false;            // run into a folder that holds another base scene
  bool retry_failed = false;     // rerun the runs stored as failed (after a fix of the scene or the code)
  double max_walltime_s = 0;     // 0: no limit
  std::string progress = "auto"; // auto, bar, lines, none
  std::string command;           // recorded in the folder's lock file (who holds it)
  double progress_every_s = 30;  // plain lines
  double rebuild_every_s = 2;    // store.h5 refresh while running
  long long stop_after = -1;     // testing: request a stop once this many runs are stored
  std::function<bool()> stop;    // an extra stop condition (tests)
  // MPI: this process's rank among `ranks`; rank 0 owns the folder and the store.
  int rank = 0, ranks = 1;
  std::function<std::size_t()> next_task;  // MPI: global task counter (fetch-and-add); empty: local
  std::function<void()> barrier;           // MPI barrier; empty: none
  std::function<void()> reset_tasks;       // MPI: the global task counter back to 0 (a refined sweep's next level)
  // Tests: a stand-in for the simulation. When set, a run is not settled nor simulated: its result
  // row is this function's, stored as a run file (write_synthetic_record) the store, the maps and
  // a resume read like any other. Called on worker threads; must be deterministic.
  std::function<RunRow(const PlannedRun&)> synthetic;
};

struct SweepReport {
  std::size_t total = 0, reused = 0, ran = 0, failed = 0, interrupted = 0, skipped = 0;
  bool complete = false;
  double wall_s = 0;
};

// Refuses a folder that holds a sweep of another base scene (unless force) or that is not a
// sweep folder; creates it and writes the plan, the base scene and the manifest.
void prepare_dir(const Plan& plan, const Paths& p, bool force);

// Creates the folder if needed (created = true) and takes its lock; throws FolderBusy when
// another process holds it.
std::unique_ptr<FolderLock> lock_sweep_folder(const std::string& dir, const std::string& command, bool& created);

SweepReport run_sweep(const Plan& plan, const SweepOptions& opt);

// `--dry-run`: the runs, their state in the folder, their count and the estimated cost.
void print_dry_run(const Plan& plan, const Paths& p, int threads, std::ostream& out);
// `gdsweep status DIR`. Returns the exit code.
int print_status(const Paths& p, bool digest, std::ostream& out);
// `gdsweep status DIR --runs`: every planned run with its state, eta, m/m_p, A_G/g and verdict.
void print_run_table(const Paths& p, std::ostream& out);
// What a finished sweep produced and where: the store, the per-run table, the maps and figures,
// Python access, and every failed run with its reason (printed at the end of `gdsweep sweep`).
void print_results_guide(const Paths& p, std::ostream& out);

// Nanoseconds per grain-step used for estimates: measured from the runs stored in the folder,
// else a default measured on the development machine.
double ns_per_grain_step(const Paths& p, const Manifest* m);

// Installs SIGINT/SIGTERM/SIGHUP handlers for the lifetime of the guard; a first signal requests a
// clean stop (runs checkpoint), a second one exits at once.
class SignalGuard {
 public:
  SignalGuard();
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;
};
bool stop_signalled();
int stop_signal_number();
void reset_stop_signal();

}  // namespace gds::sweep
