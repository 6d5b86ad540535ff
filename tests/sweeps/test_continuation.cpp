// Continuation paths: plan keys and path identities, the path logic on a system with a known
// closed-form jump (the hardening Duffing oscillator), exact continuation of a DEM run with no
// change of the parameter, and a DEM up/down sweep that is deterministic and resumable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>
#include <string>

#include "analysis/hysteresis.hpp"
#include "engine/common/input_error.hpp"
#include "engine/system/placement.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "sweeps/continuation.hpp"
#include "sweeps/hysteresis.hpp"
#include "sweeps/store.hpp"
#include "sweeps/sweep.hpp"
#include "tiny.hpp"

using namespace gds;
using namespace gds::sweep;

namespace {

// tiny::kSet, driven for a number of periods
const std::string kPathSet = tiny::set_with("\"time.periods\" = 4\n\"time.transient_periods\" = 1\n");

std::string path_plan(const std::string& axes, const std::string& continuation) {
  return std::string("name = \"cont\"\nbase = \"flat\"\n") + kPathSet + "\n[axes]\n" + axes + "\n[continuation]\n" + continuation + "\n";
}


}  // namespace

// ---- plans --------------------------------------------------------------------------------------

TEST(ContinuationPlan, PathsPerOtherAxisAndBranchInAxisOrderEachFromItsPredecessor) {
  const Plan plan = parse_plan(path_plan("geometry = [\"flat\", \"cone\"]\nU_r = [1.0, 0.5, 1.5]\nf = [15.0]",
                                         "axis = \"U_r\"\ndirection = \"both\"\ntransient_periods = 0"));
  ASSERT_EQ(plan.paths.size(), 4u);  // 2 geometries x (up, down)
  ASSERT_EQ(plan.runs.size(), 12u);
  for (const auto& path : plan.paths) {
    ASSERT_EQ(path.runs.size(), 3u);
    std::vector<double> u;
    for (std::size_t k = 0; k < 3; ++k) {
      const PlannedRun& r = plan.runs[path.runs[k]];
      u.push_back(r.scene.drive.amplitude_m / r.scene.particles.radius_m);
      EXPECT_EQ(r.branch, path.branch);
      EXPECT_EQ(r.order, static_cast<int>(k));
      if (k == 0) {  // an independent start: the plan's own transient
        EXPECT_EQ(r.predecessor, -1);
        EXPECT_EQ(r.scene.time.transient_periods, 1);
        EXPECT_EQ(r.id, continued_run_id(r.scene, ""));
      } else {  // the continued transient, the same measured periods (3)
        EXPECT_EQ(r.predecessor, static_cast<long long>(path.runs[k - 1]));
        EXPECT_EQ(transient_time_s(r.scene), 0.0);
        EXPECT_EQ(last_measured_period(r.scene) - first_measured_period(r.scene), 3);
        EXPECT_EQ(r.id, continued_run_id(r.scene, plan.runs[path.runs[k - 1]].id));
      }
    }
    if (path.branch == "up") EXPECT_TRUE(u[0] < u[1] && u[1] < u[2]);
    else EXPECT_TRUE(u[0] > u[1] && u[1] > u[2]);
  }
  // a point's identity holds its predecessor's: not the independent run of the same scene
  EXPECT_NE(plan.runs[plan.paths[0].runs[0]].id, run_id(plan.runs[plan.paths[0].runs[0]].scene));
}

// A changed plan reuses exactly the points whose path up to them is unchanged.
TEST(ContinuationPlan, AddedTopPointKeepsTheUpPathAndRenewsTheDownPath) {
  const Plan a = parse_plan(path_plan("U_r = [0.5, 1.0]\nf = [15.0]", "axis = \"U_r\""));
  const Plan b = parse_plan(path_plan("U_r = [0.5, 1.0, 1.5]\nf = [15.0]", "axis = \"U_r\""));
  std::set<std::string> ids_a;
  for (const auto& r : a.runs) ids_a.insert(r.id);
  int kept_up = 0, kept_down = 0;
  for (const auto& r : b.runs)
    if (ids_a.count(r.id)) (r.branch == "up" ? kept_up : kept_down)++;
  EXPECT_EQ(kept_up, 2);
  EXPECT_EQ(kept_down, 0);  // the down path now starts at 1.5r
  // another continuation transient changes every continued point, not the starts
  const Plan c = parse_plan(path_plan("U_r = [0.5, 1.0]\nf = [15.0]", "axis = \"U_r\"\ntransient_periods = 0"));
  for (std::size_t i = 0; i < c.runs.size(); ++i) EXPECT_EQ(c.runs[i].id == a.runs[i].id, c.runs[i].order == 0) << i;
}

