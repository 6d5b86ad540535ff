#pragma once
// Determinism of a sequence of states: how well the next state is predicted by the successor of
// the nearest neighbour (a zeroth-order "analogue" predictor, Lorenz 1969 / Sugihara & May 1990).
// Deterministic dynamics (periodic, quasi-periodic or chaotic, noise-free) predict far better than
// chance; independent noise does not. The noise floor is measured with shuffled surrogates: the
// same states in random order, which keep the distribution and destroy the dynamics.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gds::analysis {

struct Point2 {
  double a = 0.0;
  double b = 0.0;
};

/// Which coordinates of the successor are predicted: both, or only the second (for delay pairs
/// (x_i, x_{i+1}), whose successor's first coordinate x_{i+1} is known already).
enum class Predict { both, second };

/// Normalised prediction error of the map p_i -> p_{i+step}:
///   E = sqrt( mean_i |p_{i+step} - p_{j(i)+step}|^2 / (2 mean_i |p_i - <p>|^2) ),
/// j(i) = the nearest neighbour of p_i with j = i (mod modulus) and |i - j| > theiler
/// (with Predict::second only the b coordinates enter, both numerator and denominator).
/// E ~ 1 for independent samples (the two successors are independent draws), E -> 0 for a
/// deterministic map sampled densely. Returns 1 when there are too few points (< 8 predictions)
/// or the set has zero spread.
double prediction_error(std::span<const Point2> p, std::size_t step = 1, std::size_t modulus = 1,
                        std::size_t theiler = 1, Predict what = Predict::both);

struct DeterminismResult {
  double error = 1.0;            ///< E of the data
  double surrogate_error = 1.0;  ///< mean E over shuffled surrogates (the noise floor, ~1)
  double surrogate_min = 1.0;    ///< smallest surrogate E
  std::size_t surrogates = 0;
  /// E well below the floor: E < max_ratio * surrogate_min (chaos with a few % noise gives ~0.1-0.3)
  bool deterministic = false;
};

/// E of the states p (step 1) compared with n_surrogates shuffles of p (Fisher-Yates, seeded,
/// deterministic).
DeterminismResult determinism(std::span<const Point2> p, std::size_t n_surrogates = 5,
                              std::uint64_t seed = 0x5eed0001ULL, double max_ratio = 0.5);

/// The same for a scalar series: states are the delay pairs (x_i, x_{i+1}), only x_{i+2} is
/// predicted, and the surrogates shuffle the scalar series before embedding it.
DeterminismResult determinism_scalar(std::span<const double> x, std::size_t n_surrogates = 5,
                                     std::uint64_t seed = 0x5eed0001ULL, double max_ratio = 0.5);

/// Delay pairs (x_i / scale, x_{i+1} / scale), i = 0..n-2.
std::vector<Point2> delay_pairs(std::span<const double> x, double scale = 1.0);

}  // namespace gds::analysis
