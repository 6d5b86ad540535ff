// Runs that stop when the answer is known (analysis/answer.hpp, stop.when = "answer"): the
// intervals of eta and m/m_p on signals of known variance, and real engine runs whose stop the
// analysis decides, against `gdsweep analyse` of the run file they leave (analyse_run_file).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/answer.hpp"
#include "analysis/run_analysis.hpp"
#include "engine/common/rng.hpp"
#include "engine/run/run.hpp"
#include "engine/output/run_output.hpp"
#include "engine/scene/scene_io.hpp"

namespace ga = gds::analysis;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".h5")).string();
}

// Per-period integrals F_k = F0 (1 + s a_k), G_k = G0 with a_k complex white (or AR(1), rho) noise:
// eta = tan(arg G0 + pi - arg F), whose first-order error is the phase noise of F: SD of the mean
// over n periods sigma_phi = s / sqrt(2 n) (white), times sqrt((1 + rho) / (1 - rho)) for AR(1).
std::vector<std::array<double, 4>> noisy_periods(gds::Rng& rng, std::size_t n, double s, double rho, std::complex<double> F0,
                                                 std::complex<double> G0) {
  std::vector<std::array<double, 4>> out;
  std::complex<double> a;
  const double c = std::sqrt(1.0 - rho * rho);
  for (std::size_t k = 0; k < n; ++k) {
    const std::complex<double> w(rng.normal() / std::numbers::sqrt2, rng.normal() / std::numbers::sqrt2);
    a = k == 0 ? w : rho * a + c * w;
    const std::complex<double> F = F0 * (1.0 + s * a);
    out.push_back({F.real(), F.imag(), G0.real(), G0.imag()});
  }
  return out;
}

// Law: for white per-period noise the 90 % block-bootstrap interval of eta covers the true value in
// about 90 % of independent series (binomial 200 x 0.9 = 180 +- 4.2; accepted 168..192, 3 SD), its
// mean half-width is 1.645 sigma_eta (sigma_eta = (1 + eta^2) s / sqrt(2 n)) within 15 %; for AR(1)
// rho = 0.6 the half-width grows by about sqrt((1 + rho) / (1 - rho)) = 2 (accepted 1.5..2.5: the
// bootstrap's block length comes from the measured tau); m/m_p's point value is eq. 6 of the sums.
TEST(Answer, EtaIntervalOnASignalOfKnownVariance) {
  const double delta = 0.1, M = 2.0, m_p = 0.5, s = 0.02;
  const std::complex<double> G0(-3.0, 0.0), F0 = std::polar(7.0, -delta);  // arg G0 = pi: eta = tan(delta)
  const double eta0 = std::tan(delta), sigma = (1.0 + eta0 * eta0) * s / std::sqrt(2.0 * 100.0);
  gds::Rng rng = gds::Rng::from_seed(2026);
  int covered = 0;
  double half = 0.0;
  for (int r = 0; r < 200; ++r) {
    const auto pp = noisy_periods(rng, 100, s, 0.0, F0, G0);
    const ga::FundamentalsInterval fi = ga::fundamentals_interval(pp, M, m_p);
    covered += fi.eta_lo <= eta0 && eta0 <= fi.eta_hi ? 1 : 0;
    half += fi.eta_half_width() / 200.0;
  }
  std::printf("white: covered %d/200, mean half-width %.3g (1.645 sigma %.3g)\n", covered, half, 1.645 * sigma);
  EXPECT_GE(covered, 168);
  EXPECT_LE(covered, 192);
  EXPECT_NEAR(half / (1.645 * sigma), 1.0, 0.15);

  double half_ar = 0.0;
  for (int r = 0; r < 100; ++r) half_ar += ga::fundamentals_interval(noisy_periods(rng, 100, s, 0.6, F0, G0), M, m_p).eta_half_width() / 100.0;
  std::printf("AR(1) 0.6: mean half-width %.3g, %.2f x white\n", half_ar, half_ar / half);
  EXPECT_GT(half_ar / half, 1.5);
  EXPECT_LT(half_ar / half, 2.5);

  const std::vector<std::array<double, 4>> exact(50, {F0.real(), F0.imag(), G0.real(), G0.imag()});
  const ga::FundamentalsInterval fe = ga::fundamentals_interval(exact, M, m_p);
  EXPECT_NEAR(fe.eta, eta0, 1e-12);
  EXPECT_NEAR(fe.mass_ratio, (7.0 / 3.0 - M) / m_p, 1e-12);
  EXPECT_NEAR(fe.eta_half_width(), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(ga::fundamentals_interval(std::vector<std::array<double, 4>>(7, exact[0]), M, m_p).eta_lo)) << "fewer than 8 periods";
}