TEST(ContinuationPlan, BadKeysAreRefusedNamingTheKey) {
  const std::string axes = "U_r = [0.5, 1.0]\nf = [15.0]\nseed = [1, 2]";
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "axis = \"U\"")), "continuation.axis");          // not an axis here
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "axis = \"seed\"")), "continuation.axis");       // grains would change
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "direction = \"up\"")), "continuation.axis");    // missing
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "axis = \"U_r\"\ndirection = \"sideways\"")), "continuation.direction");
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "axis = \"U_r\"\ntransient_periods = -1")), "continuation.transient_periods");
  EXPECT_EQ(tiny::plan_error_key(path_plan(axes, "axis = \"U_r\"\nstep = 2")), "continuation.step");
  // a run of 3.5 periods would end off drive phase 0
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"flat\"\n[set]\n\"time.duration\" = 1.25\n[axes]\nU_r = [0.5, 1.0]\n[continuation]\naxis = \"U_r\"\n")),
            "time.duration");
  // the default fast protocol (1.2 s at 15 Hz) is 18 whole periods: accepted
  EXPECT_EQ(tiny::plan_error_key("base = \"flat\"\n[axes]\nU_r = [0.5, 1.0]\n[continuation]\naxis = \"U_r\"\n"), "(no error)");
}

// A point whose scene is invalid stays in the plan, marked invalid, and ends its path; the plan
// does not retime it (the fuzzer's f = 1.5e43 Hz: converting its period count, 1.8e43, to an
// integer for the retiming was undefined behaviour). A valid continued point is retimed: the
// path's transient, then as many periods as the grid's run measures.
TEST(ContinuationPlan, AnInvalidPointIsKeptInvalidAndNotRetimed) {
  const Plan plan =
      parse_plan(path_plan("U_r = [0.5, 1.0]\nf = [15.0, 1.5e43]", "axis = \"U_r\"\ntransient_periods = 2"), "bad.toml", ".", 64);
  ASSERT_EQ(plan.runs.size(), 8u);  // two points on two paths, up and down
  int invalid = 0, retimed = 0;
  for (const auto& r : plan.runs) {
    const auto& t = r.scene.time;
    if (r.scene.drive.frequency_Hz > 1e40) {
      ++invalid;
      EXPECT_FALSE(r.valid);
      EXPECT_NE(r.invalid_reason.find("invalid scene"), std::string::npos) << r.invalid_reason;
      EXPECT_EQ(t.periods, 4);  // the grid's timing ([set])
      EXPECT_EQ(t.transient_periods, 1);
    } else {
      EXPECT_TRUE(r.valid) << r.invalid_reason;
      if (r.order > 0) {
        ++retimed;
        EXPECT_EQ(t.transient_periods, 2);
        EXPECT_EQ(t.periods, 2 + 3);  // 3 measured periods, as the grid's run of 4 after 1
      }
    }
  }
  EXPECT_EQ(invalid, 4);
  EXPECT_EQ(retimed, 2);
}

