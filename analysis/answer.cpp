#include "analysis/answer.hpp"

#include <algorithm>
#include <complex>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "engine/common/rng.hpp"

namespace gds::analysis {

namespace {

double quantile_of(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v.back();
}

// eq. (5)-(6) from the complex integrals of F and Gamma (engine fundamentals_from: A = 2 |.|)
void eta_and_mass(std::complex<double> F, std::complex<double> G, double M, double m_p, double& eta, double& mr) {
  eta = std::tan(std::arg(G) + std::numbers::pi - std::arg(F));
  mr = m_p > 0 ? (std::abs(G) > 0 ? std::abs(F) / std::abs(G) - M : -M) / m_p : 0.0;  // (as the engine: 0 without grains)
}

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", x);
  return b;
}

}  // namespace

FundamentalsInterval fundamentals_interval(const std::vector<std::array<double, 4>>& pp, double M, double m_p, const BootstrapOptions& opt) {
  FundamentalsInterval r;
  const std::size_t n = pp.size();
  r.periods = n;
  std::vector<std::complex<double>> F(n), G(n);
  for (std::size_t k = 0; k < n; ++k) F[k] = {pp[k][0], pp[k][1]}, G[k] = {pp[k][2], pp[k][3]};
  auto stat = [&](const std::vector<std::size_t>* idx, double& eta, double& mr) {
    std::complex<double> sf, sg;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = idx ? (*idx)[i] : i;
      sf += F[k], sg += G[k];
    }
    eta_and_mass(sf, sg, M, m_p, eta, mr);
  };
  if (n == 0) return r;
  stat(nullptr, r.eta, r.mass_ratio);
  if (n < 8) return r;
  std::vector<double> e1(n), m1(n);
  for (std::size_t k = 0; k < n; ++k) eta_and_mass(F[k], G[k], M, m_p, e1[k], m1[k]);
  r.tau = std::max(integrated_autocorrelation_time(e1), integrated_autocorrelation_time(m1));
  const double b = stationary_block(r.tau, n, opt.block);
  r.block = b;
  auto rng = Rng::from_seed(opt.seed ^ 0x5eedf00d5eedf00dULL);  // (as dispersion_estimate's stationary bootstrap)
  std::vector<double> re, rm;
  std::vector<std::size_t> idx(n);
  for (std::size_t rep = 0; rep < opt.replicates; ++rep) {
    stationary_indices(rng, n, b, idx);
    double e = 0, m = 0;
    stat(&idx, e, m);
    re.push_back(e), rm.push_back(m);
  }
  if (re.empty()) return r;
  const double a = 0.5 * (1.0 - opt.level);
  r.eta_lo = quantile_of(re, a), r.eta_hi = quantile_of(re, 1.0 - a);
  r.mass_ratio_lo = quantile_of(rm, a), r.mass_ratio_hi = quantile_of(rm, 1.0 - a);
  return r;
}

RunSoFar run_so_far(const AnswerView& view) {
  const Scene& sc = view.scene;
  const Recorder& rec = view.recorder;
  RunSoFar r;
  // /scene/parameters as scene_entries records them
  r.frequency_Hz = sc.drive.frequency_Hz;
  r.transient_periods = static_cast<double>(sc.time.transient_periods);
  r.transient_s = sc.time.transient_s;
  r.periods = static_cast<double>(sc.time.periods);
  r.duration_s = sc.time.duration_s;
  // /results (the run is not unstable here: the engine asks only while it is sound)
  const Fundamentals f = rec.fundamentals();
  r.have_results = true;
  r.measured_periods = f.periods;
  r.v.have_A_G = true;
  r.v.A_G = f.A_G;
  // /signals (written when any signal is recorded)
  r.have_signals = !sc.record.signals.empty();
  r.t = rec.time();
  auto wants = [&](Signal s) { return std::find(sc.record.signals.begin(), sc.record.signals.end(), s) != sc.record.signals.end(); };
  r.v.have_z = r.have_signals && wants(Signal::z);
  r.v.have_zdot = r.have_signals && wants(Signal::zdot);
  if (r.v.have_z && r.v.have_zdot) r.v.z = rec.signal(Signal::z), r.v.zdot = rec.signal(Signal::zdot);
  // /strobe
  r.v.have_strobe = !rec.strobe().empty() || sc.record.strobe;
  for (const auto& s : rec.strobe()) {
    r.v.strobe_z.push_back(s.z);
    r.v.strobe_zdot.push_back(s.zdot);
    r.v.measured.push_back(s.measured ? 1 : 0);
  }
  // /twins: the pairs that have not finished are not "ok" in the file either (TwinRuns::finish)
  if (view.twins && view.twins->pairs > 0) {
    const TwinResults& tw = *view.twins;
    TwinData& t = r.v.twins;
    r.v.have_twins = true;
    t.pairs = static_cast<std::size_t>(tw.pairs);
    t.periods = static_cast<std::size_t>(tw.periods);
    t.epsilon = tw.epsilon;
    t.perturbation = tw.perturbation;
    t.start_period.assign(tw.start_period.begin(), tw.start_period.end());
    t.delta_zdot = tw.delta_zdot;
    t.dz = tw.dz;
    t.dzdot = tw.dzdot;
    t.status = tw.status;
    for (auto& s : t.status)
      if (s.empty()) s = "not completed";
    if (tw.ladder > 1) t.epsilon_pair = tw.pair_epsilon;
    if (tw.settled_stop) t.periods_pair.assign(tw.periods_pair.begin(), tw.periods_pair.end());
  }
  return r;
}

