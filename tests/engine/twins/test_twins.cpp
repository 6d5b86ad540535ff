// Twin runs for the chaos verdict (engine/twins/twins.hpp): copies of the system started from the main
// run's state with the primary mass's velocity kicked, followed beside it. Each test names the law
// it checks.
#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <numbers>

#include "engine/output/h5.hpp"
#include "engine/common/input_error.hpp"
#include "engine/run/run.hpp"
#include "engine/output/run_output.hpp"
#include "engine/scene/scene_io.hpp"
#include "same_run.hpp"
#include "scene_errors.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// A small, lively scene: 40 grains among the obstacles (walls, obstacles: every list kind in
// play), driven hard enough that they fly and collide (A_G/g ~ 5): any state a twin copy missed
// would show. 9 periods, 2 of transient: measured periods 2..9; 2 twins of 4 periods start at 2
// and 5 (p0 + round(k (9 - 4 - 2) / 1)).
Scene lively_scene() {
  Scene s = preset_scene("obstacles");
  s.particles.count = 40;
  s.drive.amplitude_m = 0.1 * 0.003;
  s.time.periods = 9;
  s.time.transient_periods = 2;
  s.record.signals = {Signal::z, Signal::zdot, Signal::F, Signal::Gamma, Signal::grain_top};
  s.record.sample_rate_Hz = 500;
  s.twins.pairs = 2;
  s.twins.periods = 4;
  validate_scene(s);
  return s;
}

// Rows equal bit for bit, NaN (not reached) where the other is NaN too.
bool same_rows(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
  return true;
}

void expect_same_twins(const TwinResults& a, const TwinResults& b) {
  EXPECT_EQ(a.pairs, b.pairs);
  EXPECT_EQ(a.periods, b.periods);
  EXPECT_EQ(a.start_period, b.start_period);
  EXPECT_EQ(a.status, b.status);
  ASSERT_EQ(a.delta_zdot.size(), b.delta_zdot.size());
  for (std::size_t k = 0; k < a.delta_zdot.size(); ++k) {
    EXPECT_TRUE(same_rows({a.delta_zdot[k]}, {b.delta_zdot[k]})) << "pair " << k << ": " << a.delta_zdot[k] << " vs " << b.delta_zdot[k];  // (NaN: not started)
    EXPECT_TRUE(same_rows(a.dz[k], b.dz[k])) << "pair " << k;
    EXPECT_TRUE(same_rows(a.dzdot[k], b.dzdot[k])) << "pair " << k;
  }
}

// Law: a twin is a whole copy of the System stepped by the same code, so with no kick (epsilon = 0,
// allowed only in code: scene files refuse it) it repeats the main run bit for bit in a regime
// where grains fly and collide, and any state the copy lacked (lists, last forces, list
// bookkeeping, clock) or any change the kick made besides z' would grow into a difference.
TEST(Twins, UnperturbedTwinRepeatsTheMainRunBitForBit) {
  Scene s = lively_scene();
  s.twins.epsilon = 0.0;
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  ASSERT_GT(r.fundamentals.A_G_over_g, 2.0) << "the grains must fly for this test to mean something";
  ASSERT_EQ(r.twins.pairs, 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(r.twins.status[k], "ok");
    EXPECT_EQ(r.twins.delta_zdot[k], 0.0);
    for (int n = 0; n <= s.twins.periods; ++n) {
      EXPECT_EQ(r.twins.dz[k][n], 0.0) << "pair " << k << " period " << n;
      EXPECT_EQ(r.twins.dzdot[k][n], 0.0) << "pair " << k << " period " << n;
    }
  }
}

// Law: the main run is the reference and never reads a twin: its fundamentals, energy account,
// signals, stroboscopic samples and step bookkeeping are bit-identical with twins on and off. The
// twins themselves did separate (the kicked copies are not the main run).
TEST(Twins, MainRunIsBitIdenticalWithTwinsOnAndOff) {
  Scene off = lively_scene();
  off.twins.pairs = 0;
  const Scene on = lively_scene();
  const RunResult a = run_scene(off);
  const RunResult b = run_scene(on);
  ASSERT_EQ(a.status, RunStatus::completed);
  test::expect_same_run(a, b);
  EXPECT_EQ(a.twins.pairs, 0);
  ASSERT_EQ(b.twins.pairs, 2);
  EXPECT_EQ(b.twins.start_period, (std::vector<long long>{2, 5}));
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(b.twins.status[k], "ok");
    EXPECT_GT(b.twins.delta_zdot[k], 0.0);
    EXPECT_EQ(b.twins.dz[k][0], 0.0);
    EXPECT_EQ(b.twins.dzdot[k][0], b.twins.delta_zdot[k]) << "row 0 is (0, delta)";
    for (int n = 1; n <= on.twins.periods; ++n) EXPECT_NE(b.twins.dzdot[k][n], 0.0) << "pair " << k << " period " << n;
  }
}