// The run cap holds for the runs a plan actually makes: direction = "both" runs the grid twice
// (the fuzzer found the packaged paper-hysteresis plan, 60 grid points and 120 runs, accepted
// under a cap of 64).
TEST(ContinuationPlan, RunCapCountsBothBranches) {
  const std::string plan = path_plan("U_r = [0.5, 0.75, 1.0]\nseed = [1, 2]", "axis = \"U_r\"\ndirection = \"both\"");
  EXPECT_EQ(parse_plan(plan, "cap.toml", ".", 12).runs.size(), 12u);
  try {
    parse_plan(plan, "cap.toml", ".", 11);
    ADD_FAILURE() << "12 runs accepted under a cap of 11";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "continuation.direction");
  }
  EXPECT_EQ(parse_plan(path_plan("U_r = [0.5, 0.75, 1.0]\nseed = [1, 2]", "axis = \"U_r\"\ndirection = \"up\""), "cap.toml", ".", 6).runs.size(), 6u);
}

// ---- the path logic on a Duffing oscillator -----------------------------------------------------

namespace {

// x'' + 2 zeta x' + x + beta x^3 = F cos(W t), a "run" of one W: RK4 over `periods` drive
// periods from (x, x') at drive phase 0; the response is the amplitude of the fundamental of x
// over the last `measured` periods. It ends on a whole period, so its successor starts at phase 0.
struct Duffing {
  double zeta = 0.02, beta = 0.3, F = 0.05;
  int steps_per_period = 64, first_periods = 300, periods = 200, measured = 10;
};

struct DuffingState {
  double x = 0, v = 0;
};

double duffing_point(const Duffing& d, double W, DuffingState& s, int periods) {
  const double h = 2 * std::numbers::pi / W / d.steps_per_period;
  auto acc = [&](double t, double x, double v) { return -2 * d.zeta * v - x - d.beta * x * x * x + d.F * std::cos(W * t); };
  std::complex<double> sum = 0;
  for (int p = 0; p < periods; ++p)
    for (int n = 0; n < d.steps_per_period; ++n) {
      const double t = h * n;  // phase within the period (whole periods: phase 0 at n = 0)
      const double k1x = s.v, k1v = acc(t, s.x, s.v);
      const double k2x = s.v + 0.5 * h * k1v, k2v = acc(t + 0.5 * h, s.x + 0.5 * h * k1x, s.v + 0.5 * h * k1v);
      const double k3x = s.v + 0.5 * h * k2v, k3v = acc(t + 0.5 * h, s.x + 0.5 * h * k2x, s.v + 0.5 * h * k2v);
      const double k4x = s.v + h * k3v, k4v = acc(t + h, s.x + h * k3x, s.v + h * k3v);
      s.x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      s.v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      if (p >= periods - d.measured) sum += s.x * std::polar(1.0, -W * (t + h));
    }
  return 2.0 * std::abs(sum) / (d.measured * d.steps_per_period);
}

// The Duffing points of one path for run_path: what the sweep does with DEM runs.
class DuffingPath : public PathPoints {
 public:
  DuffingPath(const Duffing& d, std::vector<double> W) : d_(d), W_(std::move(W)), amplitude(W_.size(), NAN), status(W_.size()) {}
  std::optional<PointEnd> stored(std::size_t i) override {
    if (status[i].empty()) return std::nullopt;
    PointEnd e;
    if (status[i] != "done") { e.kind = PointEnd::Kind::failed; e.reason = status[i]; }
    return e;  // the state is loaded on demand
  }
  std::shared_ptr<const void> load_state(std::size_t i) override { ++loads; return std::make_shared<DuffingState>(final[i]); }
  PointEnd run(std::size_t i, const std::shared_ptr<const void>& start) override {
    PointEnd e;
    if (i == fail_at) { status[i] = "error: told to fail"; e.kind = PointEnd::Kind::failed; e.reason = status[i]; return e; }
    DuffingState s = start ? *std::static_pointer_cast<const DuffingState>(start) : DuffingState{};
    amplitude[i] = duffing_point(d_, W_[i], s, start ? d_.periods : d_.first_periods);
    final[i] = s;
    status[i] = "done";
    ++ran;
    e.state = std::make_shared<DuffingState>(s);
    return e;
  }
  void path_ended(std::size_t i, const std::string& why) override { status[i] = "path_ended: " + why; }
  bool stop() override { return stop_after >= 0 && ran >= stop_after; }

