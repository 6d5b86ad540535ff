// The chaos verdict: known regular, quasi-periodic and chaotic systems, with and without noise,
// and the number of periods a reliable verdict needs.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/chaos_verdict.hpp"
#include "test_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;
using ga::Regime;

namespace {
ga::Section sub(const ga::Section& s, std::size_t a, std::size_t n) {
  ga::Section r = s;
  r.x.assign(s.x.begin() + static_cast<std::ptrdiff_t>(a), s.x.begin() + static_cast<std::ptrdiff_t>(a + n));
  if (!s.v.empty()) r.v.assign(s.v.begin() + static_cast<std::ptrdiff_t>(a), s.v.begin() + static_cast<std::ptrdiff_t>(a + n));
  return r;
}
ga::Section scalar(std::vector<double> x) {
  ga::Section s;
  s.x = std::move(x);
  return s;
}
gt::Trajectory duffing(double gamma, std::size_t periods, double noise = 0.0, std::uint64_t seed = 1) {
  auto tr = gt::duffing(0.3, -1.0, 1.0, gamma, 1.2, periods, 300, 50);
  if (noise > 0) {
    gt::add_noise(tr.x, noise, seed);
    gt::add_noise(tr.v, noise, seed + 1);
  }
  return tr;
}
}  // namespace

// A pure sine response: period 1, and the 0-1 test sees a constant section (K = 0).
TEST(Verdict, PureSineIsPeriodOne) {
  std::vector<double> z, zd;
  const double w = 2 * std::numbers::pi * 15, dt = 1.0 / (15 * 40);
  for (int i = 0; i <= 40 * 250; ++i) z.push_back(1e-3 * std::cos(w * i * dt)), zd.push_back(-1e-3 * w * std::sin(w * i * dt));
  const auto v = ga::classify_trajectory(z, zd, dt, w);
  EXPECT_EQ(v.regime, Regime::periodic);
  EXPECT_EQ(v.period, 1u);
  ASSERT_TRUE(v.zero_one);
  EXPECT_NEAR(v.zero_one->K, 0.0, 1e-12);
  ASSERT_TRUE(v.spectrum);
  EXPECT_GT(v.spectrum->harmonic_fraction, 0.999999);
}

// Two incommensurate frequencies (drive 1, second frequency sqrt 2): quasi-periodic, K ~ 0.
TEST(Verdict, TwoIncommensurateFrequenciesQuasiPeriodic) {
  std::vector<double> z, zd;
  const double dt = 2 * std::numbers::pi / 40, s2 = std::sqrt(2.0);
  for (int i = 0; i <= 40 * 400; ++i) {
    const double t = i * dt;
    z.push_back(std::sin(t) + 0.5 * std::sin(s2 * t));
    zd.push_back(std::cos(t) + 0.5 * s2 * std::cos(s2 * t));
  }
  const auto v = ga::classify_trajectory(z, zd, dt, 1.0);
  EXPECT_EQ(v.regime, Regime::quasi_periodic) << v.summary;
  EXPECT_LT(std::abs(v.zero_one->K), 0.2);
  EXPECT_LT(std::abs(v.lyapunov->exponent), 0.05);
}

// Logistic map r = 4: lambda = ln 2, K -> 1, deterministic -> chaotic.
TEST(Verdict, LogisticChaotic) {
  const auto v = ga::classify_section(scalar(gt::logistic(4.0, 1000)));
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
  EXPECT_GT(v.zero_one->K, 0.9);
  EXPECT_NEAR(v.lyapunov->exponent, std::numbers::ln2, 0.05 * std::numbers::ln2);
  EXPECT_LT(v.determinism->error, 0.05);
}

// Logistic map r = 3.83, inside the period-3 window (opens at 1 + sqrt 8 = 3.8284): period 3, K ~ 0.
TEST(Verdict, LogisticPeriodThree) {
  const auto v = ga::classify_section(scalar(gt::logistic(3.83, 1000)));
  EXPECT_EQ(v.regime, Regime::periodic);
  EXPECT_EQ(v.period, 3u);
  EXPECT_LT(std::abs(v.zero_one->K), 0.1);
}

