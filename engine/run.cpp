#include "engine/run.hpp"

#include <unistd.h>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <sstream>

#include "engine/checkpoint.hpp"
#include "engine/stability.hpp"
#include "engine/twins.hpp"
#include "engine/input_error.hpp"
#include "engine/progress.hpp"
#include "engine/scene_io.hpp"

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

}  // namespace

namespace {

// Whether two scenes give the same forces for the same state (they may differ in their time
// protocol, records, checks and twins).
bool same_forces(const Scene& a, const Scene& b) {
  Scene x = a;
  x.name = b.name;
  x.time = b.time;
  x.record = b.record;
  x.stop = b.stop;
  x.checks = b.checks;
  x.twins = b.twins;
  return scene_to_toml(x) == scene_to_toml(b);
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
  sys.restore_internals(from.lists(), from.near_lists(), from.forces(), from.displacement_bound(), from.near_displacement_bound(),
                        from.rebuild_count());
  const bool same_clock = sys.dt() == from.dt() && sys.scene().drive.frequency_Hz == from.scene().drive.frequency_Hz;
  sys.set_clock(same_clock ? from.time() : 0.0, 0);
  if (!same_forces(sys.scene(), from.scene())) sys.refresh();
  sys.reset_energy_account();
}

RunResult run_scene(const Scene& scene, const RunOptions& opt) {
  RunResult res;
  res.scene = scene;
  RunLoopState loop;
  Checkpointer ckpt(opt.checkpoint_path);
  auto sys = std::make_unique<System>(scene);
  auto rec = std::make_unique<Recorder>(scene, *sys);
  // Twin runs: another System (or several) stepped beside this one; nothing at all when off.
  auto make_twins = [&] { return scene.twins.pairs > 0 ? std::make_unique<TwinRuns>(scene) : nullptr; };
  std::unique_ptr<TwinRuns> twins = make_twins();

  bool resumed = false;
  if (ckpt.enabled()) {
    const auto from = ckpt.restore(*sys, *rec, res.settled, loop, twins.get());
    resumed = from.has_value();
    if (resumed) res.provenance.resumed_from_step = from->step;
    if (!resumed) {  // a failed restore may have left partial state: start clean
      sys = std::make_unique<System>(scene);
      rec = std::make_unique<Recorder>(scene, *sys);
      twins = make_twins();
    }
  }
  if (!resumed && opt.start) {
    if (opt.settled) res.settled = *opt.settled;  // the packing the path started from (recorded)
    loop.settled_reused = true;
    sys->set_motion(scene.drive.mode == DriveMode::spring_mass ? CavityMotion::spring_mass : CavityMotion::prescribed);
    continue_from(*sys, *opt.start);
    rec->after_step(*sys);  // first sample and stroboscopic point at drive phase 0
  } else if (!resumed) {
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
    if (!res.settled.failure.empty()) {  // (a settled state given in the options has none)  // stored as a failed run: why, and what would help
      res.status = RunStatus::unstable;
      res.failure = {"settling: " + res.settled.failure, 0, 0.0, res.settled.hint};
      res.provenance.settle_wall_time_s = loop.settle_wall_time_s;
      res.provenance.settle_steps = res.settled.settle_steps;
      res.provenance.dt_s = sys->dt();
      res.recorded = scene.record.signals;
      if (twins) {
        twins->finish("not run: settling failed");
        res.twins = twins->results();
      }
      return res;
    }
    sys->set_motion(scene.drive.mode == DriveMode::spring_mass ? CavityMotion::spring_mass : CavityMotion::prescribed);
    sys->cavity() = sys->initial_cavity();
    sys->set_clock(0.0, 0);
    load_settled(*sys, res.settled);
    sys->refresh();
    sys->reset_energy_account();
    rec->after_step(*sys);  // t = 0: first sample and stroboscopic point
  } else {
    sys->set_motion(scene.drive.mode == DriveMode::spring_mass ? CavityMotion::spring_mass : CavityMotion::prescribed);
  }

  StabilityWatch watch(scene, *sys);
  const std::string label = opt.label.empty() ? scene.name : opt.label;
  Progress progress(opt.progress ? "auto" : "none", 10.0);
  const long long total = rec->total_steps();
  const long long check_every = scene.checks.check_interval_steps;
  const long long spp = steps_per_period(scene);
  const long long ckpt_steps = opt.checkpoint_every_periods > 0
                                   ? opt.checkpoint_every_periods * (spp > 0 ? spp : std::llround(1.0 / (scene.drive.frequency_Hz * sys->dt())))
                                   : 0;
  const bool track = scene.record.energy_balance;
  const auto t0 = Clock::now();
  const double cpu0 = thread_cpu_s();
  auto show_progress = [&](bool force) {
    progress.update(
        [&] {
          const double el = seconds_since(t0);
          const long long n = sys->step_index();
          const double rate = n / std::max(el, 1e-9);
          const double eta = (total - n) / std::max(rate, 1e-9);
          char buf[256];
          std::snprintf(buf, sizeof buf, "[%s] t = %.3f / %.3f s (%3.0f%%)  %.3g steps/s  ETA %.0f s", label.c_str(), sys->time(), total * sys->dt(),
                        100.0 * n / std::max(total, 1LL), rate, eta);
          return std::string(buf);
        },
        force);
  };
  auto last_ckpt = t0;
  const double wall_before = loop.wall_time_s;
  auto save = [&] {
    loop.wall_time_s = wall_before + seconds_since(t0);
    ckpt.write(*sys, *rec, res.settled, loop, twins.get());
    last_ckpt = Clock::now();
  };
  std::string failure;
  bool interrupted = false;
  while (sys->step_index() < total && !rec->converged()) {
    sys->step(track);
    rec->after_step(*sys);
    if (twins) twins->after_main_step(*sys, track);
    loop.max_overlap_m = std::max(loop.max_overlap_m, sys->forces().max_overlap_m);
    failure = watch.every_step();
    const long long n = sys->step_index();
    if (failure.empty() && n % check_every == 0) failure = watch.periodic();
    if (!failure.empty()) break;
    if (ckpt.enabled() && ckpt_steps > 0 && n % ckpt_steps == 0 && n < total) save();
    if ((n & 4095) == 0) {
      show_progress(false);
      if (opt.stop_requested && opt.stop_requested()) {
        interrupted = true;
        if (ckpt.enabled()) save();
        break;
      }
      if (ckpt.enabled() && opt.checkpoint_every_wall_s > 0 && seconds_since(last_ckpt) >= opt.checkpoint_every_wall_s) save();
    }
  }
  if (failure.empty() && !interrupted) failure = watch.periodic();  // the final state is checked too
  show_progress(true);
  progress.finish();

  auto& p = res.provenance;
  p.steps = sys->step_index();
  p.dt_s = sys->dt();
  p.wall_time_s = wall_before + seconds_since(t0);
  p.settle_wall_time_s = loop.settle_wall_time_s;
  p.settle_steps = res.settled.settle_steps;
  p.settled_reused = loop.settled_reused;
  const double session_steps_n = static_cast<double>(std::max(p.steps - std::max(p.resumed_from_step, 0LL), 1LL));
  const double grains_n = std::max(sys->grains().size(), 1);
  p.ns_per_particle_step = 1e9 * seconds_since(t0) / (session_steps_n * grains_n);
  p.cpu_time_s = thread_cpu_s() - cpu0;
  p.cpu_ns_per_particle_step = 1e9 * p.cpu_time_s / (session_steps_n * grains_n);
  p.rebuilds = sys->rebuild_count();
  const double session_steps = static_cast<double>(std::max(p.steps - std::max(p.resumed_from_step, 0LL), 1LL));
  p.pair_candidates_per_step = static_cast<double>(sys->pair_candidates()) / session_steps;
  p.contacts_per_step = static_cast<double>(sys->pair_contacts()) / session_steps;
  p.max_overlap_m = loop.max_overlap_m;

  if (interrupted) {
    res.status = RunStatus::interrupted;
  } else if (!failure.empty()) {
    res.status = RunStatus::unstable;
    res.failure = {failure, sys->step_index(), sys->time(), watch.hint()};
  } else {
    res.status = rec->converged() ? RunStatus::converged_early : RunStatus::completed;
    res.fundamentals = rec->fundamentals();
  }
  if (track) {
    const auto& e = sys->energy();
    auto& es = res.energy;
    es.work_F_J = e.work_F;
    es.dissipated_J = e.dissipated;
    es.delta_E_J = sys->device_energy() - e.E0;
    es.residual_J = es.work_F_J - es.delta_E_J - es.dissipated_J;
    es.relative_residual = std::abs(es.residual_J) / std::max({es.dissipated_J, std::abs(es.work_F_J), 1e-300});
  }
  if (twins) {
    const std::string at = " at step " + std::to_string(sys->step_index()) + ", before this twin finished";
    if (interrupted) twins->finish("pending: the run was interrupted" + at + " (resume it from its checkpoint)");
    else if (!failure.empty()) twins->finish("not completed: the main run went unstable" + at);
    else if (rec->converged()) twins->finish("not completed: the main run stopped early (stop.early_stop)" + at);
    else twins->finish("not completed: the main run ended" + at);
    res.twins = twins->results();
  }
  if (opt.keep_final_state && !interrupted && failure.empty()) res.final_state = std::make_shared<const System>(*sys);
  res.t = rec->time();
  res.recorded = scene.record.signals;
  res.signals = rec->all_signals();
  res.strobe = rec->strobe();
  return res;
}

}  // namespace gds