  Duffing d_;
  std::vector<double> W_, amplitude;
  std::vector<std::string> status;
  std::map<std::size_t, DuffingState> final;
  std::size_t fail_at = static_cast<std::size_t>(-1);
  long long stop_after = -1, ran = 0, loads = 0;
};

// First-order harmonic balance of the Duffing oscillator, a cos(Wt - phi):
//   [(1 + 3/4 beta a^2 - W^2)^2 + (2 zeta W)^2] a^2 = F^2.
// Its upper branch W+(a)^2 = k - 2 zeta^2 + sqrt((k - 2 zeta^2)^2 - k^2 + F^2/a^2), k = 1 + 3/4 beta a^2,
// has a local maximum (the fold where an up sweep jumps down) and a local minimum (the fold where
// a down sweep jumps up) in a.
std::pair<double, double> harmonic_balance_folds(const Duffing& d) {
  std::vector<double> W;
  for (int i = 1; i <= 400000; ++i) {
    const double a = 3.0 * i / 400000, k = 1 + 0.75 * d.beta * a * a, c = k - 2 * d.zeta * d.zeta;
    const double disc = c * c - k * k + d.F * d.F / (a * a);
    if (disc >= 0) W.push_back(std::sqrt(c + std::sqrt(disc)));
  }
  double lo = NAN, hi = NAN;
  for (std::size_t i = 1; i + 1 < W.size(); ++i) {
    if (W[i] < W[i - 1] && W[i] < W[i + 1]) lo = W[i];
    if (W[i] > W[i - 1] && W[i] > W[i + 1]) hi = W[i];
  }
  return {lo, hi};
}

std::vector<double> frequencies() {
  std::vector<double> W;
  for (int i = 0; i <= 45; ++i) W.push_back(0.95 + 0.01 * i);
  return W;
}

std::vector<std::size_t> path_order(std::size_t n, bool up) {
  std::vector<std::size_t> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = up ? i : n - 1 - i;
  return p;
}

}  // namespace

// Law: the hardening Duffing oscillator swept up in frequency stays on the resonant branch until
// the upper harmonic-balance fold and jumps down there; swept down it stays on the low branch
// until the lower fold and jumps up. Checked through run_path (the sweep's path logic) and the
// hysteresis report's interval and jumps; tolerance: the grid step plus 0.5 % for the
// first-order harmonic balance.
TEST(ContinuationDuffing, JumpFrequenciesUpAndDownAreTheHarmonicBalanceFolds) {
  const Duffing d;
  const auto [fold_lo, fold_hi] = harmonic_balance_folds(d);
  ASSERT_TRUE(fold_lo > 1.0 && fold_hi > fold_lo + 0.03) << fold_lo << " " << fold_hi;
  const auto W = frequencies();
  DuffingPath up(d, W), down(d, W);
  run_path(path_order(W.size(), true), up);
  run_path(path_order(W.size(), false), down);
  analysis::BranchSamples su, sd;
  su.values.assign(1, std::vector<std::vector<double>>(W.size()));
  sd.values = su.values;
  for (std::size_t i = 0; i < W.size(); ++i) {
    su.values[0][i] = {up.amplitude[i]};
    sd.values[0][i] = {down.amplitude[i]};
  }
  analysis::HysteresisSettings st;
  st.floor = {0.05};  // deterministic: no seed scatter; the branches are 0.6-0.9 apart inside
  const auto r = analysis::find_hysteresis(W, su, sd, st);
  ASSERT_EQ(r.intervals.size(), 1u);
  const auto& iv = r.intervals[0];
  const double tol = 0.005 * fold_hi;
  ASSERT_TRUE(iv.up_jump.found && iv.down_jump.found);
  EXPECT_LE(iv.up_jump.from - tol, fold_hi);
  EXPECT_GE(iv.up_jump.to + tol, fold_hi);
  EXPECT_LT(iv.up_jump.size[0], -0.5);  // down onto the low branch
  EXPECT_LE(iv.down_jump.to - tol, fold_lo);
  EXPECT_GE(iv.down_jump.from + tol, fold_lo);
  EXPECT_GT(iv.down_jump.size[0], 0.5);  // up onto the resonant branch
  // independent starts (from rest) at every point would not follow the resonant branch up to its fold
  DuffingState rest;
  EXPECT_LT(duffing_point(d, iv.hi, rest, d.first_periods), 0.5 * up.amplitude[iv.last]);
}

