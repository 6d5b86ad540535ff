#pragma once
// Fundamental Fourier component of a uniformly sampled signal and the loss factor / apparent mass
// of the device (MODEL.md section 5, eqs. 3-6).
#include <cstddef>
#include <span>

namespace gds::analysis {

/// X = A e^{j phi}: physical amplitude and phase of the fundamental, x(t) ~ A cos(w t + phi).
struct Fundamental {
  double amplitude = 0.0;   ///< A = 2 |(1/nT) Int x(t) e^{-j w t} dt|  (MODEL.md section 5)
  double phase = 0.0;       ///< phi in (-pi, pi], phase of the integral, referred to t = 0
  double re = 0.0;          ///< (1/nT) Int x cos(w t) dt  (= A/2 cos phi)
  double im = 0.0;          ///< (1/nT) Int x (-sin(w t)) dt (= A/2 sin phi)
  std::size_t periods = 0;  ///< n, the whole drive periods integrated
  std::size_t first = 0;    ///< index of the first sample used
  double window = 0.0;      ///< nT, the integration length (time units)
};

/// Fundamental component (eq. 3/4) of x sampled at t_i = t0 + i dt, integrated from sample `start`
/// over the largest whole number n of periods T = 2 pi / omega that fit in the data.
///
/// The time reference of the phase is absolute (t, not t - t_start), so F and Gamma analysed with
/// the same t0, dt, start share one phase origin. Quadrature: the trapezoidal rule, which is exact
/// (to round-off) for every harmonic below the Nyquist frequency when T/dt is an integer; otherwise
/// the last, partial interval is closed with linear interpolation (error O(dt^2 / n)).
/// Throws std::invalid_argument if dt <= 0, omega <= 0 or less than one period is available.
Fundamental fundamental_component(std::span<const double> x, double dt, double omega,
                                  std::size_t start = 0, double t0 = 0.0);

/// Loss factor, loss angle and apparent mass (eqs. 5-6) from the force F(t) of eq. (2) and the
/// acceleration Gamma(t) = z'' of the primary mass, both sampled at the same times.
struct LossFactor {
  Fundamental force;         ///< A_F, phi_F
  Fundamental acceleration;  ///< A_G, phi_G
  double phase_z = 0.0;      ///< phi_z = phi_G + pi, wrapped into (-pi, pi]
  /// phi_z - phi_F wrapped into (-pi, pi] exactly as eq. (5) is written. For a rigid (empty)
  /// device F = M Gamma + M g, so this is +-pi, not 0.
  double phase_difference = 0.0;
  /// The same angle reduced modulo pi into (-pi/2, pi/2]: eta = tan(loss_angle) = tan(phase_difference).
  /// Positive when F lags Gamma, i.e. when the device dissipates.
  double loss_angle = 0.0;
  double eta = 0.0;             ///< loss factor, tan(phi)
  double apparent_mass = 0.0;   ///< m = A_F / A_G - M (kg); divide by m_p for the reported ratio
  double scaled_acceleration = 0.0;  ///< A_G / g (with the g passed in)
};

/// Eq. 5-6. primary_mass is M (kg); g only scales A_G / g. Same sampling conventions as
/// fundamental_component; F and Gamma must have the same length.
LossFactor loss_factor_and_apparent_mass(std::span<const double> F, std::span<const double> Gamma,
                                         double dt, double omega, double primary_mass,
                                         std::size_t start = 0, double t0 = 0.0, double g = 9.8);

/// Wrap an angle into (-pi, pi].
double wrap_pi(double angle);

}  // namespace gds::analysis