// delta = epsilon * rms(z' - mean z') of the period before the start. The twin's kick is checked
// against the main run's own z' signal: recorded at every step over that period, its rms about the
// mean times epsilon must equal the applied kick (to rounding).
TEST(Twins, KickIsEpsilonTimesRmsOfZdotOverThePrecedingPeriod) {
  Scene s = lively_scene();
  s.record.signals = {Signal::zdot};
  s.record.sample_rate_Hz = 1.0 / s.time.dt_s;  // every step
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  const long long spp = steps_per_period(s);
  const auto& zd = r.signals[static_cast<int>(Signal::zdot)];
  ASSERT_EQ(static_cast<long long>(zd.size()), r.provenance.steps + 1);  // t = 0 and every step
  for (int k = 0; k < 2; ++k) {
    const long long end = r.twins.start_period[k] * spp;  // the steps of ((start-1) T, start T]
    double mean = 0, ss = 0;
    for (long long i = end - spp + 1; i <= end; ++i) mean += zd[i];
    mean /= static_cast<double>(spp);
    for (long long i = end - spp + 1; i <= end; ++i) ss += (zd[i] - mean) * (zd[i] - mean);
    const double expected = s.twins.epsilon * std::sqrt(ss / static_cast<double>(spp));
    EXPECT_NEAR(r.twins.delta_zdot[k], expected, 1e-9 * expected) << "pair " << k;
  }
}

// Law: at low drive (A_G/g ~ 0.16, the grains never leave the floor) the grains move rigidly with
// the cavity, so the twin's separation (dz, dz') obeys the homogeneous equation of the damped
// linear oscillator with the grains as rigid mass, m_tot = M + m_p:
//   dz(t) = v0/w_d e^{-s t} sin(w_d t),  dz'(t) = v0 e^{-s t} (cos(w_d t) - s/w_d sin(w_d t)),
//   s = zeta w_n = C / (2 m_tot), w_n = sqrt(K / m_tot), w_d = w_n sqrt(1 - zeta^2):
// per period the amplitude falls by exp(-s T) and the state turns by w_d T. The kick is given to
// the primary mass alone (row 0 is (0, delta) exactly); the resting grains take their share of its
// momentum M delta through the stiff floor contacts within a fraction of a millisecond
// (linearised Hertz floor contact under one grain's weight: 1.5 k_n sqrt(a) ~ 1.3e6 N/m, ~6 kHz
// with the grain's mass, damped in ~5 ms by gamma_n), so the rigid device starts from
// (0, v0 = M delta / m_tot): an exact closed form, no fit, compared at periods 1..L. What the
// rigid model leaves out is small: the bed's compliance lowers the rigid mode's frequency by
// ~(m_p/m_tot)(w/w_bed)^2/2 ~ 5e-8 and its contact damping adds ~gamma_n/(1.5 k_n) m_p w^2 ~ 1e-4
// N s/m to C (1e-5 of it). Measured: the closed form holds to 4e-4 of the envelope over 12
// periods at dt = 1e-6 s and at 2e-6 s alike (the grain jitter of the settled bed, not the step).
// The same data must miss both the model without the grains' mass (m = M) and the one started
// from (0, delta) by far more: the test tells the grains' inertia apart.
TEST(Twins, LowDriveSeparationIsTheRigidDeviceFreeOscillation) {
  Scene s = preset_scene("flat");
  s.particles.count = 40;  // one layer on the floor, m_p / m_tot = 1.5 %
  s.drive.amplitude_m = 0.002 * 0.003;
  s.time.dt_s = 2e-6;
  s.time.periods = 13;
  s.time.transient_periods = 1;
  s.record.signals.clear();
  s.twins.pairs = 1;
  s.twins.periods = 12;
  validate_scene(s);
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  EXPECT_LT(r.fundamentals.A_G_over_g, 0.2);
  EXPECT_NEAR(r.fundamentals.mass_ratio, 1.0, 0.01) << "grains move rigidly";
  ASSERT_EQ(r.twins.status[0], "ok");
  const int L = s.twins.periods;
  const double delta = r.twins.delta_zdot[0];
  ASSERT_GT(delta, 0.0);

  const auto& p = s.primary;
  const double m_p = s.particles.count * test::grain_mass(s), m_tot = p.mass_kg + m_p;
  const double T = steps_per_period(s) * r.provenance.dt_s;
  // worst error over periods 1..L, relative to the envelope, of the closed form for mass m started from (0, v0)
  auto worst_error = [&](double m, double v0) {
    const double sigma = p.damping_N_s_per_m / (2.0 * m), w_d = std::sqrt(p.stiffness_N_per_m / m - sigma * sigma);
    double worst = 0;
    for (int n = 1; n <= L; ++n) {
      const double t = n * T, env = v0 * std::exp(-sigma * t);
      const double x = env / w_d * std::sin(w_d * t), v = env * (std::cos(w_d * t) - sigma / w_d * std::sin(w_d * t));
      worst = std::max(worst, std::hypot(w_d * (r.twins.dz[0][n] - x), r.twins.dzdot[0][n] - v) / env);
    }
    return worst;
  };
  const double rigid = worst_error(m_tot, p.mass_kg / m_tot * delta);
  const double bare = worst_error(p.mass_kg, delta), unshared = worst_error(m_tot, delta);
  // amplitude and angle of the measured state in the rigid model's normal form
  const double sigma = p.damping_N_s_per_m / (2.0 * m_tot), w_d = std::sqrt(p.stiffness_N_per_m / m_tot - sigma * sigma);
  auto amp = [&](int n) { return std::hypot(w_d * r.twins.dz[0][n], r.twins.dzdot[0][n] + sigma * r.twins.dz[0][n]); };
  auto angle = [&](int n) { return std::atan2(w_d * r.twins.dz[0][n], r.twins.dzdot[0][n] + sigma * r.twins.dz[0][n]); };
  const double decay = std::pow(amp(L) / amp(1), 1.0 / (L - 1));
  double turn = 0;  // unwrapped, periods 1..L
  for (int n = 2; n <= L; ++n) turn += std::remainder(angle(n) - angle(n - 1) - w_d * T, 2 * kPi) + w_d * T;
  turn /= L - 1;
  std::printf("low drive: delta = %.4g m/s; worst error %.3g (rigid grains) vs %.3g (m = M), %.3g (from (0, delta))\n"
              "  amplitude per period %.7f (exp(-s T) = %.7f), turn per period %.7f rad (w_d T = %.7f), first-period share %.5f (M/m_tot = %.5f)\n",
              delta, rigid, bare, unshared, decay, std::exp(-sigma * T), turn, w_d * T, amp(1) / (delta * std::exp(-sigma * T)), p.mass_kg / m_tot);
  EXPECT_LT(rigid, 1e-3) << "the separation is the rigid device's free oscillation";
  EXPECT_GT(bare, 20 * rigid) << "the grains' mass is in the frequency";
  EXPECT_GT(unshared, 10 * rigid) << "the grains took their share of the kick's momentum";
  EXPECT_NEAR(decay / std::exp(-sigma * T), 1.0, 1e-4);
  EXPECT_NEAR(turn / (w_d * T), 1.0, 1e-5);
}

struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("gdsweep_twins_" + std::to_string(::getpid()));
  Tmp() { fs::create_directories(dir); }
  ~Tmp() { fs::remove_all(dir); }
};

// Law: everything that evolves is in the checkpoint, the twins' whole Systems and the z' statistics
// of the period under way too: a run interrupted while a twin is active, half-way through the
// period that scales the next twin's kick, and resumed gives bit-identical twin rows and main results.
// The run file then holds /twins as specified (attributes, shapes) with those numbers.
TEST(Twins, CheckpointResumeMidTwinIsBitIdenticalAndTheRunFileHoldsTheTwins) {
  const Scene s = lively_scene();
  const RunResult reference = run_scene(s);
  ASSERT_EQ(reference.status, RunStatus::completed);

  const long long spp = steps_per_period(s), L = s.twins.periods;
  const long long start0 = reference.twins.start_period[0], start1 = reference.twins.start_period[1];
  ASSERT_LT(start1, start0 + L) << "the twins overlap";
  Tmp tmp;
  RunOptions o;
  o.checkpoint_path = (tmp.dir / "run").string();
  o.checkpoint_every_periods = 3;
  // Stop half-way through the period before the second twin's start (the run polls every
  // kStopPollSteps steps): the first twin is running, the z' statistics for the second twin's kick are half made.
  const long long polls = (start1 * spp - spp / 2 + kStopPollSteps - 1) / kStopPollSteps;
  int count = 0;
  o.stop_requested = [&] { return ++count == polls; };
  const RunResult first = run_scene(s, o);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  ASSERT_GT(first.provenance.steps, std::max(start0, start1 - 1) * spp);
  ASSERT_LT(first.provenance.steps, start1 * spp);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(first.twins.status[k].rfind("pending", 0), 0u) << first.twins.status[k];
  EXPECT_TRUE(std::isnan(first.twins.delta_zdot[1])) << "the second twin had not started";

  o.stop_requested = nullptr;
  const RunResult resumed = run_scene(s, o);
  EXPECT_EQ(resumed.provenance.resumed_from_step, first.provenance.steps);
  test::expect_same_run(reference, resumed);
  expect_same_twins(reference.twins, resumed.twins);

  const std::string path = (tmp.dir / "run.h5").string();
  write_run_file(resumed, path);
  const h5::File f(path, h5::File::Mode::read);
  const auto g = f.root().open_group("twins");
  EXPECT_EQ(g.attr_int("pairs"), 2);
  EXPECT_EQ(g.attr_int("periods"), L);
  EXPECT_EQ(g.attr_double("epsilon"), s.twins.epsilon);
  EXPECT_EQ(g.attr_string("perturbation"), "primary-mass velocity z' += epsilon * rms(z' - mean) of the preceding period");
  const auto starts = g.read_ints("start_period");
  EXPECT_EQ(std::vector<long long>(starts.begin(), starts.end()), reference.twins.start_period);
  EXPECT_EQ(g.read_doubles("delta_zdot"), reference.twins.delta_zdot);
  EXPECT_EQ(g.read_strings("status"), reference.twins.status);
  for (const char* name : {"dz", "dzdot"}) {
    std::size_t rows = 0, cols = 0;
    const auto v = g.read_matrix(name, rows, cols);
    ASSERT_EQ(rows, 2u);
    ASSERT_EQ(cols, static_cast<std::size_t>(L + 1));
    const auto& ref = std::string(name) == "dz" ? reference.twins.dz : reference.twins.dzdot;
    for (std::size_t k = 0; k < rows; ++k)
      EXPECT_EQ(std::vector<double>(v.begin() + k * cols, v.begin() + (k + 1) * cols), ref[k]) << name;
  }
}

