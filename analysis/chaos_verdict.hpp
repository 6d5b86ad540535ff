#pragma once
// The chaos verdict of one run: the indicators of the stroboscopic section combined so that no
// single indicator - and in particular not noise - decides alone. Thresholds and their reasons are
// in chaos_verdict.cpp and analysis/README.md.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "analysis/bootstrap.hpp"
#include "analysis/determinism.hpp"
#include "analysis/lyapunov.hpp"
#include "analysis/poincare.hpp"
#include "analysis/spectrum.hpp"
#include "analysis/twins.hpp"
#include "analysis/zero_one_test.hpp"

namespace gds::analysis {

enum class Regime { periodic, quasi_periodic, chaotic, undetermined };
enum class VerdictReason {
  none,              ///< a definite verdict
  too_few_periods,   ///< fewer section points than the verdict needs
  noise_dominated,   ///< section alone: no 2-D determinism (noise - or high-dimensional chaos); twins decide
  inconsistent,      ///< deterministic, but the indicators disagree (e.g. K in the grey zone)
  needs_twins,       ///< section alone: clustered scatter above the jitter floor; twins decide
  twins_inconclusive,  ///< twins given, but their behaviour does not decide (text says what would)
};
const char* to_string(Regime r);
const char* to_string(VerdictReason r);

struct VerdictOptions {
  /// Section points needed for a periodic verdict (every class of a period-8 orbit revisited
  /// 4 times) and for a quasi-periodic / chaotic one. See README "periods needed".
  /// An exactly periodic section (D_k < exact_tol) needs min_periods_periodic points; every other
  /// verdict (a D_k with its uncertainty, chaos, quasi-periodicity) needs min_periods (issue 12:
  /// a verdict from 100 measured periods).
  std::size_t min_periods_periodic = 32;
  std::size_t min_periods = 100;
  /// Jitter floor measured elsewhere (e.g. from seed replicates), as a dispersion (same units as
  /// D_k). NaN: not given; then the twins' decay plateau is used, and without twins the scatter is
  /// compared with poincare.noisy_tol (an assumption, said so in the verdict's text).
  double jitter_floor = NAN;
  /// D_k is consistent with the floor when its lower confidence bound is at most floor_factor x
  /// floor: independent jitter gives D_k = floor exactly (README); the factor covers the floor's
  /// own uncertainty from a few twin pairs and partly correlated twins. The two groups of the
  /// real runs are a factor 4 apart.
  double floor_factor = 2.0;
  /// The twins' plateau must reach this fraction of the separation of two independent section
  /// points (2 D_k) for exponential growth to mean chaos at the scale of the attractor.
  double min_saturation = 0.5;
  /// Twins further apart than this x the separation of two independent section points (2 D_k)
  /// have left the main run's branch (another phase, another attractor): not used (README).
  double max_saturation = 2.0;
  BootstrapOptions bootstrap{};
  TwinOptions twins{};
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

/// The numbers a verdict rests on (flat, for the store; analysis/README.md lists them).
struct VerdictEvidence {
  DispersionEstimate D1;       ///< D_1 with its block-bootstrap interval
  DispersionEstimate Dk;       ///< D_k at the verdict's / the clustered k (k = 1 if none)
  std::size_t cluster_k = 0;   ///< smallest k whose section clusters (D_k < cluster_tol, divisor rule); 0: none
  double floor = NAN;          ///< jitter floor (dispersion) the scatter was compared with
  std::string floor_source = "none";  ///< twins, twins_upper_bound, caller, assumed_noisy_tol, none
  bool scatter_above_floor = false;   ///< Dk.lo > floor_factor x floor
  std::size_t bands = 0;       ///< chaotic verdict: k of a banded attractor (D_k < D_1 / 2), else 0/1
  std::optional<TwinResult> twins;    ///< the deciding rung's twins; absent: no twin data given
  /// Every rung of a ladder of kicks (twin_rungs: largest epsilon first; one rung without a
  /// ladder), its epsilon, which one decided, and how they were weighed (chaos_verdict.cpp).
  std::vector<TwinResult> rungs;
  std::vector<double> rung_epsilon;
  std::size_t deciding_rung = 0;
  std::string rung_note;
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
  VerdictEvidence evidence;
  std::string reason_text;                 ///< why, and for undetermined what would resolve it
  std::string summary;                     ///< one line, human readable
};

/// Verdict from a section (a forced oscillator's stroboscopic samples, or map iterates with v empty).
ChaosVerdict classify_section(const Section& s, const VerdictOptions& opt = {});

/// The same with twin runs (analysis/twins.hpp), the main evidence when present. The twins are
/// normalised by the section's scales (s.scale_x, s.scale_v; they must be > 0).
ChaosVerdict classify_section(const Section& s, const TwinData& twins, const VerdictOptions& opt = {});

/// Verdict from continuous samples z, z' (every dt; transient ends at sample `start`) of a system
/// driven at angular frequency omega: stroboscopic section + the spectral split of z as extra
/// (non-deciding) information.
ChaosVerdict classify_trajectory(std::span<const double> z, std::span<const double> zdot, double dt,
                                 double omega, std::size_t start = 0, const VerdictOptions& opt = {});

}  // namespace gds::analysis
