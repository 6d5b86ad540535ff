// Stroboscopic sections: period detection, quasi-periodic curves, robustness to noise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "analysis/poincare.hpp"
#include "test_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;

namespace {
ga::Section duffing_section(double gamma, std::size_t periods, double noise = 0.0, std::uint64_t seed = 1) {
  auto tr = gt::duffing(0.3, -1.0, 1.0, gamma, 1.2, periods, 300, 50);
  if (noise > 0) {
    gt::add_noise(tr.x, noise, seed);
    gt::add_noise(tr.v, noise, seed + 1);
  }
  return ga::stroboscopic_section(tr.x, tr.v, tr.dt, 1.2, 0);
}
}  // namespace

// Known result (forced Duffing, delta = 0.3, alpha = -1, beta = 1, w = 1.2; the textbook sequence
// of examples, e.g. in the Wikipedia "Duffing equation" article): period 1 at gamma = 0.20,
// period 2 at 0.28, period 4 at 0.29 (period doubling), period 5 at 0.37, chaos at 0.50, period 2
// again at 0.65. Our RK4 runs (attractor reached from (0.1, 0), 300 periods of transient)
// reproduce every one of them.
TEST(Poincare, DuffingPeriods) {
  const std::vector<std::pair<double, std::size_t>> cases{{0.20, 1}, {0.28, 2}, {0.29, 4}, {0.37, 5}, {0.65, 2}};
  for (const auto& [gamma, k] : cases) {
    const auto r = ga::analyse_section(duffing_section(gamma, 120));
    EXPECT_EQ(r.kind, ga::SectionKind::periodic) << gamma;
    EXPECT_EQ(r.period, k) << gamma;
    EXPECT_LT(r.dispersion[k], 1e-6) << gamma;
  }
}

// Measurement noise of 5 % of the attractor size per coordinate leaves a period-4 orbit period-4:
// the dispersion about the 4 cluster centres is the noise level and the residual is unpredictable.
TEST(Poincare, NoisyPeriodFour) {
  const auto r = ga::analyse_section(duffing_section(0.29, 200, 0.05, 7));
  EXPECT_EQ(r.kind, ga::SectionKind::periodic);
  EXPECT_EQ(r.period, 4u);
  EXPECT_NEAR(r.dispersion[4], 0.05, 0.02);
  EXPECT_GT(r.residual_error[4], 0.85);
  EXPECT_FALSE(r.converging);
}

// The chaotic Duffing section (gamma = 0.5) fills its attractor: no period, not a circle map.
TEST(Poincare, ChaoticDuffingIsScattered) {
  const auto r = ga::analyse_section(duffing_section(0.5, 400));
  EXPECT_EQ(r.kind, ga::SectionKind::scattered);
  EXPECT_GT(r.dispersion[1], 0.5);
  EXPECT_LT(r.order[1], 0.3);
}

// x(t) = sin t + 0.5 sin(sqrt2 t) strobed at T = 2 pi: an ellipse traversed by an irrational
// rotation - order preserving, quasi-periodic with one loop.
TEST(Poincare, QuasiPeriodicEllipse) {
  std::vector<double> x, v;
  const double dt = 2 * std::numbers::pi / 40;
  for (int i = 0; i <= 40 * 300; ++i) {
    const double t = i * dt, s2 = std::sqrt(2.0);
    x.push_back(std::sin(t) + 0.5 * std::sin(s2 * t));
    v.push_back(std::cos(t) + 0.5 * s2 * std::cos(s2 * t));
  }
  const auto s = ga::stroboscopic_section(x, v, dt, 1.0, 0);
  EXPECT_EQ(s.size(), 301u);
  const auto r = ga::analyse_section(s);
  EXPECT_EQ(r.kind, ga::SectionKind::quasi_periodic);
  EXPECT_EQ(r.period, 1u);
  EXPECT_GT(r.order[1], 0.95);
}

// Banded chaos (logistic r = 3.6, two bands, Lyapunov > 0) clusters about 2 centres but the
// residual inside the bands is deterministic: it must not be called period-2.
TEST(Poincare, BandedChaosIsNotPeriodic) {
  ga::Section s;
  s.x = gt::logistic(3.6, 1000);
  const auto r = ga::analyse_section(s);
  EXPECT_LT(r.dispersion[2], r.dispersion[1]);
  EXPECT_NE(r.kind, ga::SectionKind::periodic);
}

