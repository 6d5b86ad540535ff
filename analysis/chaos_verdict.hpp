#pragma once
// The chaos verdict of one run: the indicators of the stroboscopic section combined so that no
// single indicator - and in particular not noise - decides alone. Thresholds and their reasons are
// in chaos_verdict.cpp and analysis/README.md.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "analysis/determinism.hpp"
#include "analysis/lyapunov.hpp"
#include "analysis/poincare.hpp"
#include "analysis/spectrum.hpp"
#include "analysis/zero_one_test.hpp"

namespace gds::analysis {

enum class Regime { periodic, quasi_periodic, chaotic, undetermined };
enum class VerdictReason {
  none,              ///< a definite verdict
  too_few_periods,   ///< fewer section points than the verdict needs
  noise_dominated,   ///< no deterministic structure above the shuffled-surrogate noise floor
  inconsistent,      ///< deterministic, but the indicators disagree (e.g. K in the grey zone)
};
const char* to_string(Regime r);
const char* to_string(VerdictReason r);

struct VerdictOptions {
  /// Section points needed for a periodic verdict (every class of a period-8 orbit revisited
  /// 4 times) and for a quasi-periodic / chaotic one. See README "periods needed".
  std::size_t min_periods_periodic = 32;
  std::size_t min_periods = 200;
  double K_regular = 0.2;    ///< K below this: regular (G&M: K -> 0)
  double K_chaotic = 0.5;    ///< K above this: diffusive - chaotic or noise (G&M: K -> 1)
  double lyapunov_min = 0.05;  ///< per period; chaos needs a positive exponent above fit scatter
  double determinism_ratio = 0.5;  ///< E must be below this times the surrogate floor
  std::size_t surrogates = 5;
  std::uint64_t seed = 0x9e3779b97f4a7c15ULL;
  PoincareOptions poincare{};
  ZeroOneOptions zero_one{};
  RosensteinOptions rosenstein{};  ///< dimension (scalar sections), max_steps; dt is set to 1 period
};

struct ChaosVerdict {
  Regime regime = Regime::undetermined;
  std::size_t period = 0;  ///< k of a periodic verdict, loops of a quasi-periodic one
  VerdictReason reason = VerdictReason::none;
  std::size_t periods = 0; ///< section points analysed
  PoincareResult poincare;
  std::optional<ZeroOneResult> zero_one;   ///< absent if too few points
  std::optional<DeterminismResult> determinism;
  std::optional<LyapunovResult> lyapunov;  ///< exponent per drive period
  std::optional<SpectralSplit> spectrum;   ///< only from classify_trajectory (continuous z)
  std::string summary;                     ///< one line, human readable
};

/// Verdict from a section (a forced oscillator's stroboscopic samples, or map iterates with v empty).
ChaosVerdict classify_section(const Section& s, const VerdictOptions& opt = {});

/// Verdict from continuous samples z, z' (every dt; transient ends at sample `start`) of a system
/// driven at angular frequency omega: stroboscopic section + the spectral split of z as extra
/// (non-deciding) information.
ChaosVerdict classify_trajectory(std::span<const double> z, std::span<const double> zdot, double dt,
                                 double omega, std::size_t start = 0, const VerdictOptions& opt = {});

}  // namespace gds::analysis
