#pragma once
// Runs that stop when the answer is known (stop.when = "answer"; issue 34, issue 32's cost budget;
// engine/MODEL.md §5.1, analysis/README.md "Runs that stop when the answer is known"). The engine
// asks, once per measured drive period, whether the run may end (engine/run/run.hpp AnswerView); this
// is the answer. The run ends at the first period boundary at which
//   (a) the section holds the verdict's minimum of points (VerdictOptions min_periods_periodic for
//       an exactly periodic section, min_periods for every other verdict: engine kAnswer*),
//   (b) eta and m/m_p have 90 % block-bootstrap intervals (fundamentals_interval) whose half-widths
//       are below stop.eta_tolerance and stop.mass_ratio_tolerance, and
//   (c) the chaos verdict is decided (not undetermined), by the same code analyse_run applies to
//       the stored run file (verdict_so_far on what the file will hold: `gdsweep analyse` of the
//       file gives the verdict the loop decided).
// A pure function of what the engine shows: a resumed run stops where an uninterrupted one does.
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <vector>

#include "analysis/bootstrap.hpp"
#include "analysis/run_analysis.hpp"
#include "engine/run/run.hpp"

namespace gds::analysis {

/// eta and m/m_p (eq. 5-6) of the sums of per-period integrals, with a stationary block bootstrap
/// over the periods (Politis & Romano 1994: mean block max(2 tau, n^(1/3)), at most n/4, tau the
/// larger integrated autocorrelation time of the single periods' eta and m/m_p; replicates,
/// level and seed from `opt`).
struct FundamentalsInterval {
  std::size_t periods = 0;
  double eta = NAN, eta_lo = NAN, eta_hi = NAN;
  double mass_ratio = NAN, mass_ratio_lo = NAN, mass_ratio_hi = NAN;
  double tau = 1.0, block = 1.0;
  double eta_half_width() const { return 0.5 * (eta_hi - eta_lo); }
  double mass_ratio_half_width() const { return 0.5 * (mass_ratio_hi - mass_ratio_lo); }
};
/// per_period[k] = (re F_k, im F_k, re G_k, im G_k): period k's own integrals (engine Recorder::
/// period_sums, run file /results/period_integrals). M: primary mass, m_p: grain mass, kg.
/// Fewer than 8 periods: NaN intervals.
FundamentalsInterval fundamentals_interval(const std::vector<std::array<double, 4>>& per_period, double M, double m_p,
                                           const BootstrapOptions& opt = {});

/// What the run file would hold if the run stopped at this boundary (engine/output/run_output.cpp).
RunSoFar run_so_far(const AnswerView& view);

/// The decision above, with its reason, on what a run file would hold (`run`), the per-period
/// integrals, the scene's stop keys, the primary mass M and the grains' mass m_p (kg), at drive
/// period `period`.
AnswerDecision decide_answer(const RunSoFar& run, const std::vector<std::array<double, 4>>& period_sums, const StopConfig& stop, double M,
                             double m_p, long long period, const RunAnalysisOptions& opt = {});
/// The same on what the engine shows (run_so_far).
AnswerDecision decide_answer(const AnswerView& view, const RunAnalysisOptions& opt = {});

/// decide_answer as the engine's RunOptions::answer (sweeps wire it when stop.when = "answer").
std::function<AnswerDecision(const AnswerView&)> answer_hook(const RunAnalysisOptions& opt = {});

}  // namespace gds::analysis