// A stopped path continues bit-identically from its stored points (the state loaded once); a
// failed point ends its path with a record for every later point, and nothing after it runs.
TEST(ContinuationDuffing, StoppedPathResumesExactlyAndAFailureEndsThePath) {
  const Duffing d;
  const auto W = frequencies();
  DuffingPath whole(d, W), parts(d, W);
  run_path(path_order(W.size(), true), whole);
  parts.stop_after = 10;
  run_path(path_order(W.size(), true), parts);
  EXPECT_EQ(parts.ran, 10);
  parts.stop_after = -1;
  run_path(path_order(W.size(), true), parts);
  EXPECT_EQ(parts.loads, 1);
  for (std::size_t i = 0; i < W.size(); ++i) EXPECT_EQ(whole.amplitude[i], parts.amplitude[i]) << W[i];

  DuffingPath broken(d, W);
  broken.fail_at = 5;
  run_path(path_order(W.size(), true), broken);
  EXPECT_EQ(broken.ran, 5);
  for (std::size_t i = 6; i < W.size(); ++i) {
    EXPECT_EQ(broken.status[i].rfind("path_ended: not run: an earlier point of its path, 5, failed: error: told to fail", 0), 0u) << broken.status[i];
    EXPECT_TRUE(std::isnan(broken.amplitude[i]));
  }
}

// ---- DEM ------------------------------------------------------------------------------------------