// The settled stop's test (engine/twins/twins.hpp) on separations whose shape is known: a constant
// separation is flat at once; a decay to a floor is flat once both quarters lie on the floor; a
// separation that keeps growing never is; one that has grown (above 2 d_0) and levelled off is
// flat only from n = 2 min_periods on; an exactly zero separation is not a plateau.
TEST(Twins, SettledTestOnSeparationsOfKnownShape) {
  const int m = 12;
  auto rows = [](auto d) {
    std::vector<double> dz(65), dzdot(65);
    for (int n = 0; n <= 64; ++n) dz[n] = 0.6 * d(n), dzdot[n] = 0.8 * d(n) * 3.0;  // omega 3: |(dz, dzdot / 3)| = d
    return std::pair{dz, dzdot};
  };
  auto first_settled = [&](auto d) {
    const auto [dz, dzdot] = rows(d);
    for (int n = m; n <= 64; ++n)
      if (twin_settled(dz, dzdot, n, 3.0, m)) return n;
    return -1;
  };
  EXPECT_EQ(first_settled([](int) { return 0.1; }), m);
  // decay 0.5 per period onto a floor 0.01 (reached at n = 4): the quarters 7..9 and 10..12 are on it
  EXPECT_EQ(first_settled([](int n) { return std::max(0.01, 0.2 * std::pow(0.5, n)); }), m);
  // a slow decay, x0.9 per period: each quarter of w periods is 0.9^w below the one before, and
  // 0.9^-w < 1.5 needs w <= 3, that is n < 16
  EXPECT_EQ(first_settled([](int n) { return 0.2 * std::pow(0.9, n); }), m);
  EXPECT_EQ(first_settled([](int n) { return 0.2 * std::pow(0.85, n); }), -1);
  EXPECT_EQ(first_settled([](int n) { return 0.01 * std::pow(1.2, n); }), -1);
  // growth from 0.01 to a plateau 0.1 by n = 7: flat from n = 12 on, but grown, so from 24
  EXPECT_EQ(first_settled([](int n) { return std::min(0.1, 0.01 * std::pow(1.4, n)); }), 2 * m);
  EXPECT_EQ(first_settled([](int) { return 0.0; }), -1);
}