AnswerDecision decide_answer(const RunSoFar& run, const std::vector<std::array<double, 4>>& period_sums, const StopConfig& stop, double M,
                             double m_p, long long period, const RunAnalysisOptions& opt) {
  static_assert(kAnswerExactPeriods == 32 && kAnswerPeriods == 100, "engine/scene/scene.hpp kAnswer* are the verdict's minima");
  if (opt.verdict.min_periods_periodic != static_cast<std::size_t>(kAnswerExactPeriods) ||
      opt.verdict.min_periods != static_cast<std::size_t>(kAnswerPeriods))
    throw std::invalid_argument("decide_answer: the verdict's minimum periods differ from the engine's twin window (engine/scene/scene.hpp kAnswer*)");
  // (a) the verdict's minimum of section points
  std::size_t n = 0;
  for (const auto m : run.v.measured) n += m ? 1 : 0;
  if (n < opt.verdict.min_periods_periodic) return {};
  // (b) eta and m/m_p known to the tolerance
  const FundamentalsInterval fi = fundamentals_interval(period_sums, M, m_p, opt.verdict.bootstrap);
  if (!(fi.eta_half_width() < stop.eta_tolerance && fi.mass_ratio_half_width() < stop.mass_ratio_tolerance)) return {};
  // (c) the verdict decided, as the stored file will give it
  const RunAnalysis a = verdict_so_far(run, opt);
  if (a.verdict.regime == Regime::undetermined) return {};
  AnswerDecision d;
  d.stop = true;
  d.reason = "stop.when = \"answer\" at period " + std::to_string(period) + " (" + std::to_string(fi.periods) + " measured): verdict " +
             to_string(a.verdict.regime) + (a.verdict.regime == Regime::periodic ? " " + std::to_string(a.verdict.period) : std::string()) +
             " from " + std::to_string(n) + " section points; eta " + num(fi.eta) + " [" + num(fi.eta_lo) + ", " + num(fi.eta_hi) +
             "], m/m_p " + num(fi.mass_ratio) + " [" + num(fi.mass_ratio_lo) + ", " + num(fi.mass_ratio_hi) +
             "] (90 % block bootstrap; half-widths below " + num(stop.eta_tolerance) + ", " + num(stop.mass_ratio_tolerance) + ")";
  return d;
}

AnswerDecision decide_answer(const AnswerView& view, const RunAnalysisOptions& opt) {
  const Scene& sc = view.scene;
  if (sc.stop.when != StopWhen::answer) return {};
  std::size_t n = 0;  // (a) first, before anything is copied: the call is made every measured period
  for (const auto& s : view.recorder.strobe()) n += s.measured ? 1 : 0;
  if (n < opt.verdict.min_periods_periodic) return {};
  // A twin under way would be cut short: only an exact period (which reads no twin) may stop then.
  // (With the engine's answer window every twin has finished by min_periods points.)
  bool running = false;
  if (view.twins)
    for (int k = 0; k < view.twins->pairs; ++k) running = running || (view.twins->status[k].empty() && !std::isnan(view.twins->delta_zdot[k]));
  if (running && n >= opt.verdict.min_periods) return {};
  return decide_answer(run_so_far(view), view.recorder.period_sums(), sc.stop, sc.primary.mass_kg, grain_mass_kg(sc) * sc.particles.count,
                       view.period, opt);
}

std::function<AnswerDecision(const AnswerView&)> answer_hook(const RunAnalysisOptions& opt) {
  return [opt](const AnswerView& v) { return decide_answer(v, opt); };
}

}  // namespace gds::analysis
