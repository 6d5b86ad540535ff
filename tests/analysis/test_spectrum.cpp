// FFTW power spectrum, harmonic amplitudes and the harmonic / subharmonic / broadband split.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <thread>
#include <vector>

#include "engine/common/rng.hpp"
#include "analysis/spectrum.hpp"

namespace ga = gds::analysis;
constexpr double pi = std::numbers::pi;

namespace {
std::vector<double> sines(std::size_t n, double dt, std::initializer_list<std::array<double, 3>> parts) {
  std::vector<double> x(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& p : parts) x[i] += p[1] * std::cos(2 * pi * p[0] * static_cast<double>(i) * dt + p[2]);
  return x;
}
}  // namespace

// Law: a sinusoid on a bin puts all its power (A^2/2, Parseval) in that bin (rectangular window)
// or in that bin and its two neighbours (Hann), nowhere else.
TEST(Spectrum, PureSineOnBin) {
  const std::size_t n = 1024;
  const double dt = 1e-3, df = 1.0 / (n * dt), f0 = 37 * df, A = 2.5;
  const auto x = sines(n, dt, {{f0, A, 0.7}});
  for (auto win : {ga::Window::rectangular, ga::Window::hann}) {
    const auto s = ga::power_spectrum(x, dt, win);
    ASSERT_EQ(s.power.size(), n / 2 + 1);
    EXPECT_NEAR(s.df, df, 1e-12);
    const auto peak = std::max_element(s.power.begin(), s.power.end()) - s.power.begin();
    EXPECT_EQ(peak, 37);
    EXPECT_NEAR(s.total_power(), A * A / 2, 1e-10);
    EXPECT_NEAR(ga::harmonic_amplitudes(s, f0, 1)[0], A, 1e-10);
    if (win == ga::Window::rectangular) {
      EXPECT_NEAR(s.power[37], A * A / 2, 1e-10);
    } else {
      // periodic Hann: the line is X_k/2 - (X_{k-1}+X_{k+1})/4, power split 2/3 : 1/6 : 1/6
      EXPECT_NEAR(s.power[37], A * A / 2 * (2.0 / 3.0), 1e-10);
      EXPECT_NEAR(s.power[36], A * A / 2 / 6.0, 1e-10);
      EXPECT_NEAR(s.power[39], 0.0, 1e-20);
    }
  }
}

// Off-bin line with Hann: the peak is the nearest bin, and the +-2-bin band keeps > 99 % of the power.
TEST(Spectrum, OffBinSineHann) {
  const std::size_t n = 2000;
  const double dt = 1e-3, df = 1.0 / (n * dt), f0 = 50.4 * df, A = 1.0;
  const auto s = ga::power_spectrum(sines(n, dt, {{f0, A, 0.1}}), dt);
  EXPECT_EQ(std::max_element(s.power.begin(), s.power.end()) - s.power.begin(), 50);
  EXPECT_NEAR(ga::harmonic_amplitudes(s, f0, 1)[0], A, 0.01);
}

// Harmonic amplitudes of a known sum of harmonics (whole periods: exact).
TEST(Spectrum, HarmonicAmplitudesOfKnownSum) {
  const double f = 15.0, dt = 1.0 / (f * 64);
  const auto x = sines(64 * 40, dt, {{f, 1.0, 0.3}, {2 * f, 0.3, -1.0}, {3 * f, 0.05, 2.0}, {0.0, 4.0, 0.0}});
  const auto a = ga::harmonic_amplitudes(ga::power_spectrum(x, dt), f, 4);
  EXPECT_NEAR(a[0], 1.0, 1e-10);
  EXPECT_NEAR(a[1], 0.3, 1e-10);
  EXPECT_NEAR(a[2], 0.05, 1e-10);
  EXPECT_NEAR(a[3], 0.0, 1e-8);
}

// A period-2 response, cos(wt) + 0.5 cos(wt/2): the f/2 line holds 0.125 / 0.625 = 20 % of the power.
TEST(Spectrum, SubharmonicFractionOfPeriodTwoSignal) {
  const double f = 15.0, dt = 1.0 / (f * 50);
  const auto x = sines(50 * 80, dt, {{f, 1.0, 0.0}, {f / 2, 0.5, 0.3}});
  const auto split = ga::spectral_split(ga::power_spectrum(x, dt), f);
  EXPECT_NEAR(split.subharmonic_fraction, 0.2, 1e-10);
  EXPECT_NEAR(split.subharmonic_by_denominator[2], 0.2, 1e-10);
  EXPECT_NEAR(split.harmonic_fraction, 0.8, 1e-10);
  EXPECT_NEAR(split.broadband_fraction, 0.0, 1e-10);
  // a pure period-1 response has no subharmonic power
  const auto p1 = ga::spectral_split(ga::power_spectrum(sines(50 * 80, dt, {{f, 1.0, 0.0}}), dt), f);
  EXPECT_NEAR(p1.subharmonic_fraction, 0.0, 1e-12);
}

// White noise spreads its power over all bins: most of it is broadband.
TEST(Spectrum, NoiseIsBroadband) {
  auto rng = gds::Rng::from_seed(3);
  std::vector<double> x(4096);
  for (auto& v : x) v = rng.normal();
  const double f = 15.0, dt = 1.0 / (f * 20);
  const auto split = ga::spectral_split(ga::power_spectrum(x, dt), f, 4);
  EXPECT_GT(split.broadband_fraction, 0.5);
  EXPECT_NEAR(split.broadband_fraction + split.harmonic_fraction + split.subharmonic_fraction, 1.0, 1e-12);
}

// Plans are cached under a mutex and only the new-array execute runs concurrently: two threads
// transforming different lengths give the serial results bit for bit.
TEST(Spectrum, ConcurrentUseMatchesSerial) {
  std::vector<std::vector<double>> xs;
  for (std::size_t n : {500u, 777u, 1024u, 1500u}) xs.push_back(sines(n, 1e-3, {{31.0, 1.0, 0.2}, {90.0, 0.1, 0.0}}));
  std::vector<std::vector<double>> serial;
  for (const auto& x : xs) serial.push_back(ga::power_spectrum(x, 1e-3).power);
  std::vector<std::vector<double>> par(2 * xs.size());
  auto work = [&](std::size_t offset) {
    for (int rep = 0; rep < 20; ++rep)
      for (std::size_t k = 0; k < xs.size(); ++k) par[offset + k] = ga::power_spectrum(xs[k], 1e-3).power;
  };
  std::thread t1(work, 0), t2(work, xs.size());
  t1.join();
  t2.join();
  for (std::size_t k = 0; k < xs.size(); ++k) {
    EXPECT_EQ(par[k], serial[k]);
    EXPECT_EQ(par[xs.size() + k], serial[k]);
  }
}