// Law: the settled stop changes how long each twin is followed, nothing else. A twin is the same
// deterministic copy whatever its length, so with twins.stop = "settled" the main run is
// bit-identical and every pair's rows 0..L_r are those of the fixed-length run bit for bit (NaN
// after); the pairs of one rung share L_r, and L_r is where the rung's first pair of the
// fixed-length run first passes twin_settled (or the cap).
TEST(Twins, SettledStopCutsEachRungWhereItsFirstPairIsFlat) {
  Scene fixed = lively_scene();
  fixed.time.periods = 34;
  fixed.twins.pairs = 2;
  fixed.twins.ladder = 2;
  fixed.twins.epsilon = 0.4;
  fixed.twins.periods = 24;
  Scene cut = fixed;
  cut.twins.stop = TwinStop::settled;
  cut.twins.min_periods = 8;
  validate_scene(fixed);
  validate_scene(cut);
  const RunResult a = run_scene(fixed), b = run_scene(cut);
  ASSERT_EQ(a.status, RunStatus::completed);
  test::expect_same_run(a, b);
  ASSERT_EQ(b.twins.pairs, 4);
  ASSERT_TRUE(b.twins.settled_stop);
  const double omega = 2.0 * kPi * fixed.drive.frequency_Hz;
  int cut_short = 0;
  for (int rung = 0; rung < 2; ++rung) {
    const long long expect = twin_settled_length(a.twins.dz[rung], a.twins.dzdot[rung], 24, omega, 8);
    cut_short += expect < 24;
    for (int k = rung; k < 4; k += 2) {
      EXPECT_EQ(b.twins.status[k], "ok");
      EXPECT_EQ(b.twins.periods_pair[k], expect) << "pair " << k;
      for (long long n = 0; n <= 24; ++n) {
        if (n <= expect) {
          EXPECT_EQ(b.twins.dz[k][n], a.twins.dz[k][n]) << "pair " << k << " row " << n;
          EXPECT_EQ(b.twins.dzdot[k][n], a.twins.dzdot[k][n]) << "pair " << k << " row " << n;
        } else {
          EXPECT_TRUE(std::isnan(b.twins.dz[k][n]) && std::isnan(b.twins.dzdot[k][n])) << "pair " << k << " row " << n;
        }
      }
    }
  }
  EXPECT_GT(cut_short, 0) << "no rung stopped before the cap: the test would not see the stop";

  // interrupted while the second rung's first pair is still undecided, and resumed: bit-identical
  Tmp tmp;
  RunOptions o;
  o.checkpoint_path = (tmp.dir / "run").string();
  o.checkpoint_every_periods = 4;
  const long long stop_step = (b.twins.start_period[1] + 5) * steps_per_period(cut);
  int count = 0;
  o.stop_requested = [&] { return ++count == (stop_step + kStopPollSteps - 1) / kStopPollSteps; };
  const RunResult first = run_scene(cut, o);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  o.stop_requested = nullptr;
  const RunResult resumed = run_scene(cut, o);
  test::expect_same_run(b, resumed);
  expect_same_twins(b.twins, resumed.twins);
  EXPECT_EQ(resumed.twins.periods_pair, b.twins.periods_pair);

  const std::string path = (tmp.dir / "run.h5").string();
  write_run_file(resumed, path);
  const auto g = h5::File(path, h5::File::Mode::read).root().open_group("twins");
  EXPECT_EQ(g.attr_string("stop"), "settled");
  EXPECT_EQ(g.attr_int("min_periods"), 8);
  const auto pp = g.read_ints("periods_pair");
  EXPECT_EQ(std::vector<long long>(pp.begin(), pp.end()), b.twins.periods_pair);
}

// Law: a twin that goes numerically unstable does not fail the main run: the main run completes
// with the results it has without twins, the twin's rows after the failure are NaN, its status
// says why. (A kick of 2000 times the rms speed throws the grains against the walls.)
// One twin kicked so hard (epsilon 2000) that it goes unstable while the main run stays sound.
Scene unstable_twin_scene() {
  Scene s = lively_scene();
  s.twins.pairs = 1;
  s.twins.epsilon = 2000;
  s.time.periods = 6;
  s.twins.periods = 3;
  validate_scene(s);
  return s;
}

TEST(Twins, UnstableTwinLeavesTheMainRunAlone) {
  const Scene s = unstable_twin_scene();
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  ASSERT_EQ(r.twins.pairs, 1);
  EXPECT_EQ(r.twins.status[0].rfind("unstable at step", 0), 0u) << r.twins.status[0];
  EXPECT_EQ(r.twins.dz[0][0], 0.0);
  EXPECT_TRUE(std::isnan(r.twins.dz[0].back()));
  EXPECT_TRUE(std::isnan(r.twins.dzdot[0].back()));
  Scene off = s;
  off.twins.pairs = 0;
  test::expect_same_run(run_scene(off), r);
}

// A twin that goes unstable shortly before the main run stops, between two period boundaries,
// reports its failure step as in the whole run (the twins keep pace with the main run's steps,
// not only with its period boundaries). Here the run is interrupted at the first poll
// (kStopPollSteps) after the twin's failure step, inside a period.
TEST(Twins, TwinFailingJustBeforeAnInterruptReportsItsStep) {
  const Scene s = unstable_twin_scene();
  const RunResult whole = run_scene(s);
  const std::string& status = whole.twins.status[0];
  ASSERT_EQ(status.rfind("unstable at step ", 0), 0u) << status;
  const long long failed_at = std::stoll(status.substr(17));
  const long long spp = steps_per_period(s);
  const long long poll = (failed_at / kStopPollSteps + 1) * kStopPollSteps;  // the first poll after the failure
  ASSERT_NE(poll % spp, 0) << "the stop must fall between two period boundaries";
  ASSERT_LT(poll, (failed_at / spp + 1) * spp) << "and before the boundary after the failure";
  RunOptions opt;
  long long polls = 0;
  opt.stop_requested = [&] { return ++polls * kStopPollSteps >= poll; };
  const RunResult stopped = run_scene(s, opt);
  ASSERT_EQ(stopped.status, RunStatus::interrupted);
  EXPECT_EQ(stopped.twins.status[0], status);
}

