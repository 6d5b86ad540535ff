// Fundamental Fourier component and eqs. 5-6 of MODEL.md section 5.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "analysis/fundamentals.hpp"

namespace ga = gds::analysis;
constexpr double pi = std::numbers::pi;

namespace {
// x(t) = offset + A cos(w t + phi) + A3 cos(3 w t + phi3), sampled at t0 + i dt
std::vector<double> signal(std::size_t n, double dt, double t0, double w, double A, double phi, double offset,
                           double A3, double phi3) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t0 + static_cast<double>(i) * dt;
    x[i] = offset + A * std::cos(w * t + phi) + A3 * std::cos(3 * w * t + phi3);
  }
  return x;
}
}  // namespace

// Law: the trapezoidal rule over whole periods integrates every harmonic below Nyquist exactly
// (discrete orthogonality), so the offset and the 3rd harmonic drop out and eq. (4) returns A/2 e^{j phi}.
TEST(Fundamentals, CosineWithOffsetAndThirdHarmonicExact) {
  const double w = 2 * pi * 15.0, T = 2 * pi / w, dt = T / 200.0, t0 = 0.0123;
  const auto x = signal(200 * 7 + 130, dt, t0, w, 1.7, 0.9, 9.8, 0.4, -2.0);
  const auto f = ga::fundamental_component(x, dt, w, 55, t0);
  EXPECT_EQ(f.periods, 7u);
  EXPECT_NEAR(f.amplitude, 1.7, 1e-10);
  EXPECT_NEAR(f.phase, 0.9, 1e-10);
  EXPECT_NEAR(f.window, 7 * T, 1e-12);
}

// Same kind of signal with a non-integer number of samples per integration window: the closing
// partial interval (h = 0.4 dt) is closed with the linear interpolant. Its error is the
// interpolation error of x at the end, frac(1-frac)/2 dt^2 |x''| ~ 2e-5, times h/2, plus the
// local trapezoid error h^3/12 |(x e^{-jwt})''|, both divided by the window 20 T and doubled
// (A = 2|integral|): ~5e-7 here. Exactness is lost, but only at this level.
TEST(Fundamentals, NonIntegerSamplesPerWindow) {
  const double w = 3.0, T = 2 * pi / w, dt = T / 97.37;  // 20 periods = 1947.4 intervals
  const auto x = signal(2000, dt, 0.0, w, 2.0, -2.5, 1.0, 0.3, 0.2);
  const auto f = ga::fundamental_component(x, dt, w);
  EXPECT_EQ(f.periods, 20u);
  EXPECT_NEAR(f.amplitude, 2.0, 1e-6);
  EXPECT_NEAR(f.phase, -2.5, 1e-6 / 2.0);
}

TEST(Fundamentals, RejectsLessThanOnePeriod) {
  std::vector<double> x(50, 1.0);
  EXPECT_THROW(ga::fundamental_component(x, 0.01, 2 * pi / 1.0), std::invalid_argument);
}

// MODEL.md section 6: an empty cavity has F = M Gamma + M g exactly, hence m = 0 and eta = 0.
TEST(LossFactor, RigidDeviceHasZeroApparentMassAndLoss) {
  const double M = 2.37, g = 9.8, w = 2 * pi * 15.0, T = 2 * pi / w, dt = T / 128.0;
  auto G = signal(128 * 10 + 1, dt, 0.0, w, 30.0, 0.4, 0.0, 2.0, 1.0);
  std::vector<double> F(G.size());
  for (std::size_t i = 0; i < G.size(); ++i) F[i] = M * G[i] + M * g;
  const auto r = ga::loss_factor_and_apparent_mass(F, G, dt, w, M, 0, 0.0, g);
  EXPECT_NEAR(r.apparent_mass, 0.0, 1e-12);
  EXPECT_NEAR(r.eta, 0.0, 1e-12);
  EXPECT_NEAR(r.loss_angle, 0.0, 1e-12);
  EXPECT_NEAR(std::abs(r.phase_difference), pi, 1e-12);  // phi_z - phi_F for a pure mass
  EXPECT_NEAR(r.scaled_acceleration, 30.0 / g, 1e-12);
}

// A known lag: F lags Gamma by delta with amplitude (M + m0) A_G  ->  eta = tan(delta), m = m0.
TEST(LossFactor, KnownPhaseLagGivesKnownEta) {
  const double M = 2.37, m0 = 0.15, w = 2 * pi * 15.0, T = 2 * pi / w, dt = T / 100.0;
  for (double delta : {0.1, 0.5, -0.05}) {
    const auto G = signal(100 * 12 + 1, dt, 0.0, w, 20.0, 1.1, 0.0, 0.0, 0.0);
    const auto F = signal(100 * 12 + 1, dt, 0.0, w, (M + m0) * 20.0, 1.1 - delta, M * 9.8, 0.0, 0.0);
    const auto r = ga::loss_factor_and_apparent_mass(F, G, dt, w, M);
    EXPECT_NEAR(r.eta, std::tan(delta), 1e-12) << delta;
    EXPECT_NEAR(r.loss_angle, delta, 1e-12) << delta;
    EXPECT_NEAR(r.apparent_mass, m0, 1e-12) << delta;
  }
}

// Law: a viscous dashpot c in parallel with the mass, F = M z'' + c z', has loss factor
// eta = c w / (M w^2) = c / (M w) and no extra apparent mass (eqs. 5-6 with z = -Gamma / w^2).
TEST(LossFactor, ViscousDashpotLossFactor) {
  const double M = 2.37, c = 7.6, w = 2 * pi * 15.0, T = 2 * pi / w, dt = T / 64.0, U = 1e-3;
  std::vector<double> F, G;
  for (std::size_t i = 0; i <= 64 * 20; ++i) {
    const double t = static_cast<double>(i) * dt;
    const double zd = -U * w * std::sin(w * t + 0.3), zdd = -U * w * w * std::cos(w * t + 0.3);
    G.push_back(zdd);
    F.push_back(M * zdd + c * zd);
  }
  const auto r = ga::loss_factor_and_apparent_mass(F, G, dt, w, M);
  EXPECT_NEAR(r.eta, c / (M * w), 1e-12);
  // |F| = M A_G sqrt(1 + eta^2): the apparent mass picks up the dashpot's quadrature part only
  EXPECT_NEAR(r.apparent_mass, M * std::sqrt(1 + std::pow(c / (M * w), 2)) - M, 1e-12);
}
