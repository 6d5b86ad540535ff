#pragma once
// Systems of known character for the twin-run tests, and the engine's twin protocol applied to
// them: integrate, copy the state at several periods, perturb the primary coordinate's velocity
// by epsilon x its rms over the preceding period, integrate twin and main on, record the
// stroboscopic separation (twin - main) for L periods, and hand it over as analysis::TwinData.
//
// The "damper" model: a driven, damped oscillator y (the primary mass) two-way coupled to a
// Lorenz-96 ring (Lorenz 1996; N = 40, F = 8: extensive chaos, ~13 positive exponents, largest
// ~1.7 per model time unit), the stand-in for the grains:
//   y'' + 2 zeta w0 y' + w0^2 y + beta y^3 (+ Duffing: alpha y) = A cos(W t) + kf (x_0 - 2.3) + red(t)
//   x_i' = s [ (x_{i+1} - x_{i-2}) x_{i-1} - x_i + F ] + s kb y' / (A / w0)   (i = 0 only for the last term)
// s sets the bath's speed relative to the drive (its largest exponent per drive period is about
// 1.7 s T). kf = 0 decouples the bath. red(t): AR(1) noise held constant over each drive period,
// the same realisation for main and twins (the deterministic analogue of a simulator).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "analysis/chaos_verdict.hpp"
#include "analysis/poincare.hpp"
#include "engine/common/rng.hpp"
#include "analysis/twins.hpp"

namespace gds::analysis::testing {

struct DamperModel {
  // oscillator
  double w0 = 1.3, zeta = 0.05, alpha = 0.0, beta = 0.0, A = 1.0, W = 1.0;
  bool duffing = false;  ///< true: y'' + delta y' + alpha y + beta y^3 (delta = 2 zeta w0), w0 unused
  // bath
  std::size_t N = 40;
  double F = 8.0, s = 0.05, kf = 0.0, kb = 0.0;
  // red noise force (AR(1) per period)
  double red_sigma = 0.0, red_rho = 0.95;
  std::uint64_t seed = 1;
  std::size_t steps_per_period = 100;