// Period-3 window of the logistic map, and its noisy version (3 % of the series' spread).
TEST(Poincare, LogisticPeriodThree) {
  ga::Section s;
  s.x = gt::logistic(3.83, 300);
  auto r = ga::analyse_section(s);
  EXPECT_EQ(r.kind, ga::SectionKind::periodic);
  EXPECT_EQ(r.period, 3u);
  gt::add_noise(s.x, 0.03, 5);
  r = ga::analyse_section(s);
  EXPECT_EQ(r.kind, ga::SectionKind::periodic);
  EXPECT_EQ(r.period, 3u);
}

// A slowly decaying transient about a period-1 point is periodic ("converging"), not scattered.
TEST(Poincare, DecayingTransientIsPeriodic) {
  ga::Section s;
  for (int i = 0; i < 200; ++i) {
    const double a = 0.1 * std::exp(-0.01 * i);
    s.x.push_back(1.0 + a * std::cos(0.9 * i));
    s.v.push_back(a * std::sin(0.9 * i));
  }
  s.scale_x = s.scale_v = 1.0;
  const auto r = ga::analyse_section(s);
  EXPECT_EQ(r.kind, ga::SectionKind::periodic);
  EXPECT_EQ(r.period, 1u);
}

// Interpolated strobe: a sine with a non-integer number of samples per period is sampled at the
// same phase every period. Bound of 4-point Lagrange interpolation in the central interval:
// max|(s+1)s(s-1)(s-2)|/4! (w dt)^4 |amplitude| = (9/16)/24 (w dt)^4 |amplitude|.
TEST(Poincare, StroboscopicInterpolation) {
  const double w = 1.3, dt = 2 * std::numbers::pi / w / 37.37;
  std::vector<double> x, v;
  for (int i = 0; i < 4000; ++i) x.push_back(std::cos(w * i * dt + 0.4)), v.push_back(-w * std::sin(w * i * dt + 0.4));
  const auto s = ga::stroboscopic_section(x, v, dt, w, 10);
  const double t0 = 10 * dt, bound = 9.0 / 16.0 / 24.0 * std::pow(w * dt, 4);
  double worst = 0.0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    EXPECT_LE(std::abs(s.x[j] - std::cos(w * t0 + 0.4)), bound);
    EXPECT_LE(std::abs(s.v[j] + w * std::sin(w * t0 + 0.4)), w * bound);
    worst = std::max(worst, std::abs(s.x[j] - std::cos(w * t0 + 0.4)));
  }
  EXPECT_GT(worst, 0.1 * bound);  // the interpolation is really exercised (not on the samples)
  EXPECT_NEAR(s.scale_x, std::sqrt(0.5), 0.01);
}

// One cluster whose small scatter is deterministic (a logistic-map wobble of 2 % about a fixed
// point) has D_k ~ D_1 for every k: it must never be called period k > 1 (seen on short cone
// runs before the divisor rule: "period 3" and "period 5" with D_3 = D_1).
TEST(Poincare, SingleClusterWithStructuredScatterIsNotPeriodK) {
  const auto x = gt::logistic(4.0, 400);
  ga::Section s;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    s.x.push_back(1.0 + 0.02 * x[i]);
    s.v.push_back(-1.0 + 0.02 * x[i + 1]);
  }
  s.scale_x = s.scale_v = 1.0;
  const ga::PoincareResult r = ga::analyse_section(s);
  EXPECT_FALSE(r.kind == ga::SectionKind::periodic && r.period > 1) << "period " << r.period;
  // (without the divisor rule, divisor_ratio = 1e300, this section was called period 6)
}

// A period-1 response with the small correlated scatter the grains give (AR(1) noise, rho = 0.9,
// 1.5 % of the attractor size per coordinate) is periodic: its residuals are predictable from
// one period to the next, so the white-noise residual test alone would not accept it.
TEST(Poincare, TightClusterWithCorrelatedNoiseIsPeriodOne) {
  const auto e1 = gt::gaussian_noise(300, 11), e2 = gt::gaussian_noise(300, 12);
  ga::Section s;
  double a = 0, b = 0;
  for (std::size_t i = 0; i < e1.size(); ++i) {
    a = 0.9 * a + std::sqrt(1 - 0.81) * e1[i];
    b = 0.9 * b + std::sqrt(1 - 0.81) * e2[i];
    s.x.push_back(1.0 + 0.015 * a);
    s.v.push_back(-1.0 + 0.015 * b);
  }
  s.scale_x = s.scale_v = 1.0;
  const ga::PoincareResult r = ga::analyse_section(s);
  EXPECT_EQ(r.kind, ga::SectionKind::periodic);
  EXPECT_EQ(r.period, 1u);
  // (with noisy_tol = 0, the white-noise residual test alone, this section was called scattered)
}