// Forced Duffing (delta 0.3, alpha -1, beta 1, w 1.2): gamma = 0.2 period 1, gamma = 0.5 the
// chaotic (Ueda/Holmes-type) attractor. Verdicts on the stroboscopic series.
TEST(Verdict, DuffingPeriodicAndChaotic) {
  auto tr = duffing(0.2, 300);
  auto v = ga::classify_trajectory(tr.x, tr.v, tr.dt, 1.2);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.period, 1u);
  tr = duffing(0.5, 600);
  v = ga::classify_trajectory(tr.x, tr.v, tr.dt, 1.2);
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
  EXPECT_GT(v.zero_one->K, 0.9);
  EXPECT_GT(v.lyapunov->exponent, 0.2);  // per drive period
  EXPECT_GT(v.spectrum->broadband_fraction, 0.1);
}

// Noise must not decide. (a) Periodic Duffing + 3 % Gaussian noise on z and z': K on the section
// is ~1 (noise is diffusive) and Rosenstein is positive, but the Poincare dispersion is the noise
// level with unpredictable residuals -> periodic.
TEST(Verdict, NoisyPeriodicStaysPeriodic) {
  const auto tr = duffing(0.2, 300, 0.03, 11);
  const auto v = ga::classify_trajectory(tr.x, tr.v, tr.dt, 1.2);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.period, 1u);
  EXPECT_GT(v.zero_one->K, 0.8);  // the 0-1 test alone would have said chaos
  EXPECT_LT(v.poincare.dispersion[1], 0.06);
}

// (b) Chaotic series + 3 % noise stay chaotic: determinism survives (E ~ 0.1-0.2 vs 1 for surrogates).
TEST(Verdict, NoisyChaosStaysChaotic) {
  const auto tr = duffing(0.5, 600, 0.03, 21);
  auto v = ga::classify_trajectory(tr.x, tr.v, tr.dt, 1.2);
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
  auto x = gt::logistic(4.0, 1000);
  gt::add_noise(x, 0.03, 22);
  v = ga::classify_section(scalar(x));
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
}

// (c) Pure noise: K ~ 1 and a positive Rosenstein slope, like chaos, but no determinism above the
// shuffled-surrogate floor -> undetermined / noise_dominated (never periodic, never chaotic).
TEST(Verdict, PureNoiseIsNoiseDominated) {
  for (int two_d = 0; two_d < 2; ++two_d) {
    ga::Section s = scalar(gt::gaussian_noise(500, 31));
    if (two_d) s.v = gt::gaussian_noise(500, 32);
    const auto v = ga::classify_section(s);
    EXPECT_EQ(v.regime, Regime::undetermined) << v.summary;
    EXPECT_EQ(v.reason, ga::VerdictReason::noise_dominated);
    EXPECT_GT(v.zero_one->K, 0.9);
    EXPECT_GT(v.lyapunov->exponent, 0.5);
    EXPECT_GT(v.determinism->error, 0.8);
  }
}

// Issue 12: a verdict from 100 measured periods. Fewer: undetermined (too_few_periods) unless the
// section is exactly periodic (D_k at round-off level needs no statistics; 32 points suffice).
// (Before issue 12 a chaotic verdict needed 200 points and logistic(4, 100) was too_few_periods.)
TEST(Verdict, TooFewPeriods) {
  auto v = ga::classify_section(scalar(gt::logistic(4.0, 20)));
  EXPECT_EQ(v.regime, Regime::undetermined);
  EXPECT_EQ(v.reason, ga::VerdictReason::too_few_periods);
  EXPECT_NE(v.reason_text.find("run more periods"), std::string::npos) << v.reason_text;
  EXPECT_EQ(ga::classify_section(scalar(gt::logistic(3.83, 40))).regime, Regime::periodic);
  v = ga::classify_section(scalar(gt::logistic(4.0, 99)));
  EXPECT_EQ(v.reason, ga::VerdictReason::too_few_periods);
  v = ga::classify_section(scalar(gt::logistic(4.0, 100)));
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
}

