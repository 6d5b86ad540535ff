// Largest Lyapunov exponent: Rosenstein from data, Benettin from a renormalised twin trajectory.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/lyapunov.hpp"
#include "engine/common/rng.hpp"
#include "test_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;

// Known result: the logistic map at r = 4 has lambda = ln 2 (conjugate to the tent map).
TEST(Rosenstein, LogisticMapLn2) {
  const auto x = gt::logistic(4.0, 2000);
  for (std::size_t m : {1u, 2u}) {
    ga::RosensteinOptions o;
    o.dimension = m;
    o.theiler = 1;
    o.max_steps = 20;
    const auto r = ga::rosenstein(x, o);
    ASSERT_TRUE(r.ok);
    EXPECT_NEAR(r.exponent, std::numbers::ln2, 0.02 * std::numbers::ln2) << "m=" << m;
    EXPECT_GT(r.fit_r2, 0.99);
  }
}

// Known result: Lorenz (10, 28, 8/3) has lambda_max = 0.906 (e.g. Sprott, Chaos and Time-Series
// Analysis, 2003). x series, 4000 samples every 0.05 (200 time units), embedding m = 7, delay 0.1,
// Theiler window = mean period, automatic scaling region. Three independent stretches.
TEST(Rosenstein, LorenzFromXSeries) {
  for (std::size_t transient : {1000u, 3000u, 7000u}) {
    const auto x = gt::lorenz_x(4000, 0.05, transient, 10);
    ga::RosensteinOptions o;
    o.dimension = 7;
    o.delay = 2;
    o.dt = 0.05;
    o.max_steps = 100;
    const auto r = ga::rosenstein(x, o);
    ASSERT_TRUE(r.ok);
    EXPECT_NEAR(r.exponent, 0.906, 0.1 * 0.906) << "transient " << transient;
    EXPECT_GT(r.fit_r2, 0.98);
  }
}

// Why Rosenstein alone cannot decide: on white noise the divergence jumps to the attractor size
// in one step and the fitted "exponent" is large and positive.
TEST(Rosenstein, NoiseGivesPositiveSlope) {
  ga::RosensteinOptions o;
  o.dimension = 2;
  o.theiler = 1;
  o.max_steps = 20;
  const auto r = ga::rosenstein(gt::gaussian_noise(1500, 4), o);
  ASSERT_TRUE(r.ok);
  EXPECT_GT(r.exponent, 0.5);
}

// Benettin on synthetic separations: d_k = d0 exp(lambda tau) exactly.
TEST(Benettin, SyntheticGrowth) {
  const double d0 = 1e-8, tau = 0.2, lam = 0.37;
  std::vector<double> d(100, d0 * std::exp(lam * tau));
  d[0] = d[1] = 1e-3;  // misaligned start, skipped
  const auto r = ga::benettin_exponent(d, d0, tau, 2);
  EXPECT_NEAR(r.exponent, lam, 1e-12);
  EXPECT_NEAR(r.standard_error, 0.0, 1e-12);
  EXPECT_EQ(r.intervals, 98u);
  EXPECT_THROW(ga::benettin_exponent(std::vector<double>{1.0, 0.0}, 1.0, 1.0), std::invalid_argument);
}

// Benettin with a real twin trajectory of the logistic map: ln 2 at r = 4; negative in the
// period-3 window (the orbit is stable).
TEST(Benettin, LogisticTwinTrajectory) {
  auto run = [](double r, std::size_t n) {
    const double d0 = 1e-9;
    double x = 0.3, y = x + d0;
    for (int i = 0; i < 1000; ++i) x = r * x * (1 - x);
    y = x + d0;
    std::vector<double> d;
    for (std::size_t k = 0; k < n; ++k) {
      x = r * x * (1 - x);
      y = r * y * (1 - y);
      const double s = std::max(std::abs(y - x), 1e-300);
      d.push_back(s);
      y = x + d0 * (y - x) / s;  // renormalise along the current separation
    }
    return ga::benettin_exponent(d, d0, 1.0, 10);
  };
  const auto chaos = run(4.0, 20000);
  EXPECT_NEAR(chaos.exponent, std::numbers::ln2, 0.02);
  EXPECT_LT(chaos.standard_error, 0.02);
  EXPECT_LT(run(3.83, 3000).exponent, -0.1);
}
