#pragma once
// Uncertainty of the stroboscopic dispersion D_k of a correlated section: a stationary block
// bootstrap (Politis & Romano, JASA 89 (1994) 1303) whose mean block length follows the measured
// integrated autocorrelation time of the residuals, so that the resampled sequences keep the
// period-to-period memory of the scatter (the grains' force is correlated from period to period:
// D1 over 200 points has an effective sample of ~20, not 200). Deterministic: xoshiro256** seeded
// from BootstrapOptions::seed (engine/common/rng.hpp, Rng::from_seed).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "analysis/determinism.hpp"
#include "engine/common/rng.hpp"

namespace gds::analysis {

struct BootstrapOptions {
  std::size_t replicates = 400;
  double level = 0.9;           ///< two-sided confidence level of [lo, hi]
  /// Mean block length; 0: automatic = max(2 tau_int, n^(1/3)), at most n/4 (tau_int: the
  /// integrated autocorrelation time of the residual coordinates, Sokal's window).
  double block = 0.0;
  std::uint64_t seed = 0xb0075eedULL;
};

/// Integrated autocorrelation time tau = 1 + 2 sum_{t>=1} rho(t), summed up to Sokal's automatic
/// window (the first M with M >= 5 tau(M)); 1 for white noise, (1+rho)/(1-rho) for AR(1).
/// n / tau is the effective number of independent samples.
double integrated_autocorrelation_time(std::span<const double> x);

/// The stationary bootstrap's mean block length for n points of autocorrelation time tau:
/// `block` if > 0, else max(2 tau, n^(1/3)); clamped to [1, max(1, n/4)].
double stationary_block(double tau, std::size_t n, double block);
/// One replicate's indices into n points (a new block, at a uniform start, with probability
/// 1/b; else the current block goes on, wrapping around the end); idx is resized to n.
void stationary_indices(Rng& rng, std::size_t n, double b, std::vector<std::size_t>& idx);

struct DispersionEstimate {
  std::size_t k = 1;
  double value = 1.0;        ///< D_k of the data (as analyse_section computes it)
  double corrected = 1.0;    ///< value / sqrt(1 - tau/n): the centroid's bias removed (population D_k)
  double lo = 1.0, hi = 1.0; ///< interval at `level` for the population D_k (see .cpp)
  double boot_lo = 1.0, boot_hi = 1.0;  ///< plain percentile interval of the bootstrap replicates
  double asym_lo = 1.0, asym_hi = 1.0;  ///< asymptotic interval from the effective sample of |r|^2
  double level = 0.9;
  double tau = 1.0;          ///< integrated autocorrelation time of the residuals (periods)
  double n_eff = 0.0;        ///< points / tau
  double block = 1.0;        ///< mean block length used
  std::size_t replicates = 0;
};

/// D_k of the normalised section points p (the RMS distance from the centroid of each point's
/// residue class i mod k, divided by sqrt 2) with its block-bootstrap interval. Every replicate
/// keeps each point's class label and recomputes the class centroids.
DispersionEstimate dispersion_estimate(std::span<const Point2> p, std::size_t k, const BootstrapOptions& opt = {});

}  // namespace gds::analysis