namespace {

Scene small_scene(int periods, int transient) {
  Scene s = preset_scene("flat");
  s.particles.count = 20;
  s.time.dt_s = 5e-7;
  s.time.periods = periods;
  s.time.transient_periods = transient;
  s.record.signals = {Signal::z, Signal::F};
  s.record.sample_rate_Hz = 500;
  return s;
}

bool same(const SoA3& a, const SoA3& b) {
  return a.rows() == b.rows() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

}  // namespace

// Law: a continuation step with no change of the parameter continues the run exactly: 3 + 3
// periods through continue_from end bit-identical to one run of 6 periods (grains, primary mass,
// clock, every stroboscopic sample of the second half), also through the stored final state.
TEST(ContinuationDem, ZeroChangeStepIsBitIdenticalToOneLongerRun) {
  RunOptions keep;
  keep.keep_final_state = true;
  const RunResult longer = run_scene(small_scene(6, 1), keep);
  const RunResult first = run_scene(small_scene(3, 1), keep);
  ASSERT_TRUE(longer.final_state && first.final_state);
  EXPECT_EQ(first.final_state->step_index() % steps_per_period(first.scene), 0);  // ends on a whole period
  RunOptions cont = keep;
  cont.start = first.final_state;
  const RunResult second = run_scene(small_scene(3, 0), cont);
  ASSERT_TRUE(second.final_state);
  const System &a = *longer.final_state, &b = *second.final_state;
  EXPECT_TRUE(same(a.grains().x, b.grains().x));
  EXPECT_TRUE(same(a.grains().v, b.grains().v));
  EXPECT_TRUE(same(a.grains().w, b.grains().w));
  EXPECT_EQ(a.cavity().z, b.cavity().z);
  EXPECT_EQ(a.cavity().zdot, b.cavity().zdot);
  EXPECT_EQ(a.time(), b.time());
  ASSERT_EQ(second.strobe.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(second.strobe[k].z, longer.strobe[k + 3].z) << k;
    EXPECT_EQ(second.strobe[k].zdot, longer.strobe[k + 3].zdot) << k;
  }
  // the same from a predecessor of other skins: its lists are rebuilt for this run's skins and the
  // forces kept, so nothing changes (a wider skin would trust the narrower lists and miss contacts)
  for (const double skin_r : {0.05, 1.5}) {
    Scene other = small_scene(3, 0);
    other.neighbor.skin_m = skin_r * other.particles.radius_m;
    other.neighbor.inner_skin_m = std::min(other.neighbor.inner_skin_m, other.neighbor.skin_m);
    RunOptions o = keep;
    o.start = first.final_state;
    const RunResult c = run_scene(other, o);
    ASSERT_TRUE(c.final_state) << skin_r;
    EXPECT_TRUE(same(c.final_state->grains().x, b.grains().x)) << skin_r;
    EXPECT_TRUE(same(c.final_state->grains().v, b.grains().v)) << skin_r;
    EXPECT_EQ(c.final_state->cavity().zdot, b.cavity().zdot) << skin_r;
    EXPECT_EQ(c.fundamentals.eta, second.fundamentals.eta) << skin_r;
    EXPECT_NE(c.final_state->rebuild_count(), b.rebuild_count()) << skin_r << ": the lists did differ";
  }
  // the same through the run file's /final_state (what a resumed path reads)
  const std::string dir = tiny::fresh_dir("zero_change");
  const Paths p{dir};
  std::filesystem::create_directories(p.runs_dir());
  PlannedRun pr;
  pr.id = "first";
  pr.scene = first.scene;
  write_run_record(p, pr, first);
  cont.start = read_final_state(p.run_file("first"), first.scene);
  const RunResult again = run_scene(small_scene(3, 0), cont);
  EXPECT_TRUE(same(again.final_state->grains().x, b.grains().x));
  EXPECT_EQ(again.fundamentals.eta, second.fundamentals.eta);
}

namespace {

std::string dem_plan() {
  return path_plan("U_r = [0.5, 1.0, 1.5]\nf = [15.0]", "axis = \"U_r\"\ndirection = \"both\"\ntransient_periods = 1");
}

}  // namespace

// An up/down path on the flat cavity at 15 Hz: bit-identical on 1 and 2 threads, and after a
// stop in the middle of a path (a run checkpointed, later points not started) the resumed sweep
// is bit-identical too; the store has each run's path, branch and order; the report reads it.
TEST(ContinuationDem, UpDownPathIsDeterministicAndResumesMidPath) {
  const Plan plan = parse_plan(dem_plan());
  const std::string ref = tiny::fresh_dir("cont_ref"), two = tiny::fresh_dir("cont_two"), cut = tiny::fresh_dir("cont_cut");
  ASSERT_TRUE(run_sweep(plan, tiny::quiet(ref, 1)).complete);
  ASSERT_TRUE(run_sweep(plan, tiny::quiet(two, 2)).complete);
  const std::string digest = store_digest(Paths{ref}.store());
  EXPECT_EQ(store_digest(Paths{two}.store()), digest);

  // A stop once two runs are stored, the two paths on two threads: which points are stored by
  // then depends on the runs' timing (each path's first; or one path's first two, the other's
  // first checkpointed; or a third finished while the stop was being stored). Wherever it falls,
  // it falls in the middle of the paths, and the resumed sweep must reuse what was stored and give
  // the same store bit for bit.
  SweepOptions o = tiny::quiet(cut, 2);
  o.stop_after = 2;
  const auto first = run_sweep(plan, o);
  EXPECT_FALSE(first.complete);
  EXPECT_GE(first.ran, 2u);
  EXPECT_LT(first.ran, plan.runs.size()) << "the stop must leave a path unfinished";
  const auto rest = run_sweep(plan, tiny::quiet(cut, 1));
  EXPECT_TRUE(rest.complete);
  EXPECT_EQ(rest.reused, first.ran);
  EXPECT_EQ(rest.reused + rest.ran, plan.runs.size());
  EXPECT_EQ(store_digest(Paths{cut}.store()), digest);

  const auto m = read_manifest(Paths{ref});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->continuation_axis, "U_r");
  const auto rows = load_rows(Paths{ref}, *m);
  for (const auto& [id, row] : rows) EXPECT_FALSE(row.failed()) << id << " " << row.status << " " << row.reason;
  const auto pairs = hysteresis_report(Paths{ref}, *m, rows, 3.0);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].result.x.size(), 3u);
  EXPECT_EQ(pairs[0].result.min_replicates, 1u);
  EXPECT_EQ(pairs[0].min_seeds, 1u);
  std::ostringstream os;
  print_hysteresis(os, *m, pairs, 3.0);
  EXPECT_NE(os.str().find("flat,f=15 (3 points, at least 1 seed(s) per point and branch):"), std::string::npos) << os.str();
  EXPECT_NE(os.str().find("fewer than 2 seeds"), std::string::npos) << os.str();
  EXPECT_EQ(os.str().find("none is compared"), std::string::npos) << os.str();
}

