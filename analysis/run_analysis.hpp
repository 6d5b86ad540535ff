#pragma once
// Per-run analysis of a stored run (engine/output/run_output.cpp layout): the chaos verdict of the
// primary-mass response from the stroboscopic samples, spectra of the stored signals, and the
// fundamentals of eq. (3)-(6) recomputed from the stored F and Gamma for comparison with the
// engine's on-the-fly values. Written back into the run as an `/analysis` group (layout in
// analysis/run_analysis.md).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/chaos_verdict.hpp"
#include "analysis/fundamentals.hpp"
#include "analysis/spectrum.hpp"
#include "engine/output/h5.hpp"

namespace gds::analysis {

inline constexpr int kAnalysisFormatVersion = 2;  ///< 2: verdict evidence, twins (issue 12)

/// Verdict from the measured stroboscopic samples (z, z') of a run, one per drive period.
/// scale_z, scale_zdot: the attractor size that normalises the section, normally the standard
/// deviation of z and z' over the continuous measurement window (a period-1 section collapses to
/// one point, so its own spread cannot be the reference). A scale <= 0 falls back to the section's
/// own standard deviation, which is only right when the section fills the attractor.
ChaosVerdict analyse_strobe(const std::vector<double>& z, const std::vector<double>& zdot,
                            double scale_z = 0.0, double scale_zdot = 0.0,
                            const VerdictOptions& opt = {});

/// The same with twin runs (analysis/twins.hpp); scale_z, scale_zdot must then be > 0.
ChaosVerdict analyse_strobe(const std::vector<double>& z, const std::vector<double>& zdot, double scale_z,
                            double scale_zdot, const TwinData& twins, const VerdictOptions& opt = {});

/// Reads the run's /twins group (layout in analysis/run_analysis.md). Throws gds::h5::Error
/// naming what is missing or inconsistent.
TwinData read_twins(const h5::Group& twins_group);

/// Spectrum of one stored signal over the measurement window.
struct SignalSpectrum {
  std::string signal;  ///< dataset name under /signals
  std::string unit;    ///< the signal's unit
  SpectralSplit split;
  std::vector<double> harmonics;  ///< amplitudes at k f, k = 1..n (signal units)
  double df = 0.0;                ///< frequency resolution (Hz)
  double periods = 0.0;           ///< drive periods transformed
};

/// Eq. (3)-(6) from the stored F and Gamma, next to the engine's on-the-fly accumulation.
struct RecomputedFundamentals {
  LossFactor loss;               ///< recomputed (trapezoidal rule over the stored samples)
  double mass_ratio = 0.0;       ///< loss.apparent_mass / m_p
  double sample_interval = 0.0;  ///< s, spacing of the stored signals
  double samples_per_period = 0.0;
  bool have_on_the_fly = false;  ///< /results held the engine's values
  double eta_on_the_fly = 0.0, mass_ratio_on_the_fly = 0.0, A_G_over_g_on_the_fly = 0.0;
  double A_F_on_the_fly = 0.0, A_G_on_the_fly = 0.0;
};

struct RunAnalysisOptions {
  VerdictOptions verdict{};
  std::size_t harmonics = 8;  ///< harmonic amplitudes stored per spectrum
};

struct RunAnalysis {
  ChaosVerdict verdict;
  /// Where the section's normalisation came from: "signals" (SD of the stored z, zdot over the
  /// measurement window), "fundamental" (SD of a sinusoid of amplitude A_G/w^2, A_G/w, when no
  /// z/zdot signals are stored) or "section" (the section's own SD: nothing better was stored).
  std::string scale_source;
  double scale_z = 0.0, scale_zdot = 0.0;
  std::vector<SignalSpectrum> spectra;             ///< z, F, F_part, grain_com_z when stored
  std::optional<RecomputedFundamentals> fundamentals;  ///< when F and Gamma are stored
  std::string status;                              ///< the run's status attribute
  std::vector<std::string> notes;                  ///< what was skipped and why
};

/// What the chaos verdict reads of a run (analyse_run: from its file; verdict_so_far: from a run
/// under way, as its file would hold it if it stopped now).
struct VerdictInputs {
  bool have_z = false, have_zdot = false;  ///< /signals/z, /signals/zdot
  std::vector<double> z, zdot;
  bool have_A_G = false;  ///< /results/A_G
  double A_G = 0.0;
  bool have_strobe = false;  ///< /strobe
  std::vector<double> strobe_z, strobe_zdot;
  std::vector<std::int64_t> measured;
  bool have_twins = false;  ///< /twins
  TwinData twins;
};

/// The run's drive and time protocol as its /scene/parameters hold them, and what it has recorded
/// so far (a run under way: engine AnswerView, analysis/answer.cpp).
struct RunSoFar {
  double frequency_Hz = 0.0;
  double transient_periods = 0.0, transient_s = 0.0;  ///< time.transient_periods (0: time.transient in s)
  double periods = 0.0, duration_s = 0.0;             ///< time.periods (0: time.duration in s)
  bool have_results = false;                          ///< /results/eta (not a failed run)
  long long measured_periods = 0;                     ///< /results/periods
  bool have_signals = false;                          ///< /signals/t
  std::vector<double> t;
  VerdictInputs v;
};

/// The verdict (with the section's scales and notes) that analyse_run gives the run file of
/// `run` (the same code after the file is read). The answer stop decides with it.
RunAnalysis verdict_so_far(const RunSoFar& run, const RunAnalysisOptions& opt = {});

/// Analyses a run stored under `run_root` (a run file's root or a per-run group of a sweep store).
/// Throws gds::h5::Error (naming the missing dataset) when the run has no measured strobe samples
/// and no z/zdot signals to build a section from, or lacks the drive frequency.
RunAnalysis analyse_run(const h5::Group& run_root, const RunAnalysisOptions& opt = {});

/// Writes `a` as the group `analysis` under run_root, replacing an existing one.
void write_analysis(const h5::Group& run_root, const RunAnalysis& a);

/// Opens an existing run file read-write, analyses it and adds (or replaces) /analysis.
RunAnalysis analyse_run_file(const std::string& path, const RunAnalysisOptions& opt = {});

}  // namespace gds::analysis