void expect_error(const std::string& toml, const std::string& key, const std::string& rule_part) {
  test::expect_scene_error(toml, key, rule_part);
}

// The [twins] keys: bad values are refused naming key, value and rule; the scenes twins cannot
// run in (prescribed drive, unaligned dt, no period before the window, a window too short) too.
TEST(Twins, SceneKeysAreValidated) {
  expect_error("[twins]\npairs = -1\n", "twins.pairs", "must be >= 0");
  expect_error("[twins]\npairs = 1.5\n", "twins.pairs", "must be an integer");
  expect_error("[twins]\npairs = 1001\n", "twins.pairs", "at most 1000");
  expect_error("[twins]\nperiods = 0\n", "twins.periods", "must be >= 1");
  expect_error("[twins]\npairs = 1000\nperiods = 10000\n[time]\nperiods = 20000\n", "twins.periods", "must not exceed 10000000");
  expect_error("[twins]\nepsilon = 0\n", "twins.epsilon", "must be > 0");
  expect_error("[twins]\nepsilon = -0.1\n", "twins.epsilon", "must be > 0");
  expect_error("[twins]\nepsilon = nan\n", "twins.epsilon", "must be finite");
  expect_error("[twins]\nepsilons = 0.1\n", "twins.epsilons", "did you mean twins.epsilon?");
  expect_error("[twins]\npairs = 2\n[drive]\nmode = \"prescribed\"\n", "twins.pairs", "drive.mode = \"spring_mass\"");
  expect_error("[twins]\npairs = 2\n[time]\nalign_dt_to_period = false\n", "twins.pairs", "time.align_dt_to_period = true");
  expect_error("[twins]\npairs = 2\n[time]\ntransient = 0\n", "twins.pairs", "one whole drive period before");
  // default time: 1.2 s with 0.2 s of transient at 15 Hz, measured periods 3..18 (15 periods)
  expect_error("[twins]\npairs = 2\nperiods = 16\n", "twins.periods", "needs twins.periods <= 15");
  EXPECT_NO_THROW(parse_scene_toml("[twins]\npairs = 2\nperiods = 15\n"));
  expect_error("[twins]\npairs = 2\nperiods = 15\nstop = \"flat\"\n", "twins.stop", "fixed");
  expect_error("[twins]\npairs = 2\nperiods = 15\nstop = \"settled\"\nmin_periods = 7\n", "twins.min_periods", "must lie in 8..twins.periods = 15");
  expect_error("[twins]\npairs = 2\nperiods = 10\nstop = \"settled\"\n", "twins.min_periods", "must lie in 8..twins.periods = 10");
  EXPECT_NO_THROW(parse_scene_toml("[twins]\npairs = 2\nperiods = 15\nstop = \"settled\"\nmin_periods = 8\n"));
  // twins off: the other keys are free (no window rule)
  EXPECT_NO_THROW(parse_scene_toml("[twins]\npairs = 0\nperiods = 500\n"));
}

// Start periods spread evenly over the window, start_k = p0 + round(k (p1 - L - p0) / max(P - 1, 1)),
// round half up (values worked out by hand from the formula); the resolved scene keeps [twins]
// and, when twins are off with their defaults, leaves the section out (run ids unchanged).
TEST(Twins, StartPeriodsAndResolvedScene) {
  Scene s = parse_scene_toml("[time]\nperiods = 30\ntransient_periods = 4\n[twins]\npairs = 4\nperiods = 12\n");
  EXPECT_EQ(twin_start_periods(s), (std::vector<long long>{4, 9, 13, 18}));  // 14 k / 3 = 0, 4.67, 9.33, 14
  s = parse_scene_toml("[time]\nperiods = 17\ntransient_periods = 4\n[twins]\npairs = 3\nperiods = 12\n");
  EXPECT_EQ(twin_start_periods(s), (std::vector<long long>{4, 5, 5}));  // k / 2 = 0, 0.5, 1
  s = parse_scene_toml("[time]\nperiods = 17\ntransient_periods = 4\n[twins]\npairs = 1\nperiods = 12\n");
  EXPECT_EQ(twin_start_periods(s), (std::vector<long long>{4}));
  const std::string text = scene_to_toml(s);
  EXPECT_NE(text.find("[twins]\npairs = 1\nperiods = 12\nepsilon = 0.050000000000000003\n"), std::string::npos) << text;
  EXPECT_EQ(scene_to_toml(parse_scene_toml(text.substr(text.find('\n') + 1))), text);
  EXPECT_EQ(scene_to_toml(preset_scene("flat")).find("[twins]"), std::string::npos);
  // the settled stop's keys are written only when it is on (fixed-length scenes keep their text)
  EXPECT_EQ(text.find("\nstop = "), std::string::npos);
  s = parse_scene_toml("[time]\nperiods = 30\ntransient_periods = 4\n[twins]\npairs = 2\nperiods = 20\nstop = \"settled\"\n");
  EXPECT_NE(scene_to_toml(s).find("stop = 'settled'\nmin_periods = 12\n"), std::string::npos) << scene_to_toml(s);
}


