#include "engine/run/run.hpp"

#include <unistd.h>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <sstream>

#include "engine/run/checkpoint.hpp"
#include "engine/output/particle_frames.hpp"
#include "engine/system/stability.hpp"
#include "engine/twins/twins.hpp"
#include "engine/common/input_error.hpp"
#include "engine/run/progress.hpp"
#include "engine/scene/scene_io.hpp"

namespace gds {

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::completed: return "completed";
    case RunStatus::converged_early: return "converged_early";
    case RunStatus::unstable: return "unstable";
    case RunStatus::interrupted: return "interrupted";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Whether two scenes give the same forces for the same state (they may differ in their time
// protocol, records, checks and twins, and in the neighbour-list skins, which change no force).
bool same_forces(const Scene& a, const Scene& b) {
  Scene x = a;
  x.name = b.name;
  x.time = b.time;
  x.record = b.record;
  x.stop = b.stop;
  x.checks = b.checks;
  x.twins = b.twins;
  return scene_identity_text(x) == scene_identity_text(b);
}

bool same_skins(const Scene& a, const Scene& b) {
  return a.neighbor.skin_m == b.neighbor.skin_m && a.neighbor.inner_skin_m == b.neighbor.inner_skin_m;
}

}  // namespace

void continue_from(System& sys, const System& from) {
  const long long spp = steps_per_period(from.scene());
  if (spp <= 0 || from.step_index() % spp != 0)
    throw std::runtime_error("the predecessor's final state is not on a whole drive period (step " + std::to_string(from.step_index()) +
                             ", " + std::to_string(spp) + " steps per period): a continued run cannot start at drive phase 0");
  if (from.grains().size() != sys.scene().particles.count)
    throw std::runtime_error("the predecessor holds " + std::to_string(from.grains().size()) + " grains, this run " +
                             std::to_string(sys.scene().particles.count));
  sys.grains() = from.grains();
  sys.cavity() = from.cavity();
  sys.restore_internals(from.lists(), from.forces(), from.displacement_bound(), from.rebuild_count());
  const bool same_clock = sys.dt() == from.dt() && sys.scene().drive.frequency_Hz == from.scene().drive.frequency_Hz;
  sys.set_clock(same_clock ? from.time() : 0.0, 0);
  if (!same_forces(sys.scene(), from.scene())) sys.refresh();
  // Lists built with other skins would be trusted under this run's rebuild criterion: they are
  // rebuilt here (the forces stand, since the skins change none).
  else if (!same_skins(sys.scene(), from.scene())) sys.rebuild_neighbors();
  sys.reset_energy_account();
}

namespace {

// One run's moving parts: the System, its Recorder, its twin runs and its grain frames (none
// when off).
struct RunParts {
  std::unique_ptr<System> sys;
  std::unique_ptr<Recorder> rec;
  std::unique_ptr<TwinRuns> twins;
  std::unique_ptr<ParticleWriter> frames;
  RunParts(const Scene& scene, const std::string& particles_dir)
      : sys(std::make_unique<System>(scene)),
        rec(std::make_unique<Recorder>(scene, *sys)),
        twins(scene.twins.pairs > 0 ? std::make_unique<TwinRuns>(scene) : nullptr),
        frames(scene.record.particles.mode != ParticleFrames::off && !particles_dir.empty()
                   ? std::make_unique<ParticleWriter>(scene, sys->dt(), particles_dir)
                   : nullptr) {}
  // The records of the state at a start: the first sample, stroboscopic point and frame.
  void record_start() {
    rec->after_step(*sys);
    if (frames) {
      frames->start();
      frames->after_step(*sys);
    }
  }
};

CavityMotion motion_of(const Scene& scene) {
  return scene.drive.mode == DriveMode::spring_mass ? CavityMotion::spring_mass : CavityMotion::prescribed;
}

// Restores the newest valid checkpoint, if any; returns whether the run resumed.
bool resume_from_checkpoint(const Scene& scene, const RunOptions& opt, Checkpointer& ckpt, RunParts& parts, RunResult& res, RunLoopState& loop) {
  if (!ckpt.enabled()) return false;
  std::vector<ParticleFrame> frames;
  const auto from = ckpt.restore(*parts.sys, *parts.rec, res.settled, loop, parts.twins.get(), parts.frames ? &frames : nullptr);
  if (!from) {
    parts = RunParts(scene, opt.particles_dir);  // a failed restore may have left partial state: start clean
    return false;
  }
  if (parts.frames) parts.frames->resume(std::move(frames));
  res.provenance.resumed_from_step = from->step;
  parts.sys->set_motion(motion_of(scene));
  return true;
}

// A continued run: starts from its predecessor's final state.
void start_from_predecessor(const Scene& scene, const RunOptions& opt, RunParts& parts, RunResult& res, RunLoopState& loop) {
  if (opt.settled) res.settled = *opt.settled;  // the packing the path started from (recorded)
  loop.settled_reused = true;
  parts.sys->set_motion(motion_of(scene));
  continue_from(*parts.sys, *opt.start);
  parts.record_start();  // first sample, stroboscopic point and frame at drive phase 0
}

// Settles (or takes the settled packing given) and starts the drive at t = 0. Returns false when
// settling failed: `res` is then the finished result, stored as a failed run (why, what would help).
bool settle_and_start(const Scene& scene, const RunOptions& opt, RunParts& parts, RunResult& res, RunLoopState& loop) {
  const auto t_settle = Clock::now();
  if (opt.settled) {
    if (opt.settled->key != settle_key(scene))
      throw InputError("settled state", "(given)", "was made for another scene: geometry, grains, contact law, gravity, settle dt or seed differ");
    res.settled = *opt.settled;
    loop.settled_reused = true;
  } else {
    res.settled = settle(scene, opt.progress && isatty(STDERR_FILENO) == 1);
  }
  loop.settle_wall_time_s = seconds_since(t_settle);
  if (!res.settled.failure.empty()) {  // (a settled state given in the options has none)
    res.status = RunStatus::unstable;
    res.failure = {"settling: " + res.settled.failure, 0, 0.0, res.settled.hint};
    res.provenance.settle_wall_time_s = loop.settle_wall_time_s;
    res.provenance.settle_steps = res.settled.settle_steps;
    res.provenance.dt_s = parts.sys->dt();
    res.recorded = scene.record.signals;
    if (parts.twins) {
      parts.twins->finish("not run: settling failed");
      res.twins = parts.twins->results();
    }
    return false;
  }
  System& sys = *parts.sys;
  sys.set_motion(motion_of(scene));
  sys.cavity() = sys.initial_cavity();
  sys.set_clock(0.0, 0);
  load_settled(sys, res.settled);
  sys.refresh();
  sys.reset_energy_account();
  parts.record_start();  // t = 0: first sample, stroboscopic point and frame
  return true;
}

// Steps between checkpoints by drive period count (0: none by count).
long long checkpoint_interval_steps(const Scene& scene, const RunOptions& opt, double dt) {
  if (opt.checkpoint_every_periods <= 0) return 0;
  const long long spp = steps_per_period(scene);
  return opt.checkpoint_every_periods * (spp > 0 ? spp : std::llround(1.0 / (scene.drive.frequency_Hz * dt)));
}

// This session's clocks (a resumed run adds its earlier sessions' wall time).
struct Session {
  Clock::time_point t0 = Clock::now();
  double cpu0 = thread_cpu_s();
  double wall_before = 0;  // wall time of the earlier sessions
};

struct DriveEnd {
  std::string failure;  // why the run went unstable; empty if it did not
  bool interrupted = false;
  bool answered = false;    // stop.when = "answer": the answer was known (reason below)
  std::string stop_reason;
};

// The drive loop: steps until the end or early convergence, watching stability, writing
// checkpoints and polling for a stop request.
DriveEnd drive(const Scene& scene, const RunOptions& opt, RunParts& parts, Checkpointer& ckpt, const SettledState& settled,
               RunLoopState& loop, StabilityWatch& watch, const Session& session) {
  System& sys = *parts.sys;
  Recorder& rec = *parts.rec;
  const std::string label = opt.label.empty() ? scene.name : opt.label;
  Progress progress(opt.progress ? "auto" : "none", 10.0);
  const long long total = rec.total_steps();
  auto show_progress = [&](bool force) {
    progress.update(
        [&] {
          const double el = seconds_since(session.t0);
          const long long n = sys.step_index();
          const double rate = n / std::max(el, 1e-9);
          const double eta = (total - n) / std::max(rate, 1e-9);
          char buf[256];
          std::snprintf(buf, sizeof buf, "[%s] t = %.3f / %.3f s (%3.0f%%)  %.3g steps/s  ETA %.0f s", label.c_str(), sys.time(), total * sys.dt(),
                        100.0 * n / std::max(total, 1LL), rate, eta);
          return std::string(buf);
        },
        force);
  };
  const long long check_every = scene.checks.check_interval_steps;
  const long long ckpt_steps = checkpoint_interval_steps(scene, opt, sys.dt());
  const bool track = scene.record.energy_balance;
  auto last_ckpt = session.t0;
  auto save = [&] {
    loop.wall_time_s = session.wall_before + seconds_since(session.t0);
    if (parts.frames) parts.frames->flush();  // the .pvd files list what the checkpoint lists
    ckpt.write(sys, rec, settled, loop, parts.twins.get(), parts.frames ? &parts.frames->frames() : nullptr);
    last_ckpt = Clock::now();
  };
  DriveEnd end;
  const long long spp = steps_per_period(scene);
  const bool ask = scene.stop.when == StopWhen::answer && opt.answer && spp > 0;
  const long long ask_from = rec.measure_start_step(), ask_to = rec.measure_end_step();
  while (sys.step_index() < total && !rec.converged()) {
    sys.step_leaving_kick(track);
    rec.after_step(sys);
    if (parts.frames) parts.frames->after_step(sys);
    if (parts.twins) parts.twins->after_main_step(sys, track);
    loop.max_overlap_m = std::max(loop.max_overlap_m, sys.forces().max_overlap_m);
    end.failure = watch.every_step();
    const long long n = sys.step_index();
    if (end.failure.empty() && n % check_every == 0) end.failure = watch.periodic();
    if (!end.failure.empty()) break;
    if (ask && n % spp == 0 && n > ask_from && n <= ask_to && n < total) {  // once per measured period, before the end
      AnswerDecision d = opt.answer(AnswerView{scene, rec, parts.twins ? &parts.twins->results() : nullptr, n / spp});
      if (d.stop) {
        end.answered = true;
        end.stop_reason = std::move(d.reason);
        break;
      }
    }
    if (ckpt.enabled() && ckpt_steps > 0 && n % ckpt_steps == 0 && n < total) save();
    if (n % kStopPollSteps == 0) {  // the slower checks
      show_progress(false);
      if (opt.on_progress) opt.on_progress(static_cast<double>(n) / static_cast<double>(std::max(total, 1LL)));
      if (opt.stop_requested && opt.stop_requested()) {
        end.interrupted = true;
        if (ckpt.enabled()) save();
        break;
      }
      if (ckpt.enabled() && opt.checkpoint_every_wall_s > 0 && seconds_since(last_ckpt) >= opt.checkpoint_every_wall_s) save();
    }
  }
  if (end.failure.empty() && !end.interrupted) end.failure = watch.periodic();  // the final state is checked too
  show_progress(true);
  progress.finish();
  return end;
}

void fill_provenance(const System& sys, const RunLoopState& loop, const Session& session, RunResult& res) {
  auto& p = res.provenance;
  p.steps = sys.step_index();
  p.dt_s = sys.dt();
  p.wall_time_s = session.wall_before + seconds_since(session.t0);
  p.settle_wall_time_s = loop.settle_wall_time_s;
  p.settle_steps = res.settled.settle_steps;
  p.settled_reused = loop.settled_reused;
  const double session_steps = static_cast<double>(std::max(p.steps - std::max(p.resumed_from_step, 0LL), 1LL));
  const double grains_n = std::max(sys.grains().size(), 1);
  p.ns_per_particle_step = 1e9 * seconds_since(session.t0) / (session_steps * grains_n);
  p.cpu_time_s = thread_cpu_s() - session.cpu0;
  p.cpu_ns_per_particle_step = 1e9 * p.cpu_time_s / (session_steps * grains_n);
  p.rebuilds = sys.rebuild_count();
  p.pair_candidates_per_step = static_cast<double>(sys.pair_candidates()) / session_steps;
  p.contacts_per_step = static_cast<double>(sys.pair_contacts()) / session_steps;
  p.max_overlap_m = loop.max_overlap_m;
}

void fill_energy(const System& sys, EnergySummary& es) {
  const auto& e = sys.energy();
  es.work_F_J = e.work_F;
  es.dissipated_J = e.dissipated;
  es.delta_E_J = sys.device_energy() - e.E0;
  es.residual_J = es.work_F_J - es.delta_E_J - es.dissipated_J;
  es.relative_residual = std::abs(es.residual_J) / std::max({es.dissipated_J, std::abs(es.work_F_J), 1e-300});
}

// The twins stop with the main run: says why each one that had not finished did not.
void finish_twins(const System& sys, const Recorder& rec, const DriveEnd& end, TwinRuns& twins) {
  const std::string at = " at step " + std::to_string(sys.step_index()) + ", before this twin finished";
  if (end.interrupted) twins.finish("pending: the run was interrupted" + at + " (resume it from its checkpoint)");
  else if (!end.failure.empty()) twins.finish("not completed: the main run went unstable" + at);
  else if (rec.converged()) twins.finish("not completed: the main run stopped early (stop.early_stop)" + at);
  else if (end.answered) twins.finish("not completed: the main run stopped once the answer was known (stop.when = \"answer\")" + at);
  else twins.finish("not completed: the main run ended" + at);
}

// Status, measured quantities and records of a run that was driven.
void fill_result(const Scene& scene, const RunOptions& opt, const RunParts& parts, const DriveEnd& end, const StabilityWatch& watch,
                 RunResult& res) {
  const System& sys = *parts.sys;
  const Recorder& rec = *parts.rec;
  if (end.interrupted) {
    res.status = RunStatus::interrupted;
  } else if (!end.failure.empty()) {
    res.status = RunStatus::unstable;
    res.failure = {end.failure, sys.step_index(), sys.time(), watch.hint()};
  } else {
    res.status = rec.converged() || end.answered ? RunStatus::converged_early : RunStatus::completed;
    res.fundamentals = rec.fundamentals();
    if (end.answered) res.stop_reason = end.stop_reason;
  }
  if (scene.record.energy_balance) fill_energy(sys, res.energy);
  if (parts.twins) {
    finish_twins(sys, rec, end, *parts.twins);
    res.twins = parts.twins->results();
  }
  if (opt.keep_final_state && !end.interrupted && end.failure.empty()) res.final_state = std::make_shared<const System>(sys);
  if (parts.frames) {  // (an interrupted run's frames up to its checkpoint are listed already)
    parts.frames->flush();
    res.particles_dir = parts.frames->dir();
    res.particle_frames = static_cast<long long>(parts.frames->frames().size());
  }
  res.t = rec.time();
  res.recorded = scene.record.signals;
  res.signals = rec.all_signals();
  res.strobe = rec.strobe();
  res.period_sums = rec.period_sums();
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& opt) {
  RunResult res;
  res.scene = scene;
  RunLoopState loop;
  Checkpointer ckpt(opt.checkpoint_path);
  RunParts parts(scene, opt.particles_dir);
  // A resumable checkpoint comes first, then a predecessor's state, then a settled packing.
  if (!resume_from_checkpoint(scene, opt, ckpt, parts, res, loop)) {
    if (opt.start) start_from_predecessor(scene, opt, parts, res, loop);
    else if (!settle_and_start(scene, opt, parts, res, loop)) return res;
  }
  StabilityWatch watch(scene, *parts.sys);
  Session session;
  session.wall_before = loop.wall_time_s;
  const DriveEnd end = drive(scene, opt, parts, ckpt, res.settled, loop, watch, session);
  fill_provenance(*parts.sys, loop, session, res);
  fill_result(scene, opt, parts, end, watch, res);
  return res;
}

}  // namespace gds