// Law (b): the stop waits for the intervals. A section exactly periodic from the start (the verdict
// is decided from 32 points on) with per-period noise whose eta half-width falls below
// stop.eta_tolerance only after ~100 periods: the loop stops at the first period whose interval
// (fundamentals_interval on the periods so far) is below the tolerance, not at 32 and not later.
TEST(Answer, StopWaitsForTheIntervals) {
  const double delta = 0.1, s = 0.0385, tol = 0.003;
  gds::Rng rng = gds::Rng::from_seed(99);
  const std::size_t N = 400;
  const auto pp = noisy_periods(rng, N, s, 0.0, std::polar(7.0, -delta), {-3.0, 0.0});
  auto half_width = [&](std::size_t n) {
    return ga::fundamentals_interval(std::vector<std::array<double, 4>>(pp.begin(), pp.begin() + static_cast<std::ptrdiff_t>(n)), 2.0, 0.5)
        .eta_half_width();
  };
  std::size_t first = 0;  // the first period count >= 31 (32 section points) with the interval below tol
  for (std::size_t n = 31; n <= N && !first; ++n)
    if (half_width(n) < tol) first = n;
  ASSERT_GT(first, 60u) << "the noise was meant to keep the interval open past the verdict's 32 points";
  ga::RunSoFar run;
  run.frequency_Hz = 1.0 / (2.0 * std::numbers::pi);
  run.periods = static_cast<double>(N + 1);
  run.have_results = true;
  run.v.have_A_G = true;
  run.v.A_G = std::numbers::sqrt2;  // scales 1, 1 (the section's normalisation without signals)
  run.v.have_strobe = true;
  gds::StopConfig stop;
  stop.when = gds::StopWhen::answer;
  stop.eta_tolerance = tol;
  stop.mass_ratio_tolerance = 1.0;
  long long stopped = -1;
  for (std::size_t p = 0; p <= N && stopped < 0; ++p) {
    run.v.strobe_z.push_back(0.3), run.v.strobe_zdot.push_back(-0.2), run.v.measured.push_back(1);
    run.measured_periods = static_cast<long long>(p);
    const std::vector<std::array<double, 4>> sums(pp.begin(), pp.begin() + static_cast<std::ptrdiff_t>(p));
    const gds::AnswerDecision d = ga::decide_answer(run, sums, stop, 2.0, 0.5, static_cast<long long>(p));
    if (d.stop) {
      stopped = static_cast<long long>(p);
      std::printf("stopped at %zu periods: %s\n", p, d.reason.c_str());
      EXPECT_NE(d.reason.find("verdict periodic 1"), std::string::npos) << d.reason;
    }
  }
  EXPECT_EQ(stopped, static_cast<long long>(first));
}

