#pragma once
// Largest Lyapunov exponent.
//  * From data: Rosenstein, Collins & De Luca, Physica D 65 (1993) 117 - delay embedding, nearest
//    neighbour of every state outside a Theiler window, y(i) = <ln d_j(i)> over pairs, exponent =
//    slope of y against time in the linear (scaling) region.
//  * From a twin trajectory: Benettin et al., Meccanica 15 (1980) - the separation is renormalised
//    to d0 every tau; lambda = <ln(d_k / d0)> / tau.
#include <cstddef>
#include <span>
#include <vector>

namespace gds::analysis {

struct RosensteinOptions {
  std::size_t dimension = 3;   ///< embedding dimension m
  std::size_t delay = 1;       ///< embedding delay (samples)
  /// Neighbours closer in time than this are excluded (samples). 0: automatic, the mean period
  /// from the power spectrum (Rosenstein's choice), at least 1.
  std::size_t theiler = 0;
  std::size_t max_steps = 30;  ///< length of the divergence curve y(0..max_steps)
  double dt = 1.0;             ///< sample interval (the exponent is per unit of dt's unit)
  /// Fit region [fit_first, fit_last] in steps. fit_last == 0: automatic detection (see .cpp).
  std::size_t fit_first = 0;
  std::size_t fit_last = 0;
};

struct LyapunovResult {
  double exponent = 0.0;          ///< per unit time (dt units)
  std::vector<double> divergence; ///< y(i) = mean ln d(i), i = 0..max_steps
  std::size_t fit_first = 0, fit_last = 0;
  double fit_r2 = 0.0;            ///< coefficient of determination of the linear fit
  std::size_t pairs = 0;          ///< reference states with a neighbour
  std::size_t theiler = 0;        ///< the Theiler window used
  bool ok = false;                ///< false: too few states or no usable fit region
};

/// Rosenstein from a scalar series x (delay embedding with opt.dimension, opt.delay).
LyapunovResult rosenstein(std::span<const double> x, const RosensteinOptions& opt = {});

/// Rosenstein from states given directly (row-major, n x dim; no embedding, opt.dimension and
/// opt.delay ignored). Theiler window 0 (automatic) means 1 sample here.
LyapunovResult rosenstein_states(std::span<const double> states, std::size_t dim,
                                 const RosensteinOptions& opt = {});

/// Automatic scaling region of a divergence curve y(0..n): see lyapunov.cpp.
void detect_scaling_region(std::span<const double> y, std::size_t& first, std::size_t& last);

struct BenettinResult {
  double exponent = 0.0;        ///< <ln(d_k/d0)> / tau
  double standard_error = 0.0;  ///< from 10 block means (0 with fewer than 10 intervals)
  std::size_t intervals = 0;
};

/// d[k]: separation of the twin trajectory at the end of interval k, before it is renormalised
/// back to d0; tau: interval length. The first `skip` intervals (alignment with the unstable
/// direction) are ignored. Throws std::invalid_argument for d0 <= 0, tau <= 0 or d[k] <= 0.
BenettinResult benettin_exponent(std::span<const double> d, double d0, double tau, std::size_t skip = 0);

}  // namespace gds::analysis