// ---- stop.when = "answer" (engine/MODEL.md §8.3): the engine asks RunOptions::answer once per
// measured period and ends the run where it says; the decision itself is the analysis's
// (tests/analysis/test_answer.cpp). Here a stand-in that stops at one period, as a pure function.

// The lively scene, long enough for the answer stop (100 measured periods), with fewer grains and
// short twins to keep the test short: 102 periods, 2 of transient; 3 twins of 6 periods.
Scene answer_scene() {
  Scene s = lively_scene();
  s.particles.count = 12;
  s.time.periods = 102;
  s.twins.pairs = 3;
  s.twins.periods = 6;
  s.stop.when = StopWhen::answer;
  validate_scene(s);
  return s;
}

// Law: with the stop on, the twins start after kAnswerExactPeriods measured periods and end by the
// period at which the section first holds kAnswerPeriods points, p0 + 99 (start_k = p0 + 32 +
// round(k (67 - L) / (P - 1)), worked out by hand); the hook is asked once per measured period boundary, in order, never at the end; the run ends at
// the boundary it says, status converged_early with its reason in RunResult and in the run file;
// the twins it cut short say so; resuming from a checkpoint taken before the stop gives the same
// run bit for bit and stops at the same period.
TEST(Twins, AnswerStopEndsWhereTheHookSaysAndResumesBitIdentical) {
  const Scene s = answer_scene();
  const long long p0 = first_measured_period(s), spp = steps_per_period(s);
  ASSERT_EQ(p0, 2);
  EXPECT_EQ(twin_start_periods(s), (std::vector<long long>{34, 65, 95}));  // 34 + round(k 61 / 2), half up
  const long long stop_at = 70;  // pair 1 (65..71) running, pair 2 (95..101) not started
  std::vector<long long> asked;
  RunOptions o;
  o.answer = [&](const AnswerView& v) {
    asked.push_back(v.period);
    EXPECT_EQ(v.recorder.strobe().back().period, v.period);  // the boundary's strobe point is in
    EXPECT_NE(v.twins, nullptr);
    AnswerDecision d;
    d.stop = v.period == stop_at;
    d.reason = "stand-in: period " + std::to_string(v.period);
    return d;
  };
  const RunResult ref = run_scene(s, o);
  ASSERT_EQ(ref.status, RunStatus::converged_early);
  EXPECT_EQ(ref.stop_reason, "stand-in: period 70");
  EXPECT_EQ(ref.provenance.steps, stop_at * spp);
  ASSERT_EQ(asked.size(), static_cast<std::size_t>(stop_at - p0));
  for (std::size_t i = 0; i < asked.size(); ++i) EXPECT_EQ(asked[i], p0 + 1 + static_cast<long long>(i));
  EXPECT_EQ(ref.fundamentals.periods, stop_at - p0);
  EXPECT_EQ(ref.period_sums.size(), static_cast<std::size_t>(stop_at - p0));
  EXPECT_EQ(ref.twins.status[0], "ok");
  for (int k : {1, 2}) EXPECT_EQ(ref.twins.status[k].rfind("not completed: the main run stopped once the answer was known", 0), 0u) << ref.twins.status[k];
  EXPECT_TRUE(std::isnan(ref.twins.delta_zdot[2]));

  // The per-period integrals sum to the run's own (eq. 3-4 over whole periods, dt aligned).
  std::complex<double> F, G;
  for (const auto& q : ref.period_sums) F += std::complex<double>(q[0], q[1]), G += std::complex<double>(q[2], q[3]);
  EXPECT_NEAR(2.0 * std::abs(F) / static_cast<double>(ref.period_sums.size()), ref.fundamentals.A_F, 1e-9 * ref.fundamentals.A_F);
  EXPECT_NEAR(2.0 * std::abs(G) / static_cast<double>(ref.period_sums.size()), ref.fundamentals.A_G, 1e-9 * ref.fundamentals.A_G);

  // Killed mid-run (a checkpoint every 4 periods, the stop requested half-way through period 50),
  // resumed: the same bits, the same stop.
  Tmp tmp;
  RunOptions c = o;
  c.checkpoint_path = (tmp.dir / "run").string();
  c.checkpoint_every_periods = 4;
  const long long polls = (50 * spp - spp / 2 + kStopPollSteps - 1) / kStopPollSteps;
  int count = 0;
  c.stop_requested = [&] { return ++count == polls; };
  asked.clear();
  const RunResult first = run_scene(s, c);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  EXPECT_TRUE(first.stop_reason.empty());
  c.stop_requested = nullptr;
  const RunResult resumed = run_scene(s, c);
  EXPECT_GT(resumed.provenance.resumed_from_step, 0);
  test::expect_same_run(ref, resumed);
  expect_same_twins(ref.twins, resumed.twins);
  EXPECT_EQ(resumed.stop_reason, ref.stop_reason);
  EXPECT_EQ(resumed.period_sums, ref.period_sums);

  const std::string path = (tmp.dir / "run.h5").string();
  write_run_file(resumed, path);
  const h5::File f(path, h5::File::Mode::read);
  EXPECT_EQ(f.root().attr_string("status"), "converged_early");
  const auto res = f.root().open_group("results");
  EXPECT_EQ(res.attr_string("stop_reason"), "stand-in: period 70");
  std::size_t rows = 0, cols = 0;
  const auto pi = res.read_matrix("period_integrals", rows, cols);
  EXPECT_EQ(rows, ref.period_sums.size());
  EXPECT_EQ(cols, 4u);
  EXPECT_EQ(pi[4 * 7 + 2], ref.period_sums[7][2]);
}

