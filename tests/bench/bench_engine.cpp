// Speed of one step, in the driven regime of the paper (U = 0.75 r, f = 15 Hz, 250 grains, after
// a transient), for the three presets: the kernels one by one and the whole step. Counter
// `ns_per_particle_step` is wall time per step divided by the grain count.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>

#include "engine/system/placement.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system.hpp"

namespace {

using namespace gds;

const char* kPresets[] = {"flat", "cone", "obstacles"};

Scene bench_scene(const std::string& preset, double dt) {
  Scene s = preset_scene(preset);
  s.time.dt_s = dt;
  s.record.signals.clear();
  return s;
}

// The scene's system on the spring-mass drive, settled and then driven through transient_s.
std::unique_ptr<System> spring_mass_after(const Scene& s, double transient_s) {
  const SettledState st = settle(s, false);
  auto sys = std::make_unique<System>(s);
  sys->set_motion(CavityMotion::spring_mass);
  sys->cavity() = sys->initial_cavity();
  load_settled(*sys, st);
  sys->refresh();
  const long long n = std::llround(transient_s / sys->dt());
  for (long long k = 0; k < n; ++k) sys->step(false);
  return sys;
}

// One driven system per (preset, dt), settled once and driven through 0.2 s of transient so
// that the grains are in flight as in a measurement.
System& driven(const std::string& preset, double dt) {
  static std::map<std::pair<std::string, double>, std::unique_ptr<System>> cache;
  auto& slot = cache[{preset, dt}];
  if (!slot) slot = spring_mass_after(bench_scene(preset, dt), 0.2);
  return *slot;
}

void per_particle(benchmark::State& state, const System& sys) {
  state.counters["ns_per_particle_step"] = benchmark::Counter(static_cast<double>(state.iterations()) * sys.grains().size() * 1e-9,
                                                              benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Whole step (forces, integration, list upkeep), with and without the energy account, as the
// drive loop takes it (step_leaving_kick: the second half kick in the next step's first sweep).
void BM_Step(benchmark::State& state, const char* preset, double dt, bool energy) {
  System& sys = driven(preset, dt);
  for (auto _ : state) sys.step_leaving_kick(energy);
  per_particle(state, sys);
  state.counters["contacts"] = static_cast<double>(sys.near_lists().pair_count());
}

// The two regimes of the peer comparison (tests/bench/peer_lammps/side_by_side.sh): the flat
// cavity on a prescribed sinusoid at 15 Hz and the paper's dt, from the settled bed, driven 0.05 s
// before timing. Resting packing: Z = 0.2 mm (Gamma = Z w^2/g = 0.18); fluidised: Z = 20 mm
// (Gamma = 18).
System& prescribed(double Z) {
  static std::map<double, std::unique_ptr<System>> cache;
  auto& slot = cache[Z];
  if (!slot) {
    Scene s = bench_scene("flat", 8.75e-8);
    s.drive.mode = DriveMode::prescribed;
    s.drive.amplitude_m = Z;
    const SettledState st = settle(s, false);
    slot = std::make_unique<System>(s);
    System& sys = *slot;
    sys.set_motion(CavityMotion::prescribed);
    sys.cavity() = sys.initial_cavity();
    load_settled(sys, st);
    sys.refresh();
    const long long n = std::llround(0.05 / sys.dt());
    for (long long k = 0; k < n; ++k) sys.step(false);
  }
  return *slot;
}

void BM_Regime(benchmark::State& state, double Z, System::PairPass pass, bool energy) {
  System& sys = prescribed(Z);
  sys.set_pair_pass(pass);
  for (auto _ : state) sys.step_leaving_kick(energy);
  sys.set_pair_pass(System::PairPass::adaptive);
  per_particle(state, sys);
  state.counters["contacts"] = static_cast<double>(sys.near_lists().pair_count());
}

// The lifted beds where the packaged chaos-map spends most of its time, on the spring-mass drive
// at f = 10 Hz and the map's step (time.step_rule = "impact"), after its 9 discarded periods:
// - partly lifted, its flat cell U = 1r (A_G/g 2.2; about 410 candidate pairs, 95 touching; 1.37e-6 s);
// - barely lifted, its cone cell U = 0.5r (A_G/g 1.16; about 520 candidates, 310 touching, and
//   the grains resting on the cone; 2e-6 s since MODEL.md eq. 7a, 1.58e-6 s before), the map's costliest cell.
// Each benchmark starts from a copy of the same state (9 periods in), so that neither depends on
// what ran before it.
const System& lifted(const char* preset, double U_r) {
  static std::map<std::pair<std::string, double>, std::unique_ptr<System>> cache;
  auto& slot = cache[{preset, U_r}];
  if (!slot) {
    Scene s = preset_scene(preset);
    s.record.signals.clear();
    s.drive.amplitude_m = U_r * s.particles.radius_m;
    s.drive.frequency_Hz = 10.0;
    s.time.step_rule = StepRule::impact;
    slot = spring_mass_after(s, 0.9);
  }
  return *slot;
}

void BM_Lifted(benchmark::State& state, const char* preset, double U_r) {
  System sys = lifted(preset, U_r);
  const long long c0 = sys.pair_candidates(), t0 = sys.pair_contacts(), s0 = sys.step_index();
  for (auto _ : state) sys.step_leaving_kick(true);
  per_particle(state, sys);
  const double steps = static_cast<double>(std::max(1LL, sys.step_index() - s0));
  state.counters["candidates_per_step"] = static_cast<double>(sys.pair_candidates() - c0) / steps;
  state.counters["contacts_per_step"] = static_cast<double>(sys.pair_contacts() - t0) / steps;
}

// The cavity's contacts alone in the barely lifted cone bed.
void BM_LiftedBoundary(benchmark::State& state) {
  System sys = lifted("cone", 0.5);
  for (auto _ : state) sys.evaluate_boundary_forces();
  per_particle(state, sys);
}

// The kernels one by one in the resting packing (where the contacts are).
void BM_RestingKernel(benchmark::State& state, int which) {
  System& sys = prescribed(2e-4);
  for (auto _ : state) {
    if (which == 0) sys.evaluate_pair_forces();
    else if (which == 1) sys.evaluate_boundary_forces();
    else sys.evaluate_forces();
  }
  per_particle(state, sys);
  state.counters["contacts"] = static_cast<double>(sys.near_lists().pair_count());
}

// One kernel of the step (a System member: pair forces, boundary forces, list rebuild, near-list
// refine) alone, repeated on the driven state.
void BM_Kernel(benchmark::State& state, const char* preset, void (System::*kernel)()) {
  System& sys = driven(preset, 8.75e-8);
  for (auto _ : state) (sys.*kernel)();
  per_particle(state, sys);
}

// Whole run: settle reused, 0.2 s driven at the paper's dt, through run_scene (recorder,
// checks, fundamentals) as a user runs it.
void BM_WholeRun(benchmark::State& state, const char* preset) {
  Scene s = bench_scene(preset, 8.75e-8);
  s.time.duration_s = 0.2;
  s.time.transient_s = 0.1;
  RunOptions o;
  o.settled = settle(s, false);
  double ns = 0;
  for (auto _ : state) {
    const RunResult r = run_scene(s, o);
    ns = r.provenance.ns_per_particle_step;
    benchmark::DoNotOptimize(r.fundamentals.eta);
  }
  state.counters["ns_per_particle_step"] = ns;
}

int register_all() {
  for (const char* p : kPresets) {
    benchmark::RegisterBenchmark((std::string("step/paper_dt/") + p).c_str(), BM_Step, p, 8.75e-8, false)->MinTime(1.0);
    benchmark::RegisterBenchmark((std::string("step/paper_dt+energy/") + p).c_str(), BM_Step, p, 8.75e-8, true)->MinTime(1.0);
    benchmark::RegisterBenchmark((std::string("kernel/pair_forces/") + p).c_str(), BM_Kernel, p, &System::evaluate_pair_forces)->MinTime(0.5);
    benchmark::RegisterBenchmark((std::string("kernel/boundary_forces/") + p).c_str(), BM_Kernel, p, &System::evaluate_boundary_forces)->MinTime(0.5);
    benchmark::RegisterBenchmark((std::string("kernel/neighbor_rebuild/") + p).c_str(), BM_Kernel, p, &System::rebuild_neighbors)->MinTime(0.5);
    benchmark::RegisterBenchmark((std::string("kernel/near_list_refine/") + p).c_str(), BM_Kernel, p, &System::refine_near_lists)->MinTime(0.5);
  }
  using PP = System::PairPass;
  for (const auto& [name, Z] : {std::pair{"resting_packing", 2e-4}, std::pair{"fluidised", 2e-2}}) {
    const std::string b = std::string("regime/") + name + "/flat";
    benchmark::RegisterBenchmark(b.c_str(), BM_Regime, Z, PP::adaptive, false)->MinTime(1.0);
    benchmark::RegisterBenchmark((b + "/energy").c_str(), BM_Regime, Z, PP::adaptive, true)->MinTime(1.0);
    benchmark::RegisterBenchmark((b + "/law_on_all_near_pairs").c_str(), BM_Regime, Z, PP::all_near, false)->MinTime(0.5);
    benchmark::RegisterBenchmark((b + "/law_on_touching_pairs").c_str(), BM_Regime, Z, PP::touching_only, false)->MinTime(0.5);
  }
  benchmark::RegisterBenchmark("regime/partly_lifted/flat/energy", BM_Lifted, "flat", 1.0)->MinTime(2.0);
  benchmark::RegisterBenchmark("regime/barely_lifted/cone/energy", BM_Lifted, "cone", 0.5)->MinTime(2.0);
  benchmark::RegisterBenchmark("regime/barely_lifted/cone/boundary_forces", BM_LiftedBoundary)->MinTime(1.0);
  benchmark::RegisterBenchmark("regime/resting_packing/pair_forces", BM_RestingKernel, 0)->MinTime(0.5);
  benchmark::RegisterBenchmark("regime/resting_packing/boundary_forces", BM_RestingKernel, 1)->MinTime(0.5);
  benchmark::RegisterBenchmark("regime/resting_packing/all_forces", BM_RestingKernel, 2)->MinTime(0.5);
  for (const char* p : kPresets)
    benchmark::RegisterBenchmark((std::string("whole_run/0.2s/") + p).c_str(), BM_WholeRun, p)->Iterations(1)->Unit(benchmark::kSecond);
  return 0;
}
const int registered = register_all();

}  // namespace

BENCHMARK_MAIN();