// Periods needed (README): with the default thresholds, 20 independent windows of each kind at
// N = min_periods (100) periods are all classified right: Duffing chaos, Duffing chaos + 3 % noise,
// a quasi-periodic golden-mean rotation, pure noise (never chaotic), and a period-4 orbit with 3 %
// measurement noise when that known noise level is passed as the jitter floor (the API hook for a
// floor measured elsewhere). A noisy (not exact) period-4 window of 32 points is too short now
// (issue 12: a D_k from fewer than 100 correlated points has no meaningful interval). At N = 40
// the chaotic windows are not all right (the 0-1 test and the Lyapunov fit are too short).
TEST(Verdict, PeriodsNeeded) {
  const ga::VerdictOptions def;
  const auto chaos = duffing(0.5, 20 * def.min_periods + 10, 0.0, 1);
  const auto cs = ga::stroboscopic_section(chaos.x, chaos.v, chaos.dt, 1.2, 0);
  const auto p4 = duffing(0.29, 20 * def.min_periods + 10, 0.03, 5);
  ga::VerdictOptions with_floor = def;
  with_floor.jitter_floor = 0.03;  // the added measurement noise, per coordinate = its dispersion
  const auto ps = ga::stroboscopic_section(p4.x, p4.v, p4.dt, 1.2, 0);
  int chaos_ok = 0, chaos_noisy_ok = 0, qp_ok = 0, noise_chaotic = 0, p4_ok = 0;
  const std::size_t N = def.min_periods;
  for (int r = 0; r < 20; ++r) {
    ga::Section c = sub(cs, static_cast<std::size_t>(r) * N, N);
    chaos_ok += ga::classify_section(c, def).regime == Regime::chaotic;
    gt::add_noise(c.x, 0.03, 100 + r);
    gt::add_noise(c.v, 0.03, 200 + r);
    chaos_noisy_ok += ga::classify_section(c, def).regime == Regime::chaotic;
    ga::Section q;
    const double th = std::numbers::pi * (std::sqrt(5.0) - 1) * (1 + 0.01 * r);
    for (std::size_t i = 0; i < N; ++i) {
      q.x.push_back(0.5 * std::sin(th * static_cast<double>(i)) + 0.2 * std::cos(2 * th * static_cast<double>(i)));
      q.v.push_back(std::cos(th * static_cast<double>(i)));
    }
    q.scale_x = 0.8, q.scale_v = 0.9;
    qp_ok += ga::classify_section(q, def).regime == Regime::quasi_periodic;
    noise_chaotic += ga::classify_section(scalar(gt::gaussian_noise(N, 300 + r)), def).regime == Regime::chaotic;
    const auto v4 = ga::classify_section(sub(ps, static_cast<std::size_t>(r) * N, N), with_floor);
    p4_ok += v4.regime == Regime::periodic && v4.period == 4 && v4.evidence.floor_source == "caller";
    if (r == 0) {
      const auto short4 = ga::classify_section(sub(ps, 0, def.min_periods_periodic), with_floor);
      EXPECT_EQ(short4.reason, ga::VerdictReason::too_few_periods) << short4.summary;
    }
  }
  EXPECT_EQ(chaos_ok, 20);
  EXPECT_EQ(chaos_noisy_ok, 20);
  EXPECT_EQ(qp_ok, 20);
  EXPECT_EQ(noise_chaotic, 0);
  EXPECT_EQ(p4_ok, 20);

  ga::VerdictOptions shortopt;
  shortopt.min_periods = 40;
  int short_ok = 0;
  for (int r = 0; r < 40; ++r) short_ok += ga::classify_section(sub(cs, static_cast<std::size_t>(r) * 40, 40), shortopt).regime == Regime::chaotic;
  EXPECT_LT(short_ok, 40);
}
