#pragma once
// Stroboscopic (Poincare) section of the primary-mass response, sampled once per drive period,
// and its classification: period-k (k <= 8), quasi-periodic (invariant closed curve) or scattered.
#include <cstddef>
#include <span>
#include <vector>

#include "analysis/determinism.hpp"

namespace gds::analysis {

/// Section points (x_j, v_j) = (z, z') at t_j = t_s + j T. For a scalar map series leave v empty:
/// the points are then the delay pairs (x_j, x_{j+1}).
/// scale_x, scale_v: the attractor size used to normalise, normally the standard deviation of z and
/// z' over the whole (continuous) analysed window. A period-1 orbit collapses the section to one
/// point, so the section's own spread cannot be the reference; when a scale is <= 0 the section's
/// own standard deviation is used (right for maps, whose section is the whole attractor).
struct Section {
  std::vector<double> x;
  std::vector<double> v;
  double scale_x = 0.0;
  double scale_v = 0.0;
  std::size_t size() const { return x.size(); }
};

/// Sample x, v (sampled every dt) once per period T = 2 pi / omega, starting at sample `start` (the end of the transient), with 4-point Lagrange interpolation (exact
/// sampling when T/dt is an integer). Scales = standard deviations of x and v from `start` on.
/// v may be empty (then the section has no v).
Section stroboscopic_section(std::span<const double> x, std::span<const double> v, double dt,
                             double omega, std::size_t start = 0);

/// The normalised 2-D points of a section: (x/scale_x, v/scale_v), or delay pairs for a scalar one.
std::vector<Point2> section_points(const Section& s);

enum class SectionKind { periodic, quasi_periodic, scattered };
const char* to_string(SectionKind k);

struct PoincareOptions {
  std::size_t max_period = 8;
  /// D_k below this (fraction of the attractor size) is periodic outright: no physical
  /// modulation this small matters, and integrator round-off / slow transients sit here.
  double exact_tol = 1e-3;
  /// D_k below this is a candidate period-k with noise; accepted when the residuals about the k
  /// cluster centres are unpredictable (noise) or decaying (a transient). 0.25 admits noise up to
  /// ~15 % of the attractor size per coordinate.
  double cluster_tol = 0.25;
  /// Residual prediction error at or above this counts as noise (iid noise gives ~1.0,
  /// deterministic structure inside the clusters - a thin torus, banded chaos - gives < 0.5).
  double noise_error = 0.7;
  /// Residual RMS of the second half below this fraction of the first half: a decaying transient.
  double decay_ratio = 0.5;
  /// Fraction of angle-rank shifts consistent with one rotation needed to call a closed curve
  /// quasi-periodic (a circle map is order preserving: ~1.0; chaos and noise: < 0.2).
  double order_score = 0.9;
  /// Minimum points per residue class for the quasi-periodic test.
  std::size_t min_class_points = 16;
  /// A noisy period k > 1 needs D_k < divisor_ratio * D_d for every divisor d of k: a true
  /// period-k orbit clusters far tighter at k than at its divisors, one noisy cluster does not.
  double divisor_ratio = 0.5;
  /// D_k below this is periodic even when the residuals about the centres are not white noise
  /// (the grains' irregular force is correlated from period to period); between this and
  /// cluster_tol the residuals must look like noise.
  double noisy_tol = 0.05;
};

struct PoincareResult {
  SectionKind kind = SectionKind::scattered;
  std::size_t period = 0;  ///< k for periodic, number of loops for quasi-periodic, 0 otherwise
  std::size_t points = 0;
  /// dispersion[k] = RMS distance of the points from the centroid of their residue class mod k,
  /// relative to the RMS attractor size (k = 1..max_period; [0] unused). ~1 for a section that
  /// fills the attractor, ~noise level for a noisy period-k orbit.
  std::vector<double> dispersion;
  /// residual_error[k]: prediction_error of the residuals about the class centres (step k,
  /// same class); computed for the k with dispersion < cluster_tol, else 1.
  std::vector<double> residual_error;
  /// order[k]: the quasi-periodic order score for k loops (min over the residue classes).
  std::vector<double> order;
  bool converging = false;  ///< periodic because the residuals decay (transient not yet over)
};

PoincareResult analyse_section(const Section& s, const PoincareOptions& opt = {});

}  // namespace gds::analysis