// The report's words are true where nothing can be compared (issue 31): a path of one point is
// only its start (the down path of one value is the up path, merged), so it has 1 seed per
// seed replicate, not "at least 0", and no point compared; a folder without continuation paths is
// named by its path, not by its plan's name. From the plan alone: no run is needed for either.
TEST(ContinuationReport, OnePointPathsAndFoldersWithoutPathsAreWordedTruly) {
  for (const int seeds : {1, 2}) {
    const Plan plan = parse_plan(path_plan("U_r = [0.5]\nf = [15.0]\nseed = { replicates = " + std::to_string(seeds) + " }",
                                           "axis = \"U_r\"\ndirection = \"both\""));
    const Manifest m = make_manifest(plan);
    const auto pairs = hysteresis_report(Paths{"unused"}, m, {}, 3.0);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].min_seeds, static_cast<std::size_t>(seeds));
    EXPECT_EQ(pairs[0].result.min_replicates, 0u);  // nothing compared
    std::ostringstream os;
    print_hysteresis(os, m, pairs, 3.0);
    const std::string t = os.str();
    EXPECT_NE(t.find("flat,f=15 (1 point, at least " + std::to_string(seeds) + " seed(s) per point and branch):"), std::string::npos) << t;
    EXPECT_EQ(t.find("at least 0"), std::string::npos) << t;
    EXPECT_NE(t.find("none is compared"), std::string::npos) << t;
    EXPECT_NE(t.find("bistable interval: none (no point compared)"), std::string::npos) << t;
    EXPECT_EQ(t.find("largest difference"), std::string::npos) << t;
    EXPECT_NE(t.find("not compared (a path's independent start): U_r = 0.5 (up)\n"), std::string::npos) << t;
  }
  const Manifest plain = make_manifest(parse_plan("name = \"plain\"\nbase = \"flat\"\n[axes]\nU_r = [0.5, 1.0]\n"));
  try {
    hysteresis_report(Paths{"/some/where/my folder"}, plain, {}, 3.0);
    ADD_FAILURE() << "a sweep without continuation paths was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "DIR");
    EXPECT_EQ(e.value(), "\"/some/where/my folder\"") << e.what();
    EXPECT_EQ(std::string(e.what()).find("plain"), std::string::npos) << e.what();
  }
}

// A point that cannot run (here a sample rate above 1/dt: an invalid scene) ends its path: every
// later point is recorded as path_ended with the reason; the other path runs to its end.
TEST(ContinuationDem, FailedPointEndsItsPathAndTheRestGoesOn) {
  const Plan plan = parse_plan(path_plan("\"record.sample_rate\" = [500.0, 1e7, 1000.0]\nU_r = [1.0]", "axis = \"record.sample_rate\"\ntransient_periods = 1"));
  const std::string dir = tiny::fresh_dir("cont_fail");
  ASSERT_TRUE(run_sweep(plan, tiny::quiet(dir, 2)).complete);
  const auto m = read_manifest(Paths{dir});
  const auto rows = load_rows(Paths{dir}, *m);
  for (const auto& r : plan.runs) {
    const RunRow& row = rows.at(r.id);
    if (!r.valid) EXPECT_EQ(row.status, "invalid");
    else if (r.branch == "down") {  // 1e7 first, then 1000 and 500 not run
      EXPECT_EQ(row.status, "path_ended");
      EXPECT_NE(row.reason.find("failed: invalid"), std::string::npos) << row.reason;
    } else {
      EXPECT_FALSE(row.failed()) << row.status;
    }
  }
}
