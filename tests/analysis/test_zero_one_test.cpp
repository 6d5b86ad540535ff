// Gottwald-Melbourne 0-1 test: K ~ 0 regular, K ~ 1 chaotic (and, by design, ~1 for noise).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/common/rng.hpp"
#include "analysis/zero_one_test.hpp"
#include "test_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;

// Known reference output of splitmix64 from state 0 (Vigna's reference implementation).
TEST(Rng, SplitMixReferenceAndReproducibility) {
  std::uint64_t s = 0;
  EXPECT_EQ(gds::splitmix64_next(s), 0xE220A8397B1DCDAFULL);
  auto a = gds::Rng::from_seed(42), b = gds::Rng::from_seed(42), c = gds::Rng::from_seed(43);
  for (int i = 0; i < 10; ++i) {
    const auto va = a.next();
    EXPECT_EQ(va, b.next());
    EXPECT_NE(va, c.next());
  }
  auto u = gds::Rng::from_seed(7);
  double m = 0, m2 = 0;
  for (int i = 0; i < 100000; ++i) {
    const double z = u.normal();
    m += z, m2 += z * z;
  }
  EXPECT_NEAR(m / 1e5, 0.0, 0.02);  // 5 sigma of the mean = 0.016
  EXPECT_NEAR(m2 / 1e5, 1.0, 0.03);
}

// G&M 2004: a periodic observable gives bounded (p, q) motion, K -> 0.
TEST(ZeroOne, PeriodicSignalGivesZero) {
  std::vector<double> x(2000);
  for (std::size_t n = 0; n < x.size(); ++n) x[n] = std::sin(1.1 * static_cast<double>(n)) + 0.3;
  const auto r = ga::zero_one_test(x);
  EXPECT_LT(std::abs(r.K), 0.1);
  EXPECT_EQ(r.K_c.size(), 100u);
}

// Two incommensurate frequencies (quasi-periodic): still bounded, K -> 0.
TEST(ZeroOne, QuasiPeriodicSignalGivesZero) {
  std::vector<double> x(2000);
  for (std::size_t n = 0; n < x.size(); ++n)
    x[n] = std::sin(1.1 * static_cast<double>(n)) + 0.7 * std::cos(1.1 * std::sqrt(2.0) * static_cast<double>(n));
  EXPECT_LT(std::abs(ga::zero_one_test(x).K), 0.1);
}

// Logistic map r = 4 (chaotic): diffusive (p, q), K -> 1. Period-3 window r = 3.83: K -> 0.
TEST(ZeroOne, LogisticMap) {
  EXPECT_GT(ga::zero_one_test(gt::logistic(4.0, 2000)).K, 0.95);
  EXPECT_LT(std::abs(ga::zero_one_test(gt::logistic(3.83, 2000)).K), 0.1);
}

// The 0-1 test measures diffusion, not determinism: white noise also gives K ~ 1. This is why the
// verdict never uses K alone.
TEST(ZeroOne, NoiseAlsoGivesOne) { EXPECT_GT(ga::zero_one_test(gt::gaussian_noise(2000, 9)).K, 0.95); }

TEST(ZeroOne, DeterministicForSeedAndConstantSeries) {
  const auto x = gt::logistic(3.9, 500);
  const auto a = ga::zero_one_test(x), b = ga::zero_one_test(x);
  EXPECT_EQ(a.c, b.c);
  EXPECT_EQ(a.K, b.K);
  for (double c : a.c) {
    EXPECT_GT(c, std::numbers::pi / 5);
    EXPECT_LT(c, 4 * std::numbers::pi / 5);
  }
  ga::ZeroOneOptions o;
  o.seed = 99;
  EXPECT_NE(ga::zero_one_test(x, o).c, a.c);
  const auto k = ga::zero_one_test(std::vector<double>(300, 1.5));
  EXPECT_TRUE(k.constant);
  EXPECT_EQ(k.K, 0.0);
}
