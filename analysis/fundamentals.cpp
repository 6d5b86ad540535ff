#include "analysis/fundamentals.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace gds::analysis {

double wrap_pi(double angle) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double a = std::remainder(angle, two_pi);  // in [-pi, pi]
  if (a <= -std::numbers::pi) a += two_pi;
  return a;
}

Fundamental fundamental_component(std::span<const double> x, double dt, double omega,
                                  std::size_t start, double t0) {
  if (!(dt > 0.0) || !(omega > 0.0)) throw std::invalid_argument("fundamental_component: dt and omega must be > 0");
  if (start >= x.size()) throw std::invalid_argument("fundamental_component: start beyond the data");
  const double T = 2.0 * std::numbers::pi / omega;
  const double available = static_cast<double>(x.size() - 1 - start) * dt;
  // Guard against T/dt that is an integer up to round-off: allow a relative slack of 1e-9.
  const auto n = static_cast<std::size_t>(std::floor(available / T * (1.0 + 1e-12) + 1e-9));
  if (n == 0) throw std::invalid_argument("fundamental_component: less than one drive period of data");
  const double window = static_cast<double>(n) * T;
  const double steps = window / dt;  // samples intervals covered, possibly fractional
  auto whole = static_cast<std::size_t>(std::floor(steps + 1e-9));
  double frac = steps - static_cast<double>(whole);
  if (frac < 1e-9) frac = 0.0;
  if (start + whole >= x.size()) {  // round-off at the very end of the data
    whole = x.size() - 1 - start;
    frac = 0.0;
  }

  // Trapezoid over x(t) e^{-j w t} (plain sums: relative error ~ N eps, far below what is needed).
  double sr = 0.0, si = 0.0;
  auto add = [&](std::size_t i, double w) {
    const double t = t0 + static_cast<double>(i) * dt;
    sr += w * x[i] * std::cos(omega * t);
    si -= w * x[i] * std::sin(omega * t);
  };
  add(start, 0.5);
  for (std::size_t i = start + 1; i < start + whole; ++i) add(i, 1.0);
  if (frac == 0.0) {
    add(start + whole, 0.5);
  } else {
    add(start + whole, 0.5);  // closes the last whole interval
    // partial interval [t_w, t_w + frac dt]: trapezoid of the linear interpolant
    const std::size_t i = start + whole;
    const double ta = t0 + static_cast<double>(i) * dt;
    const double tb = ta + frac * dt;
    const double xb = x[i] + frac * (x[i + 1] - x[i]);
    const double h = 0.5 * frac;  // in units of dt
    sr += h * (x[i] * std::cos(omega * ta) + xb * std::cos(omega * tb));
    si -= h * (x[i] * std::sin(omega * ta) + xb * std::sin(omega * tb));
  }
  Fundamental f;
  f.re = sr * dt / window;
  f.im = si * dt / window;
  f.amplitude = 2.0 * std::hypot(f.re, f.im);
  f.phase = std::atan2(f.im, f.re);
  f.periods = n;
  f.first = start;
  f.window = window;
  return f;
}

LossFactor loss_factor_and_apparent_mass(std::span<const double> F, std::span<const double> Gamma,
                                         double dt, double omega, double primary_mass,
                                         std::size_t start, double t0, double g) {
  if (F.size() != Gamma.size()) throw std::invalid_argument("loss_factor_and_apparent_mass: F and Gamma lengths differ");
  LossFactor r;
  r.force = fundamental_component(F, dt, omega, start, t0);
  r.acceleration = fundamental_component(Gamma, dt, omega, start, t0);
  if (!(r.acceleration.amplitude > 0.0)) throw std::invalid_argument("loss_factor_and_apparent_mass: zero acceleration amplitude");
  r.phase_z = wrap_pi(r.acceleration.phase + std::numbers::pi);
  r.phase_difference = wrap_pi(r.phase_z - r.force.phase);
  double a = r.phase_difference;
  if (a > std::numbers::pi / 2) a -= std::numbers::pi;
  if (a <= -std::numbers::pi / 2) a += std::numbers::pi;
  r.loss_angle = a;
  r.eta = std::tan(r.loss_angle);
  r.apparent_mass = r.force.amplitude / r.acceleration.amplitude - primary_mass;
  r.scaled_acceleration = r.acceleration.amplitude / g;
  return r;
}

}  // namespace gds::analysis