// A real run with the stop on and the analysis deciding: the device without grains is exactly
// periodic, so the verdict is decided at kAnswerExactPeriods (32) section points, before any twin
// starts (they would start at p0 + 32); the run file says why it stopped, and `gdsweep analyse` of
// it (analyse_run_file) gives the verdict the loop decided, from the same 32 points; killed and
// resumed, it stops at the same step for the same reason.
TEST(Answer, ExactlyPeriodicRunStopsAt32PointsAndTheFileAgrees) {
  gds::Scene s = gds::load_scene("flat");
  s.particles.count = 0;
  s.time.dt_s = 2e-5;  // (no grains: the drive's resolution alone bounds the step)
  s.time.periods = 110;
  s.time.transient_periods = 10;
  s.record.signals = {gds::Signal::F, gds::Signal::Gamma, gds::Signal::z, gds::Signal::zdot};
  s.record.sample_rate_Hz = 1000.0;
  s.twins.pairs = 3;
  s.twins.ladder = 3;
  s.twins.epsilon = 0.2;
  s.twins.periods = 32;
  s.stop.when = gds::StopWhen::answer;
  gds::validate_scene(s);
  gds::RunOptions o;
  o.answer = ga::answer_hook();
  const gds::RunResult run = gds::run_scene(s, o);
  ASSERT_EQ(run.status, gds::RunStatus::converged_early) << run.failure.reason;
  std::printf("%s\n", run.stop_reason.c_str());
  EXPECT_EQ(run.provenance.steps, (10 + 31) * gds::steps_per_period(s));  // 32 strobe points: periods 10..41
  EXPECT_NE(run.stop_reason.find("verdict periodic 1 from 32 section points"), std::string::npos) << run.stop_reason;
  for (const auto& st : run.twins.status) EXPECT_EQ(st.rfind("not completed", 0), 0u) << st;
  // Killed mid-run (the stop requested at the 15th poll, about period 18; a checkpoint then) and
  // resumed: the same stop, the same reason, the same results bit for bit.
  {
    const std::string ck = temp_path("answer_exact_ck");
    gds::RunOptions c = o;
    c.checkpoint_path = ck;
    int polls = 0;
    c.stop_requested = [&] { return ++polls == 15; };
    const gds::RunResult first = gds::run_scene(s, c);
    ASSERT_EQ(first.status, gds::RunStatus::interrupted);
    c.stop_requested = nullptr;
    const gds::RunResult resumed = gds::run_scene(s, c);
    EXPECT_GT(resumed.provenance.resumed_from_step, 0);
    EXPECT_EQ(resumed.status, run.status);
    EXPECT_EQ(resumed.provenance.steps, run.provenance.steps);
    EXPECT_EQ(resumed.stop_reason, run.stop_reason);
    EXPECT_EQ(resumed.fundamentals.eta, run.fundamentals.eta);
    EXPECT_EQ(resumed.fundamentals.mass_ratio, run.fundamentals.mass_ratio);
    EXPECT_EQ(resumed.period_sums, run.period_sums);
    for (const char* ext : {".a", ".b"}) std::filesystem::remove(ck + ext);
  }
  const std::string path = temp_path("answer_exact");
  gds::write_run_file(run, path);
  const ga::RunAnalysis a = ga::analyse_run_file(path);
  EXPECT_EQ(a.verdict.regime, ga::Regime::periodic) << a.verdict.summary;
  EXPECT_EQ(a.verdict.period, 1u);
  EXPECT_EQ(a.verdict.periods, 32u);
  std::filesystem::remove(path);
}

// Law: what the loop judges is what the file holds. A run with grains and twins, the real decision
// recorded at every measured period but the run stopped at a fixed one (102, after the twins'
// window; 92 measured, so every verdict is too_few_periods, and then again at the end with all
// points): verdict_so_far on the engine's view gives, to the character, the summary that
// analyse_run_file gives the run file written after the stop.
TEST(Answer, TheLoopJudgesWhatTheFileHolds) {
  gds::Scene s = gds::load_scene("obstacles");
  s.particles.count = 12;
  s.drive.amplitude_m = 0.1 * 0.003;
  s.time.periods = 110;
  s.time.transient_periods = 2;
  s.record.signals = {gds::Signal::z, gds::Signal::zdot};
  s.record.sample_rate_Hz = 500;
  s.twins.pairs = 3;
  s.twins.periods = 12;
  s.stop.when = gds::StopWhen::answer;
  gds::validate_scene(s);
  for (const long long stop_at : {60LL, 109LL}) {
    std::string judged;
    gds::RunOptions o;
    o.answer = [&](const gds::AnswerView& v) {
      gds::AnswerDecision d;
      if (v.period == stop_at) {
        judged = ga::verdict_so_far(ga::run_so_far(v)).verdict.summary;
        d.stop = true;
      }
      return d;
    };
    const gds::RunResult run = gds::run_scene(s, o);
    ASSERT_EQ(run.status, gds::RunStatus::converged_early);
    const std::string path = temp_path("answer_judged");
    gds::write_run_file(run, path);
    const ga::RunAnalysis a = ga::analyse_run_file(path);
    std::printf("stopped at %lld: %s\n", stop_at, a.verdict.summary.c_str());
    EXPECT_EQ(judged, a.verdict.summary);
    EXPECT_FALSE(judged.empty());
    std::filesystem::remove(path);
  }
}

}  // namespace
