#include "analysis/run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>

#include "analysis/poincare.hpp"
#include "engine/output/atomic_file.hpp"
#include "engine/output/run_output.hpp"
#include "gdsweep/version.hpp"

namespace gds::analysis {

namespace {
Section strobe_section(const std::vector<double>& z, const std::vector<double>& zdot, double scale_z, double scale_zdot) {
  if (z.size() != zdot.size()) throw std::invalid_argument("analyse_strobe: z and zdot lengths differ");
  Section s;
  s.x = z;
  s.v = zdot;
  s.scale_x = scale_z;
  s.scale_v = scale_zdot;
  return s;
}
}  // namespace

ChaosVerdict analyse_strobe(const std::vector<double>& z, const std::vector<double>& zdot,
                            double scale_z, double scale_zdot, const VerdictOptions& opt) {
  return classify_section(strobe_section(z, zdot, scale_z, scale_zdot), opt);
}

ChaosVerdict analyse_strobe(const std::vector<double>& z, const std::vector<double>& zdot, double scale_z,
                            double scale_zdot, const TwinData& twins, const VerdictOptions& opt) {
  return classify_section(strobe_section(z, zdot, scale_z, scale_zdot), twins, opt);
}

TwinData read_twins(const h5::Group& g) {
  TwinData t;
  for (const char* a : {"pairs", "periods"})
    if (!g.has_attr(a)) throw h5::Error(std::string("missing attribute /twins/") + a);
  const auto P = g.attr_int("pairs"), L = g.attr_int("periods");
  if (P < 0 || L < 0) throw h5::Error("/twins: negative pairs or periods");
  t.pairs = static_cast<std::size_t>(P);
  t.periods = static_cast<std::size_t>(L);
  if (g.has_attr("epsilon")) t.epsilon = g.attr_double("epsilon");
  if (g.has_attr("perturbation")) {
    try {
      t.perturbation = g.attr_string("perturbation");
    } catch (const h5::Error&) {
      t.perturbation = "?";  // a variable-length string attribute (h5py): not needed for the analysis
    }
  }
  if (t.pairs == 0) return t;
  for (const char* d : {"start_period", "delta_zdot", "dz", "dzdot", "status"})
    if (!g.exists(d)) throw h5::Error(std::string("missing dataset /twins/") + d);
  t.start_period = g.read_ints("start_period");
  t.delta_zdot = g.read_doubles("delta_zdot");
  t.status = g.read_strings("status");
  if (g.exists("epsilon_pair")) {  // a ladder of kicks (engine twins.ladder)
    t.epsilon_pair = g.read_doubles("epsilon_pair");
    if (t.epsilon_pair.size() != t.pairs) throw h5::Error("/twins: epsilon_pair must have `pairs` entries");
  }
  if (g.exists("periods_pair")) {  // twins that stop once settled (engine twins.stop)
    for (const std::int64_t n : g.read_ints("periods_pair")) {
      if (n < 0 || n > L) throw h5::Error("/twins: periods_pair must lie in 0..periods");
      t.periods_pair.push_back(static_cast<std::size_t>(n));
    }
    if (t.periods_pair.size() != t.pairs) throw h5::Error("/twins: periods_pair must have `pairs` entries");
  }
  std::size_t rz = 0, cz = 0, rv = 0, cv = 0;
  const auto dz = g.read_matrix("dz", rz, cz), dv = g.read_matrix("dzdot", rv, cv);
  if (rz != t.pairs || rv != t.pairs || cz != t.periods + 1 || cv != t.periods + 1)
    throw h5::Error("/twins: dz, dzdot must be [pairs][periods + 1] = [" + std::to_string(t.pairs) + "][" +
                    std::to_string(t.periods + 1) + "], found [" + std::to_string(rz) + "][" + std::to_string(cz) + "] and [" +
                    std::to_string(rv) + "][" + std::to_string(cv) + "]");
  if (t.start_period.size() != t.pairs || t.delta_zdot.size() != t.pairs || t.status.size() != t.pairs)
    throw h5::Error("/twins: start_period, delta_zdot and status must have `pairs` entries");
  for (std::size_t p = 0; p < t.pairs; ++p) {
    t.dz.emplace_back(dz.begin() + static_cast<std::ptrdiff_t>(p * cz), dz.begin() + static_cast<std::ptrdiff_t>((p + 1) * cz));
    t.dzdot.emplace_back(dv.begin() + static_cast<std::ptrdiff_t>(p * cv), dv.begin() + static_cast<std::ptrdiff_t>((p + 1) * cv));
  }
  return t;
}

namespace {

constexpr const char* kSpectrumSignals[] = {"z", "F", "F_part", "grain_com_z"};

double param(const h5::Group& params, const std::string& key) {
  if (!params.exists(key)) throw h5::Error("missing dataset /scene/parameters/" + key);
  return params.read_scalar(key);
}

std::string unit_of(const h5::Group& g, const std::string& name) {
  if (!g.exists(name)) return "";
  const h5::Dataset ds = g.dataset(name);
  return ds.has_attr("unit") ? ds.attr_string("unit") : "";
}

double stdev(const std::vector<double>& x, std::size_t a, std::size_t b) {
  if (b <= a + 1) return 0.0;
  double m = 0.0;
  for (std::size_t i = a; i < b; ++i) m += x[i];
  m /= static_cast<double>(b - a);
  double s = 0.0;
  for (std::size_t i = a; i < b; ++i) s += (x[i] - m) * (x[i] - m);
  return std::sqrt(s / static_cast<double>(b - a));
}

// The stored signals over the measurement window.
struct MeasuredWindow {
  std::vector<double> t;
  double dt = 0.0, t0 = 0.0;
  std::size_t start = 0;  ///< first sample of the measurement window
  std::size_t end = 0;    ///< one past the last sample needed for `periods` whole periods
  std::size_t periods = 0;
  double per = 0.0;       ///< samples per period
};

// What analyse_run reads of a run file before it analyses: the drive, the measured periods, the
// engine's results and the stored signals over the measurement window.
struct RunInputs {
  h5::Group params, results, sig;
  bool have_results = false;  // none for a failed run
  bool have_signals = false;
  double f = 0.0, T = 0.0, omega = 0.0;
  long long periods = 0;  // measured periods
  double t_ms = 0.0;      // start of the first measured period
  MeasuredWindow w;
  bool has_signal(const char* name) const { return have_signals && w.periods > 0 && sig.exists(name); }
  bool has_z_zdot(const VerdictInputs& v) const { return have_signals && w.periods > 0 && v.have_z && v.have_zdot; }
};

// The measured periods and the start of the first: from the driven time and the transient (s),
// and the periods the engine measured (`stored`, > 0: an early stop measures fewer).
void measured_periods(RunInputs& in, double transient, double duration, long long stored) {
  const auto first_period = static_cast<long long>(std::ceil(transient / in.T - 1e-9));
  const auto last_period = static_cast<long long>(std::floor(duration / in.T + 1e-9));
  in.periods = std::max(0LL, last_period - first_period);
  if (stored > 0) in.periods = std::min(in.periods, stored);
  in.t_ms = static_cast<double>(first_period) * in.T;
}

// The scene's drive and measured periods, and the results group.
RunInputs read_inputs(const h5::Group& root) {
  RunInputs in;
  if (!root.exists("scene")) throw h5::Error("missing group /scene");
  const h5::Group scene = root.open_group("scene");
  if (!scene.exists("parameters")) throw h5::Error("missing group /scene/parameters");
  in.params = scene.open_group("parameters");
  const h5::Group& params = in.params;
  const double f = param(params, "drive.frequency");
  const double T = 1.0 / f, omega = 2.0 * std::numbers::pi * f;
  in.f = f, in.T = T, in.omega = omega;
  // Driven time and transient as the engine's recorder takes them: in periods when the scene
  // counts periods (time.periods > 0; files before that key have neither), else in seconds.
  auto periods_or = [&](const char* key, const char* seconds_key) {
    const double n = params.exists(key) ? params.read_scalar(key) : 0.0;
    return n > 0 ? n * T : param(params, seconds_key);
  };
  const double transient = periods_or("time.transient_periods", "time.transient");
  const double duration = periods_or("time.periods", "time.duration");
  if (root.exists("results")) in.results = root.open_group("results");
  in.have_results = root.exists("results") && in.results.exists("eta");
  const long long stored = in.have_results && in.results.exists("periods") ? std::llround(in.results.read_scalar("periods")) : 0;
  measured_periods(in, transient, duration, stored);
  return in;
}

// ---- continuous signals: the measurement window ----
// The window of `in.w.t` (already read) that the measured periods cover.
void window_of(RunInputs& in, std::vector<std::string>& notes) {
  MeasuredWindow& w = in.w;
  const double T = in.T;
  if (w.t.size() < 3) {
    notes.push_back("fewer than 3 signal samples: no spectra or recomputed fundamentals");
    return;
  }
  w.t0 = w.t.front();
  w.dt = (w.t.back() - w.t.front()) / static_cast<double>(w.t.size() - 1);
  w.per = T / w.dt;
  const double eps = 1e-6 * w.dt;
  while (w.start < w.t.size() && w.t[w.start] < in.t_ms - eps) ++w.start;
  // Whole periods from the first measured sample; step one sample back into the transient's
  // end if the last samples do not reach (non-integer samples per period).
  auto fits = [&](std::size_t s, std::size_t n) {
    return s < w.t.size() && w.t[s] + static_cast<double>(n) * T <= w.t.back() + eps;
  };
  std::size_t n = static_cast<std::size_t>(in.periods);
  if (!fits(w.start, n) && w.start > 0 && fits(w.start - 1, n)) --w.start;
  while (n > 0 && !fits(w.start, n)) --n;
  w.periods = n;
  if (n > 0)
    w.end = std::min(w.t.size(), w.start + static_cast<std::size_t>(std::ceil(static_cast<double>(n) * w.per - 1e-9)) + 1);
  if (w.periods < static_cast<std::size_t>(in.periods))
    notes.push_back("signals cover " + std::to_string(w.periods) + " of " + std::to_string(in.periods) + " measured periods");
}

void measurement_window(const h5::Group& root, RunInputs& in, std::vector<std::string>& notes) {
  in.have_signals = root.exists("signals") && root.open_group("signals").exists("t");
  if (!in.have_signals) {
    notes.push_back("no /signals: no spectra or recomputed fundamentals");
    return;
  }
  in.sig = root.open_group("signals");
  in.w.t = in.sig.read_doubles("t");
  window_of(in, notes);
}

// ---- normalisation of the section: the signals' spread, else the fundamental's, else none ----
void section_scales(const RunInputs& in, const VerdictInputs& v, RunAnalysis& a) {
  if (in.has_z_zdot(v)) {
    a.scale_z = stdev(v.z, in.w.start, std::min(in.w.end, v.z.size()));
    a.scale_zdot = stdev(v.zdot, in.w.start, std::min(in.w.end, v.zdot.size()));
    a.scale_source = "signals";
  }
  if (!(a.scale_z > 0.0 && a.scale_zdot > 0.0) && in.have_results && v.have_A_G) {
    const double A = v.A_G;
    a.scale_z = A / (in.omega * in.omega) / std::numbers::sqrt2;
    a.scale_zdot = A / in.omega / std::numbers::sqrt2;
    a.scale_source = "fundamental";
  }
  if (!(a.scale_z > 0.0 && a.scale_zdot > 0.0)) {
    a.scale_z = a.scale_zdot = 0.0;
    a.scale_source = "section";
  }
}

// ---- twin runs (the main evidence when present); empty when absent or without a scale ----
TwinData usable_twins(const VerdictInputs& v, RunAnalysis& a) {
  TwinData twins;
  if (v.have_twins) {
    twins = v.twins;
    if (!twins.empty() && !(a.scale_z > 0.0 && a.scale_zdot > 0.0)) {
      a.notes.push_back("/twins present but no attractor scale (no z/zdot signals, no A_G): twins not used");
      twins = TwinData{};
    }
  } else {
    a.notes.push_back("no /twins: verdict from the section alone");
  }
  return twins;
}

// ---- the section: the measured stroboscopic samples, else interpolated from z, z' ----
Section measured_section(const RunInputs& in, const VerdictInputs& v, RunAnalysis& a) {
  if (v.have_strobe) {
    if (v.strobe_z.size() != v.strobe_zdot.size() || v.strobe_z.size() != v.measured.size())
      throw h5::Error("/strobe: z, zdot and measured lengths differ");
    std::vector<double> zm, zdm;
    for (std::size_t i = 0; i < v.strobe_z.size(); ++i)
      if (v.measured[i]) zm.push_back(v.strobe_z[i]), zdm.push_back(v.strobe_zdot[i]);
    Section s;
    s.x = zm;
    s.v = zdm;
    s.scale_x = a.scale_z;
    s.scale_v = a.scale_zdot;
    return s;
  }
  if (in.has_z_zdot(v)) {
    a.notes.push_back("no /strobe: section interpolated from the stored z, zdot");
    return stroboscopic_section(v.z, v.zdot, in.w.dt, in.omega, in.w.start);
  }
  throw h5::Error("missing dataset /strobe/z (and no /signals/z, /signals/zdot to build a section from)");
}

// What the verdict reads of a run file.
VerdictInputs verdict_inputs(const h5::Group& root, const RunInputs& in) {
  VerdictInputs v;
  v.have_z = in.has_signal("z"), v.have_zdot = in.has_signal("zdot");
  if (v.have_z && v.have_zdot) v.z = in.sig.read_doubles("z"), v.zdot = in.sig.read_doubles("zdot");
  v.have_A_G = in.have_results && in.results.exists("A_G");
  if (v.have_A_G) v.A_G = in.results.read_scalar("A_G");
  if (root.exists("strobe") && root.open_group("strobe").exists("z")) {
    const h5::Group st = root.open_group("strobe");
    for (const char* name : {"zdot", "measured"})
      if (!st.exists(name)) throw h5::Error(std::string("missing dataset /strobe/") + name);
    v.have_strobe = true;
    v.strobe_z = st.read_doubles("z"), v.strobe_zdot = st.read_doubles("zdot");
    v.measured = st.read_ints("measured");
  }
  v.have_twins = root.exists("twins");
  if (v.have_twins) v.twins = read_twins(root.open_group("twins"));
  return v;
}

// The verdict from what was read (a run file, or a run under way: verdict_of below).
void verdict_from(const RunInputs& in, const VerdictInputs& v, const VerdictOptions& opt, RunAnalysis& a) {
  section_scales(in, v, a);
  const TwinData twins = usable_twins(v, a);
  const Section s = measured_section(in, v, a);
  a.verdict = twins.empty() ? classify_section(s, opt) : classify_section(s, twins, opt);
}

// ---- spectra of the stored signals over the measured whole periods ----
void spectra(const RunInputs& in, const RunAnalysisOptions& opt, RunAnalysis& a) {
  const MeasuredWindow& w = in.w;
  for (const char* name : kSpectrumSignals) {
    if (!in.has_signal(name)) continue;
    const auto x = in.sig.read_doubles(name);
    if (x.size() != w.t.size()) {
      a.notes.push_back(std::string("/signals/") + name + " length differs from t: skipped");
      continue;
    }
    const auto len = std::min<std::size_t>(x.size() - w.start,
                                           static_cast<std::size_t>(std::llround(static_cast<double>(w.periods) * w.per)));
    if (len < 16) continue;
    SignalSpectrum s;
    s.signal = name;
    s.unit = unit_of(in.sig, name);
    const PowerSpectrum ps = power_spectrum(std::span<const double>(x).subspan(w.start, len), w.dt, Window::hann, true);
    s.split = spectral_split(ps, in.f, opt.verdict.poincare.max_period);
    s.harmonics = harmonic_amplitudes(ps, in.f, opt.harmonics);
    s.df = ps.df;
    s.periods = static_cast<double>(len) / w.per;
    a.spectra.push_back(std::move(s));
  }
}

// ---- fundamentals from the stored F and Gamma, beside the engine's on-the-fly ones ----
void recompute_fundamentals(const RunInputs& in, RunAnalysis& a) {
  if (!(in.has_signal("F") && in.has_signal("Gamma"))) {
    a.notes.push_back("F and Gamma not both stored: fundamentals not recomputed");
    return;
  }
  const MeasuredWindow& w = in.w;
  auto F = in.sig.read_doubles("F"), G = in.sig.read_doubles("Gamma");
  if (F.size() != w.t.size() || G.size() != w.t.size()) {
    a.notes.push_back("/signals/F or Gamma length differs from t: fundamentals not recomputed");
    return;
  }
  F.resize(w.end);
  G.resize(w.end);
  const h5::Group& params = in.params;
  const double M = param(params, "primary.mass"), g = param(params, "gravity");
  const double r = param(params, "particles.radius");
  const double m_p = param(params, "particles.count") * param(params, "particles.density") * 4.0 / 3.0 *
                     std::numbers::pi * r * r * r;
  RecomputedFundamentals rf;
  rf.loss = loss_factor_and_apparent_mass(F, G, w.dt, in.omega, M, w.start, w.t0, g);
  rf.mass_ratio = m_p > 0 ? rf.loss.apparent_mass / m_p : 0.0;
  rf.sample_interval = w.dt;
  rf.samples_per_period = w.per;
  if (in.have_results) {
    rf.have_on_the_fly = true;
    rf.eta_on_the_fly = in.results.read_scalar("eta");
    rf.mass_ratio_on_the_fly = in.results.read_scalar("mass_ratio");
    rf.A_G_over_g_on_the_fly = in.results.read_scalar("A_G_over_g");
    rf.A_F_on_the_fly = in.results.read_scalar("A_F");
    rf.A_G_on_the_fly = in.results.read_scalar("A_G");
  }
  a.fundamentals = rf;
}

}  // namespace

RunAnalysis verdict_so_far(const RunSoFar& run, const RunAnalysisOptions& opt) {
  RunAnalysis a;
  RunInputs in;
  in.f = run.frequency_Hz;
  in.T = 1.0 / in.f;
  in.omega = 2.0 * std::numbers::pi * in.f;
  // as read_inputs reads them from /scene/parameters (the same arithmetic)
  const double transient = run.transient_periods > 0 ? run.transient_periods * in.T : run.transient_s;
  const double duration = run.periods > 0 ? run.periods * in.T : run.duration_s;
  in.have_results = run.have_results;
  measured_periods(in, transient, duration, run.have_results ? run.measured_periods : 0);
  in.have_signals = run.have_signals;
  if (!in.have_signals) {
    a.notes.push_back("no /signals: no spectra or recomputed fundamentals");
  } else {
    in.w.t = run.t;
    window_of(in, a.notes);
  }
  verdict_from(in, run.v, opt.verdict, a);
  return a;
}

RunAnalysis analyse_run(const h5::Group& root, const RunAnalysisOptions& opt) {
  RunAnalysis a;
  a.status = root.has_attr("status") ? root.attr_string("status") : "unknown";
  RunInputs in = read_inputs(root);
  measurement_window(root, in, a.notes);
  verdict_from(in, verdict_inputs(root, in), opt.verdict, a);
  spectra(in, opt, a);
  recompute_fundamentals(in, a);
  return a;
}

namespace {

// A string dataset that carries a `unit` attribute like every other quantity (empty: text).
void write_text(const h5::Group& g, const std::string& name, const std::string& value) {
  g.write_string(name, value).attr("unit", std::string());
}

// The steps of write_analysis, in its order (each a part of /analysis, analysis/run_analysis.md).

// A finite scalar (a NaN or infinite one is left out).
void put(const h5::Group& g, const char* name, double x, const char* unit) {
  if (std::isfinite(x)) g.write_scalar(name, x, unit);
}

// The group's attributes: format, build, the verdict and the notes.
void write_header(const h5::Group& g, const RunAnalysis& a) {
  const ChaosVerdict& v = a.verdict;
  g.attr("format", std::string("gdsweep-analysis"));
  g.attr("format_version", static_cast<std::int64_t>(kAnalysisFormatVersion));
  g.attr("version", std::string(build::kVersion));
  g.attr("git_commit", std::string(build::kGitCommit));
  g.attr("created_utc", utc_now_iso());
  g.attr("verdict", std::string(to_string(v.regime)));
  g.attr("reason", std::string(to_string(v.reason)));
  g.attr("summary", v.summary);
  std::string notes;
  for (const auto& n : a.notes) notes += (notes.empty() ? "" : "; ") + n;
  g.attr("notes", notes);
}

// The verdict, the section's scales, the Poincare dispersion and the information indicators.
void write_indicators(const h5::Group& g, const RunAnalysis& a) {
  const ChaosVerdict& v = a.verdict;
  write_text(g, "verdict", to_string(v.regime));
  write_text(g, "reason", to_string(v.reason));
  write_text(g, "summary", v.summary);
  write_text(g, "scale_source", a.scale_source);
  g.write_scalar("period", static_cast<double>(v.period), "1");
  g.write_scalar("section_points", static_cast<double>(v.periods), "1");
  g.write_scalar("scale_z", a.scale_z, "m");
  g.write_scalar("scale_zdot", a.scale_zdot, "m s-1");

  // Poincare: D_k for k = 1..max_period (index k-1), and at the verdict's period (or k = 1).
  const auto& p = v.poincare;
  if (p.dispersion.size() > 1) {
    g.write("poincare_dispersion_k", std::vector<double>(p.dispersion.begin() + 1, p.dispersion.end()), "1");
    const std::size_t k = (v.regime == Regime::periodic && v.period > 0 && v.period < p.dispersion.size()) ? v.period : 1;
    g.write_scalar("poincare_dispersion", p.dispersion[k], "1");
    if (p.order.size() > k) g.write_scalar("poincare_order_score", p.order[k], "1");
  }
  write_text(g, "poincare_kind", to_string(p.kind));
  if (v.zero_one) {
    g.write_scalar("K", v.zero_one->K, "1");
    g.write_scalar("K_q25", v.zero_one->K_q25, "1");
    g.write_scalar("K_q75", v.zero_one->K_q75, "1");
  }
  if (v.lyapunov) {
    g.write_scalar("lyapunov_per_period", v.lyapunov->exponent, "period-1");
    g.write_scalar("lyapunov_fit_r2", v.lyapunov->fit_r2, "1");
  }
  if (v.determinism) {
    g.write_scalar("determinism_error", v.determinism->error, "1");
    g.write_scalar("determinism_surrogate_error", v.determinism->surrogate_error, "1");
    const double floor = v.determinism->surrogate_min > 0 ? v.determinism->surrogate_min : v.determinism->surrogate_error;
    g.write_scalar("determinism_ratio", floor > 0 ? v.determinism->error / floor : 1.0, "1");
  }
}

// ---- the verdict's evidence (flat scalars: the store's summary columns) ----
void write_evidence(const h5::Group& g, const ChaosVerdict& v) {
  const auto& e = v.evidence;
  write_text(g, "reason_text", v.reason_text);
  if (e.D1.replicates) {
    put(g, "chaos_D1", e.D1.value, "1");
    put(g, "chaos_D1_corrected", e.D1.corrected, "1");
    put(g, "chaos_D1_lo", e.D1.lo, "1");
    put(g, "chaos_D1_hi", e.D1.hi, "1");
    put(g, "chaos_k", static_cast<double>(e.Dk.k), "1");
    put(g, "chaos_Dk", e.Dk.value, "1");
    put(g, "chaos_Dk_lo", e.Dk.lo, "1");
    put(g, "chaos_Dk_hi", e.Dk.hi, "1");
    put(g, "chaos_tau", e.Dk.tau, "period");
    put(g, "chaos_n_eff", e.Dk.n_eff, "1");
    put(g, "chaos_ci_level", e.Dk.level, "1");
  }
  put(g, "chaos_floor", e.floor, "1");
  write_text(g, "chaos_floor_source", e.floor_source);
  put(g, "chaos_scatter_above_floor", e.scatter_above_floor ? 1.0 : 0.0, "1");
  put(g, "chaos_bands", static_cast<double>(e.bands), "1");
}

// A ladder of kicks: every rung, largest kick first (chaos_verdict.cpp weigh_rungs).
void write_rungs(const h5::Group& g, const VerdictEvidence& e) {
  std::vector<double> d0, dip, plateau, sat, followed;
  std::vector<std::string> behaviour;
  for (const auto& r : e.rungs) {
    d0.push_back(r.d0), dip.push_back(r.dip), plateau.push_back(r.plateau), sat.push_back(r.saturation);
    followed.push_back(static_cast<double>(r.periods));
    behaviour.emplace_back(to_string(r.behaviour));
  }
  g.write("twin_rung_epsilon", e.rung_epsilon, "1");
  g.write("twin_rung_d0", d0, "1");
  g.write("twin_rung_dip", dip, "1");
  g.write("twin_rung_plateau", plateau, "1");
  g.write("twin_rung_saturation", sat, "1");
  g.write("twin_rung_periods", followed, "period");
  g.write_strings("twin_rung_behaviour", behaviour);
  put(g, "twin_deciding_rung", static_cast<double>(e.deciding_rung), "1");
  write_text(g, "twin_rung_note", e.rung_note);
}

// The deciding twins: their behaviour, curve and FSLE, and the rungs of a ladder.
void write_twins(const h5::Group& g, const VerdictEvidence& e) {
  const auto& t = *e.twins;
  write_text(g, "twin_behaviour", to_string(t.behaviour));
  write_text(g, "twin_description", t.description);
  put(g, "twin_pairs_ok", static_cast<double>(t.pairs_ok), "1");
  put(g, "twin_periods", static_cast<double>(t.periods), "period");
  put(g, "twin_d0", t.d0, "1");
  put(g, "twin_dip", t.dip, "1");
  put(g, "twin_plateau", t.plateau, "1");
  put(g, "twin_floor", t.floor, "1");
  put(g, "twin_floor_upper_bound", t.floor_upper_bound ? 1.0 : 0.0, "1");
  put(g, "twin_decay_per_period", t.multiplier, "1");
  put(g, "twin_saturation", t.saturation, "1");
  put(g, "twin_saturation_period", t.saturation_period, "period");
  put(g, "fsle_lambda", t.fsle_lambda, "period-1");
  put(g, "fsle_slope", t.fsle_slope, "1");
  put(g, "fsle_scales", static_cast<double>(t.fsle.size()), "1");
  if (!t.curve.empty()) g.write("twin_curve", t.curve, "1");
  if (e.deciding_rung < e.rung_epsilon.size()) put(g, "twin_epsilon", e.rung_epsilon[e.deciding_rung], "1");
  if (e.rungs.size() > 1) write_rungs(g, e);
  if (!t.fsle.empty()) {
    std::vector<double> dl, lm, tm;
    for (const auto& sc : t.fsle) dl.push_back(sc.delta), lm.push_back(sc.lambda), tm.push_back(sc.mean_time);
    g.write("fsle_delta", dl, "1");
    g.write("fsle_lambda_of_delta", lm, "period-1");
    g.write("fsle_time", tm, "period");
  }
}

// /analysis/spectra/<signal>: the spectral split and the harmonics of each signal.
void write_spectra(const h5::Group& g, const std::vector<SignalSpectrum>& spectra) {
  const h5::Group sp = g.create_group("spectra");
  for (const auto& s : spectra) {
    const h5::Group q = sp.create_group(s.signal);
    q.write_scalar("harmonic_fraction", s.split.harmonic_fraction, "1");
    q.write_scalar("subharmonic_fraction", s.split.subharmonic_fraction, "1");
    q.write_scalar("broadband_fraction", s.split.broadband_fraction, "1");
    const std::string u2 = s.unit.empty() ? "1" : "(" + s.unit + ")2";
    q.write_scalar("total_power", s.split.total_power, u2);
    q.write("harmonic_amplitudes", s.harmonics, s.unit.empty() ? "1" : s.unit);
    if (s.split.subharmonic_by_denominator.size() > 2)
      q.write("subharmonic_fraction_q", std::vector<double>(s.split.subharmonic_by_denominator.begin() + 2,
                                                            s.split.subharmonic_by_denominator.end()), "1");
    q.write_scalar("df", s.df, "Hz");
    q.write_scalar("periods", s.periods, "1");
  }
}

// /analysis/fundamentals: recomputed from the stored signals, and their differences from the
// engine's on-the-fly ones.
void write_fundamentals(const h5::Group& g, const RecomputedFundamentals& rf) {
  const auto& L = rf.loss;
  const h5::Group q = g.create_group("fundamentals");
  q.attr("method", std::string("trapezoidal rule over the stored F and Gamma (analysis/fundamentals.hpp)"));
  q.write_scalar("A_F", L.force.amplitude, "N");
  q.write_scalar("phi_F", L.force.phase, "rad");
  q.write_scalar("A_G", L.acceleration.amplitude, "m s-2");
  q.write_scalar("phi_G", L.acceleration.phase, "rad");
  q.write_scalar("loss_angle", L.loss_angle, "rad");
  q.write_scalar("eta", L.eta, "1");
  q.write_scalar("apparent_mass", L.apparent_mass, "kg");
  q.write_scalar("mass_ratio", rf.mass_ratio, "1");
  q.write_scalar("A_G_over_g", L.scaled_acceleration, "1");
  q.write_scalar("periods", static_cast<double>(L.force.periods), "1");
  q.write_scalar("sample_interval", rf.sample_interval, "s");
  q.write_scalar("samples_per_period", rf.samples_per_period, "1");
  if (rf.have_on_the_fly) {
    q.write_scalar("eta_minus_on_the_fly", L.eta - rf.eta_on_the_fly, "1");
    q.write_scalar("mass_ratio_minus_on_the_fly", rf.mass_ratio - rf.mass_ratio_on_the_fly, "1");
    auto rel = [](double x, double ref) { return ref != 0.0 ? x / ref - 1.0 : 0.0; };
    q.write_scalar("A_F_relative_difference", rel(L.force.amplitude, rf.A_F_on_the_fly), "1");
    q.write_scalar("A_G_relative_difference", rel(L.acceleration.amplitude, rf.A_G_on_the_fly), "1");
  }
}

}  // namespace

void write_analysis(const h5::Group& root, const RunAnalysis& a) {
  if (root.exists("analysis")) root.remove("analysis");
  const h5::Group g = root.create_group("analysis");
  write_header(g, a);
  write_indicators(g, a);
  write_evidence(g, a.verdict);
  if (a.verdict.evidence.twins) write_twins(g, a.verdict.evidence);
  if (!a.spectra.empty()) write_spectra(g, a.spectra);
  if (a.fundamentals) write_fundamentals(g, *a.fundamentals);
}

RunAnalysis analyse_run_file(const std::string& path, const RunAnalysisOptions& opt) {
  {
    // another program's file (or a sweep's store) is refused before it is opened for writing;
    // a file without the attribute but with a /scene (hand-made) goes on to the checks below
    const h5::File probe(path, h5::File::Mode::read);
    const h5::Group root = probe.root();
    const bool tagged = root.has_attr("format");
    std::string format;
    try {
      if (tagged) format = root.attr_string("format");
    } catch (const h5::Error&) {
      // not our kind of attribute (h5py writes variable-length strings): not our file
    }
    if (tagged ? format != "gdsweep-run" : !root.exists("scene"))
      throw h5::Error("not a gdsweep run file (no format = \"gdsweep-run\"; a sweep's run files are DIR/runs/<id>.h5)");
  }
  // Edited in memory and written back whole through a temporary file: a full disk or a kill
  // leaves the run file as it was, never half-updated.
  const h5::File file(path, h5::File::Mode::edit_in_memory);
  const h5::Group root = file.root();
  RunAnalysis a = analyse_run(root, opt);
  write_analysis(root, a);
  replace_file(path, [&](const std::string& tmp) { file.save_as(tmp); });
  return a;
}

}  // namespace gds::analysis