  double T() const { return 2.0 * std::numbers::pi / W; }
};

/// State: [y, y', x_0 .. x_{N-1}].
class Damper {
 public:
  explicit Damper(const DamperModel& m, std::size_t total_periods) : m_(m) {
    auto rng = Rng::from_seed(m.seed);
    red_.resize(total_periods + 2);
    double e = 0.0;
    for (auto& r : red_) {
      e = m.red_rho * e + std::sqrt(1.0 - m.red_rho * m.red_rho) * rng.normal();
      r = m.red_sigma * e;
    }
  }
  std::vector<double> initial() const {
    std::vector<double> y(2 + m_.N, m_.F);
    y[0] = 0.1;
    y[1] = 0.0;
    for (std::size_t i = 0; i < m_.N; ++i) y[2 + i] += 0.01 * std::sin(1.0 + 7.0 * static_cast<double>(i));
    return y;
  }
  void rhs(double t, std::size_t period, const std::vector<double>& y, std::vector<double>& f) const {
    const std::size_t N = m_.N;
    const double* x = y.data() + 2;
    f.resize(y.size());
    const double force = m_.A * std::cos(m_.W * t) + m_.kf * (x[0] - 2.3) + red_[period];
    if (m_.duffing)
      f[1] = force - 2.0 * m_.zeta * m_.w0 * y[1] - m_.alpha * y[0] - m_.beta * y[0] * y[0] * y[0];
    else
      f[1] = force - 2.0 * m_.zeta * m_.w0 * y[1] - m_.w0 * m_.w0 * y[0] - m_.beta * y[0] * y[0] * y[0];
    f[0] = y[1];
    for (std::size_t i = 0; i < N; ++i) {
      const double xp1 = x[(i + 1) % N], xm1 = x[(i + N - 1) % N], xm2 = x[(i + N - 2) % N];
      f[2 + i] = m_.s * ((xp1 - xm2) * xm1 - x[i] + m_.F);
    }
    f[2] += m_.s * m_.kb * y[1] / (m_.A / m_.w0);
  }
  /// One drive period from period index `period` (time period*T); returns the rms of y' over it.
  double period_step(std::vector<double>& y, std::size_t period) const {
    const std::size_t n = m_.steps_per_period;
    const double h = m_.T() / static_cast<double>(n);
    std::vector<double> k1, k2, k3, k4, tmp(y.size());
    double ss = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double t = (static_cast<double>(period) + static_cast<double>(j) / static_cast<double>(n)) * m_.T();
      rhs(t, period, y, k1);
      for (std::size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
      rhs(t + 0.5 * h, period, tmp, k2);
      for (std::size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
      rhs(t + 0.5 * h, period, tmp, k3);
      for (std::size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + h * k3[i];
      rhs(t + h, period, tmp, k4);
      for (std::size_t i = 0; i < y.size(); ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      ss += y[1] * y[1];
    }
    return std::sqrt(ss / static_cast<double>(n));
  }
  const DamperModel& model() const { return m_; }

 private:
  DamperModel m_;
  std::vector<double> red_;
};

struct TwinExperiment {
  Section section;  ///< `measured` strobe points, scales = SD of y, y' over the continuous window
  TwinData twins;
  std::vector<double> y, ydot;  ///< continuous y, y' over the measured window, every `dt`
  double dt = 0.0;
};

/// Runs `transient` periods, then `measured` periods (strobe at every period start, SD of y and y'
/// from every step), then twins: `pairs` starts spread over the measured window, each run for
/// `L` periods beside the main run continued as far as needed.
inline TwinExperiment twin_experiment(const DamperModel& m, std::size_t transient, std::size_t measured,
                                      std::size_t pairs, std::size_t L, double epsilon = 0.05) {
  const std::size_t total = transient + measured + L + 2;
  const Damper sys(m, total);
  std::vector<double> y = sys.initial();
  for (std::size_t p = 0; p < transient; ++p) sys.period_step(y, p);
  TwinExperiment ex;
  std::vector<std::vector<double>> states;  // at the start of measured period j
  std::vector<double> rms;                  // rms of y' over the period before state j
  double last_rms = 0.0;
  for (std::size_t j = 0; j < measured + L + 1; ++j) {
    states.push_back(y);
    rms.push_back(last_rms);
    if (j < measured) {
      ex.section.x.push_back(y[0]);
      ex.section.v.push_back(y[1]);
    }
    last_rms = sys.period_step(y, transient + j);
  }
  // Scales: SD of the continuous y, y' over the measured window (every 5th step), from a replay
  // of the window (the strobe alone would miss a period-1 orbit's spread).
  {
    std::vector<double> z = states[0];
    double a = 0, aa = 0, b = 0, bb = 0;
    std::size_t c = 0;
    const std::size_t n = m.steps_per_period;
    const double h = m.T() / static_cast<double>(n);
    std::vector<double> k1, k2, k3, k4, tmp(z.size());
    for (std::size_t j = 0; j < measured; ++j) {
      for (std::size_t q = 0; q < n; ++q) {
        if (q % 5 == 0) {
          a += z[0], aa += z[0] * z[0], b += z[1], bb += z[1] * z[1], ++c;
          ex.y.push_back(z[0]);
          ex.ydot.push_back(z[1]);
        }
        const double t = (static_cast<double>(transient + j) + static_cast<double>(q) / static_cast<double>(n)) * m.T();
        sys.rhs(t, transient + j, z, k1);
        for (std::size_t i = 0; i < z.size(); ++i) tmp[i] = z[i] + 0.5 * h * k1[i];
        sys.rhs(t + 0.5 * h, transient + j, tmp, k2);
        for (std::size_t i = 0; i < z.size(); ++i) tmp[i] = z[i] + 0.5 * h * k2[i];
        sys.rhs(t + 0.5 * h, transient + j, tmp, k3);
        for (std::size_t i = 0; i < z.size(); ++i) tmp[i] = z[i] + h * k3[i];
        sys.rhs(t + h, transient + j, tmp, k4);
        for (std::size_t i = 0; i < z.size(); ++i) z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      }
    }
    ex.y.push_back(z[0]);  // the window's closing sample
    ex.ydot.push_back(z[1]);
    ex.dt = 5.0 * h;
    const double cc = static_cast<double>(c);
    ex.section.scale_x = std::sqrt(std::max(aa / cc - (a / cc) * (a / cc), 0.0));
    ex.section.scale_v = std::sqrt(std::max(bb / cc - (b / cc) * (b / cc), 0.0));
  }

  // twins
  TwinData& t = ex.twins;
  t.pairs = pairs;
  t.periods = L;
  t.epsilon = epsilon;
  t.perturbation = "zdot";
  for (std::size_t p = 0; p < pairs; ++p) {
    const std::size_t j = 1 + p * (measured - 1) / pairs;  // j >= 1: a preceding period exists
    std::vector<double> z = states[j];
    const double delta = epsilon * rms[j];
    z[1] += delta;
    std::vector<double> dz(L + 1), dv(L + 1);
    for (std::size_t n = 0; n <= L; ++n) {
      dz[n] = z[0] - states[j + n][0];
      dv[n] = z[1] - states[j + n][1];
      if (n < L) sys.period_step(z, transient + j + n);
    }
    t.start_period.push_back(static_cast<std::int64_t>(transient + j));
    t.delta_zdot.push_back(delta);
    t.dz.push_back(dz);
    t.dzdot.push_back(dv);
    t.status.push_back("ok");
  }
  return ex;
}

}  // namespace gds::analysis::testing
