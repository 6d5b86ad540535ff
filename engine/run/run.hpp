#pragma once
// One run from a resolved scene to its result: settle (or reuse a settled state), drive through
// the transient and the measurement, watch for numerical blow-up, report progress.
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/system/placement.hpp"
#include "engine/run/recorder.hpp"
#include "engine/scene/scene.hpp"
#include "engine/twins/twins.hpp"

namespace gds {

enum class RunStatus {
  completed,        // ran its full duration
  converged_early,  // StopConfig early stop: eta and m/m_p converged, or (stop.when = "answer") the answer was known
  unstable,         // numerical blow-up detected (Failure says where and why); no fundamentals
  interrupted       // stopped on request after writing a checkpoint; resume to finish
};
const char* status_name(RunStatus s);

struct Failure {
  std::string reason;  // what was detected
  long long step = 0;  // driven step at which it was detected
  double time_s = 0;
  std::string hint;    // what would help (e.g. a safe dt)
};

struct Provenance {
  long long steps = 0;          // driven steps taken
  long long settle_steps = 0;
  double dt_s = 0;              // effective dt (after period alignment)
  double wall_time_s = 0;       // driven phase
  double settle_wall_time_s = 0;
  double ns_per_particle_step = 0;       // wall time of the driven phase per grain and step
  double cpu_time_s = 0;                 // CPU time of the run's thread (driven phase)
  double cpu_ns_per_particle_step = 0;   // the same per grain and step: robust on a busy machine
  int rebuilds = 0;
  double max_overlap_m = 0;     // over the driven phase
  bool settled_reused = false;
  long long resumed_from_step = -1;  // -1: not resumed from a checkpoint
  double pair_candidates_per_step = 0, contacts_per_step = 0;  // grain-grain, this session
};

struct EnergySummary {
  double work_F_J = 0, dissipated_J = 0, delta_E_J = 0, residual_J = 0;
  double relative_residual = 0;  // |residual| / max(dissipated, |work_F|)
};

struct RunResult {
  Scene scene;
  RunStatus status = RunStatus::completed;
  Failure failure;
  Fundamentals fundamentals;
  EnergySummary energy;
  std::vector<double> t;
  std::vector<Signal> recorded;
  std::array<std::vector<double>, kSignalCount> signals;
  std::vector<StrobeSample> strobe;
  Provenance provenance;
  SettledState settled;
  TwinResults twins;  // twins.pairs > 0: the twin runs (engine/twins/twins.hpp); else empty
  // Why the run stopped before its end (status converged_early): the answer stop's reason
  // (RunOptions::answer), or the early stop's; empty otherwise. Run file: /results attribute
  // stop_reason.
  std::string stop_reason;
  std::vector<std::array<double, 4>> period_sums;  // stop.when = "answer": Recorder::period_sums
  // Grain frames (record.particles, engine/output/particle_frames.hpp): the folder and how many were
  // written; empty when none were asked for.
  std::string particles_dir;
  long long particle_frames = 0;
  // RunOptions::keep_final_state and the run ended normally: its whole state at the end (a
  // continued run starts from it; the sweep stores it as /final_state).
  std::shared_ptr<const System> final_state;
};

// Steps between the drive loop's slower checks: the progress line, stop_requested, checkpoints by
// wall time.
inline constexpr long long kStopPollSteps = 4096;

// What the answer stop (stop.when = "answer", engine/MODEL.md §5.1) sees at a period boundary of
// the measurement window: the recorder (strobe section, signals, per-period integrals) and the
// twins' rows so far, read-only. The run is stopped right after the call when `stop` is set, so
// the run file holds exactly what was seen (the twins that had not finished are marked so).
struct AnswerView {
  const Scene& scene;
  const Recorder& recorder;
  const TwinResults* twins;  // null without twins
  long long period;          // drive period index k of this boundary (t = k T)
};
struct AnswerDecision {
  bool stop = false;
  std::string reason;  // stored as the run's stop_reason when it stops
};

struct RunOptions {
  bool progress = false;                 // progress line on stderr
  std::optional<SettledState> settled;   // reuse instead of settling (key must match)
  std::string label;                     // shown in progress lines

  // Checkpoints (engine/run/checkpoint.hpp). With a non-empty path the run writes its whole state
  // to `checkpoint_path + ".a"` / `".b"` alternately (each via a temporary file and a rename),
  // every `checkpoint_every_periods` drive periods and/or `checkpoint_every_wall_s` seconds of
  // wall time, and, if a valid checkpoint of the same scene exists there, resumes from it.
  // Resumed results are bit-identical to an uninterrupted run.
  std::string checkpoint_path;
  long long checkpoint_every_periods = 0;  // 0: not by period count
  double checkpoint_every_wall_s = 0;      // 0: not by wall time
  // Polled every kStopPollSteps steps (at step indices that are multiples of it); when it returns
  // true the run writes a checkpoint and returns with status `interrupted` (SIGINT/SIGTERM,
  // --max-walltime).
  std::function<bool()> stop_requested;
  // Called at the same polls with the fraction of the driven steps done (a resumed run counts its
  // earlier sessions' steps): a sweep's ETA counts the runs under way (sweeps/progress.hpp).
  std::function<void(double)> on_progress;

  // Continuation (sweeps/README.md "Continuation paths"): start from the final state of another
  // run (its scene may differ in the swept parameter) instead of a settled packing; `settled` is
  // then only recorded. A resumable checkpoint of this run takes precedence.
  std::shared_ptr<const System> start;
  bool keep_final_state = false;

  // Where the grain frames go when the scene asks for them (record.particles): a folder beside
  // the run file (gdsweep run: OUT.vtk for OUT.h5; a sweep: runs/ID.vtk). Empty: none are written.
  std::string particles_dir;

  // stop.when = "answer": called once per drive period inside the measurement window (never per
  // step), after the twins' rows of that boundary; returns whether the answer is known. The
  // engine does not decide it (the analysis does: analysis/answer.hpp, wired by the sweeps). Unset
  // with the stop on: the run goes to its end. Must be a pure function of what it sees, so that a
  // resumed run decides as an uninterrupted one.
  std::function<AnswerDecision(const AnswerView&)> answer;
};

// Puts `from`'s whole state (grains with their last forces, primary mass, neighbour lists, list
// bookkeeping) into `sys`, whose scene may differ from `from`'s in its parameters but not in its
// grains, and starts the drive clock at drive phase 0 where `from` ended (on a whole period):
// at `from`'s drive time when the drive frequency and dt are unchanged (the run then continues
// exactly as one longer run would), else at 0. When a parameter that enters the forces changed,
// the forces are evaluated anew under the new parameters. The energy account is reset.
// Throws std::runtime_error if `from` did not end on a whole drive period or holds other grains.
void continue_from(System& sys, const System& from);

RunResult run_scene(const Scene& scene, const RunOptions& options = {});

}  // namespace gds
