#pragma once
// Reference dynamical systems for the analysis tests, integrated here with a plain RK4.
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "engine/common/rng.hpp"

namespace gds::analysis::testing {

/// Logistic map x -> r x (1 - x), n iterates after `transient` discarded.
inline std::vector<double> logistic(double r, std::size_t n, std::size_t transient = 1000, double x0 = 0.2345) {
  double x = x0;
  for (std::size_t i = 0; i < transient; ++i) x = r * x * (1.0 - x);
  std::vector<double> out(n);
  for (auto& v : out) {
    v = x;
    x = r * x * (1.0 - x);
  }
  return out;
}

template <std::size_t N, class F>
void rk4_step(std::array<double, N>& y, double t, double h, F&& f) {
  std::array<double, N> k1 = f(t, y), k2, k3, k4, tmp;
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
  k2 = f(t + 0.5 * h, tmp);
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
  k3 = f(t + 0.5 * h, tmp);
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + h * k3[i];
  k4 = f(t + h, tmp);
  for (std::size_t i = 0; i < N; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/// Forced Duffing x'' + delta x' + alpha x + beta x^3 = gamma cos(w t), sampled `per_period`
/// times per drive period; `transient` periods discarded, then `periods` periods recorded
/// (periods * per_period + 1 samples, the first at a drive phase of 0).
struct Trajectory {
  std::vector<double> x, v;
  double dt = 0.0;
};
inline Trajectory duffing(double delta, double alpha, double beta, double gamma, double w, std::size_t periods,
                          std::size_t transient = 200, std::size_t per_period = 100,
                          std::array<double, 2> y0 = {0.1, 0.0}) {
  const double T = 2.0 * M_PI / w, h = T / static_cast<double>(per_period);
  auto f = [&](double t, const std::array<double, 2>& y) {
    return std::array<double, 2>{y[1], gamma * std::cos(w * t) - delta * y[1] - alpha * y[0] - beta * y[0] * y[0] * y[0]};
  };
  std::array<double, 2> y = y0;
  std::size_t step = 0;
  for (; step < transient * per_period; ++step) rk4_step(y, static_cast<double>(step) * h, h, f);
  Trajectory tr;
  tr.dt = h;
  for (std::size_t i = 0; i <= periods * per_period; ++i, ++step) {
    tr.x.push_back(y[0]);
    tr.v.push_back(y[1]);
    rk4_step(y, static_cast<double>(step) * h, h, f);
  }
  return tr;
}

/// Lorenz system, x component, sampled every dt (integrated with RK4 substeps of dt/sub).
inline std::vector<double> lorenz_x(std::size_t n, double dt, std::size_t transient = 2000, std::size_t sub = 1,
                                    double sigma = 10.0, double rho = 28.0, double beta = 8.0 / 3.0) {
  auto f = [&](double, const std::array<double, 3>& y) {
    return std::array<double, 3>{sigma * (y[1] - y[0]), y[0] * (rho - y[2]) - y[1], y[0] * y[1] - beta * y[2]};
  };
  std::array<double, 3> y{1.0, 1.0, 20.0};
  const double h = dt / static_cast<double>(sub);
  for (std::size_t i = 0; i < transient * sub; ++i) rk4_step(y, 0.0, h, f);
  std::vector<double> out(n);
  for (auto& v : out) {
    v = y[0];
    for (std::size_t s = 0; s < sub; ++s) rk4_step(y, 0.0, h, f);
  }
  return out;
}

/// Adds Gaussian noise of standard deviation `level` x (standard deviation of the series).
inline void add_noise(std::vector<double>& x, double level, std::uint64_t seed) {
  double m = 0.0, s = 0.0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  for (double v : x) s += (v - m) * (v - m);
  s = std::sqrt(s / static_cast<double>(x.size()));
  auto rng = Rng::from_seed(seed);
  for (double& v : x) v += level * s * rng.normal();
}

inline std::vector<double> gaussian_noise(std::size_t n, std::uint64_t seed) {
  auto rng = Rng::from_seed(seed);
  std::vector<double> x(n);
  for (double& v : x) v = rng.normal();
  return x;
}

}  // namespace gds::analysis::testing