// Law: without a hook (or one that never stops) the run goes to its end, status completed, and the
// main run is bit for bit the run with the stop off (the stop changes only when it ends, and the
// twins' window, which the main run never reads); its run file has no stop_reason.
TEST(Twins, AnswerStopThatNeverStopsIsTheRunWithTheStopOff) {
  Scene s = answer_scene();
  s.time.periods = 102;
  RunOptions o;
  int calls = 0;
  const long long full = first_measured_period(s) + kAnswerPeriods - 1;  // the section's 100th point
  o.answer = [&](const AnswerView& v) {
    ++calls;
    if (v.period == full) EXPECT_EQ(v.twins->status, std::vector<std::string>(3, "ok")) << "every twin has finished by then";
    return AnswerDecision{};
  };
  const RunResult on = run_scene(s, o);
  EXPECT_EQ(calls, 99);  // periods 3..101: not at the end
  ASSERT_EQ(on.status, RunStatus::completed);
  EXPECT_TRUE(on.stop_reason.empty());
  Scene off = s;
  off.stop.when = StopWhen::end;
  const RunResult plain = run_scene(off);
  test::expect_same_run(on, plain);
  EXPECT_TRUE(plain.period_sums.empty());
  EXPECT_EQ(on.twins.status, std::vector<std::string>(3, "ok"));
}

// stop.when and its tolerances: validated (key, value, rule), written only when the stop is on.
TEST(Twins, AnswerStopKeysAreValidatedAndWrittenOnlyWhenOn) {
  const std::string ok = "[time]\nperiods = 110\ntransient_periods = 10\n[stop]\nwhen = \"answer\"\n";
  EXPECT_NO_THROW(parse_scene_toml(ok));
  expect_error("[stop]\nwhen = \"later\"\n", "stop.when", "must be one of: end, answer");
  expect_error("[time]\nperiods = 109\ntransient_periods = 10\n[stop]\nwhen = \"answer\"\n", "stop.when", "needs at least 100 measured periods");
  expect_error(ok + "early_stop = true\n", "stop.early_stop", "cannot be combined with stop.when");
  expect_error(ok + "eta_tolerance = 0\n", "stop.eta_tolerance", "must be > 0");
  expect_error(ok + "mass_ratio_tolerance = -1\n", "stop.mass_ratio_tolerance", "must be > 0");
  expect_error(ok + "[record]\nstrobe = false\n", "stop.when", "record.strobe = true");
  expect_error(ok + "[twins]\npairs = 3\nperiods = 68\n", "twins.periods", "must be at most 67");
  EXPECT_NO_THROW(parse_scene_toml(ok + "[twins]\npairs = 3\nperiods = 67\n"));
  expect_error(ok + "[twins]\npairs = 3\nperiods = 32\nstop = \"settled\"\n", "twins.stop", "cannot be combined with stop.when");
  // off: the text (and so run ids, settle keys, checkpoint hashes) of every other scene is unchanged
  const std::string off = scene_to_toml(preset_scene("flat"));
  EXPECT_EQ(off.find("when ="), std::string::npos) << off;
  EXPECT_EQ(off.find("eta_tolerance"), std::string::npos) << off;
  const std::string on = scene_to_toml(parse_scene_toml(ok + "eta_tolerance = 0.003\n"));
  EXPECT_NE(on.find("when = 'answer'\neta_tolerance = 0.0030000000000000001\nmass_ratio_tolerance = 0.02"), std::string::npos) << on;
  EXPECT_EQ(scene_to_toml(parse_scene_toml(on.substr(on.find('\n') + 1))), on);
}
}  // namespace
}  // namespace gds
