// Per-run analysis (analysis/run_analysis.hpp): a synthetic run file (forced Duffing oscillator in
// a run file's layout) with known verdicts and a known loss factor, and one short real engine run
// whose recomputed fundamentals must agree with the engine's on-the-fly accumulation.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/run_analysis.hpp"
#include "engine/output/h5.hpp"
#include "engine/run/run.hpp"
#include "engine/output/run_output.hpp"
#include "engine/scene/scene_io.hpp"
#include "test_systems.hpp"
#include "twin_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;
namespace h5 = gds::h5;

namespace {

std::string temp_path(const std::string& stem) {
  return (std::filesystem::temp_directory_path() / (stem + "." + std::to_string(::getpid()) + ".h5")).string();
}

// The forced Duffing oscillator of the verdict tests (delta .3, alpha -1, beta 1, w 1.2) written
// as a run: z = x, zdot = x', Gamma = x'' from the equation of motion, and the force of a
// "device" F = M Gamma + M g + c zdot (a dashpot of coefficient c), whose fundamental gives
// exactly eta = c / (M w) and m = sqrt(M^2 + (c/w)^2) - M (Gamma_1 = -w^2 z_1, zdot_1 = j w z_1).
struct Synthetic {
  double gamma = 0.2, w = 1.2, M = 2.0, c = 0.3, g = 9.8;
  std::size_t transient_periods = 20, measured_periods = 60, per_period = 50;
};

constexpr double kDensity = 8000.0, kRadius = 0.003, kCount = 10.0;
double m_p() { return kCount * kDensity * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius; }

void write_synthetic(const std::string& path, const Synthetic& s) {
  const std::size_t periods = s.transient_periods + s.measured_periods;
  const auto tr = gt::duffing(0.3, -1.0, 1.0, s.gamma, s.w, periods, 300, s.per_period);
  const double T = 2.0 * std::numbers::pi / s.w;
  std::vector<double> t, G, F;
  for (std::size_t i = 0; i < tr.x.size(); ++i) {
    const double ti = static_cast<double>(i) * tr.dt;
    const double x = tr.x[i], v = tr.v[i];
    const double a = s.gamma * std::cos(s.w * ti) - 0.3 * v + x - x * x * x;
    t.push_back(ti);
    G.push_back(a);
    F.push_back(s.M * a + s.M * s.g + s.c * v);
  }
  std::vector<double> st_t, st_z, st_v;
  std::vector<std::int64_t> st_k, st_m;
  for (std::size_t k = 0; k <= periods; ++k) {
    const std::size_t i = k * s.per_period;
    st_k.push_back(static_cast<std::int64_t>(k));
    st_t.push_back(t[i]);
    st_z.push_back(tr.x[i]);
    st_v.push_back(tr.v[i]);
    st_m.push_back(k >= s.transient_periods ? 1 : 0);
  }
  h5::File f(path, h5::File::Mode::truncate);
  const auto root = f.root();
  root.attr("format", std::string("gdsweep-run"));
  root.attr("status", std::string("completed"));
  const auto scene = root.create_group("scene");
  scene.attr("name", std::string("duffing"));
  const auto p = scene.create_group("parameters");
  p.write_scalar("drive.frequency", s.w / (2.0 * std::numbers::pi), "Hz");
  p.write_scalar("time.transient", static_cast<double>(s.transient_periods) * T, "s");
  p.write_scalar("time.duration", static_cast<double>(periods) * T, "s");
  p.write_scalar("primary.mass", s.M, "kg");
  p.write_scalar("gravity", s.g, "m s-2");
  p.write_scalar("particles.radius", kRadius, "m");
  p.write_scalar("particles.density", kDensity, "kg m-3");
  p.write_scalar("particles.count", kCount, "1");
  // The "on-the-fly" values a perfect engine would have produced.
  const double eta = s.c / (s.M * s.w);
  const double m = std::hypot(s.M, s.c / s.w) - s.M;
  const auto res = root.create_group("results");
  res.write_scalar("eta", eta, "1");
  res.write_scalar("mass_ratio", m / m_p(), "1");
  res.write_scalar("A_G_over_g", 1.0, "1");
  res.write_scalar("A_F", 1.0, "N");
  res.write_scalar("A_G", 1.0, "m s-2");
  res.write_scalar("periods", static_cast<double>(s.measured_periods), "1");
  const auto sig = root.create_group("signals");
  sig.write("t", t, "s");
  sig.write("z", tr.x, "m");
  sig.write("zdot", tr.v, "m s-1");
  sig.write("Gamma", G, "m s-2");
  sig.write("F", F, "N");
  const auto st = root.create_group("strobe");
  st.write("period", st_k, "1");
  st.write("t", st_t, "s");
  st.write("z", st_z, "m");
  st.write("zdot", st_v, "m s-1");
  st.write("measured", st_m, "1");
}

std::string dataset_unit(const h5::Group& g, const std::string& name) {
  if (!g.exists(name)) return "<missing dataset>";
  const h5::Dataset ds = g.dataset(name);
  return ds.has_attr("unit") ? ds.attr_string("unit") : "<no unit>";
}

}  // namespace

// Period-1 Duffing (gamma 0.2): periodic k = 1, and the loss factor of the dashpot device.
TEST(RunAnalysis, SyntheticPeriodicDuffing) {
  const std::string path = temp_path("ra_duffing_p1");
  Synthetic s;
  write_synthetic(path, s);
  const ga::RunAnalysis a = ga::analyse_run_file(path);
  EXPECT_EQ(a.verdict.regime, ga::Regime::periodic) << a.verdict.summary;
  EXPECT_EQ(a.verdict.period, 1u);
  EXPECT_EQ(a.verdict.periods, s.measured_periods + 1);  // both ends of the window are strobed
  EXPECT_EQ(a.scale_source, "signals");
  ASSERT_TRUE(a.fundamentals.has_value());
  const auto& rf = *a.fundamentals;
  EXPECT_EQ(rf.loss.force.periods, s.measured_periods);
  // 1e-5: the RK4 samples (50 per period) satisfy zdot_1 = j w z_1 only to the integrator's
  // accuracy (measured 1.4e-6 on eta, 8e-7 kg on m); the quadrature itself is exact here.
  EXPECT_NEAR(rf.loss.eta, s.c / (s.M * s.w), 1e-5);
  EXPECT_NEAR(rf.mass_ratio * m_p(), std::hypot(s.M, s.c / s.w) - s.M, 1e-5);
  ASSERT_EQ(a.spectra.size(), 2u);  // z and F are stored, F_part and grain_com_z are not
  EXPECT_EQ(a.spectra[0].signal, "z");
  EXPECT_GT(a.spectra[0].split.harmonic_fraction, 0.999);

  // The group as written, every quantity with its unit; analysing again replaces it.
  EXPECT_NO_THROW(ga::analyse_run_file(path));
  {
    h5::File f(path, h5::File::Mode::read);
    const auto g = f.root().open_group("analysis");
    EXPECT_EQ(g.read_string("verdict"), "periodic");
    EXPECT_EQ(g.attr_string("verdict"), "periodic");
    EXPECT_EQ(g.read_scalar("period"), 1.0);
    EXPECT_EQ(dataset_unit(g, "verdict"), "");
    EXPECT_EQ(dataset_unit(g, "period"), "1");
    EXPECT_EQ(dataset_unit(g, "poincare_dispersion"), "1");
    EXPECT_EQ(dataset_unit(g, "scale_z"), "m");
    const auto q = g.open_group("fundamentals");
    EXPECT_EQ(dataset_unit(q, "eta"), "1");
    EXPECT_EQ(dataset_unit(q, "apparent_mass"), "kg");
    EXPECT_NEAR(q.read_scalar("eta_minus_on_the_fly"), 0.0, 1e-5);
    EXPECT_NEAR(q.read_scalar("mass_ratio_minus_on_the_fly"), 0.0, 1e-5 / m_p());
    const auto sz = g.open_group("spectra").open_group("z");
    EXPECT_EQ(dataset_unit(sz, "harmonic_amplitudes"), "m");
    EXPECT_EQ(dataset_unit(sz, "total_power"), "(m)2");
    EXPECT_FALSE(g.open_group("spectra").exists("F_part"));
  }
  std::remove(path.c_str());
}

// Chaotic Duffing (gamma 0.5) over 300 measured periods: chaotic, with K, lambda and E stored.
TEST(RunAnalysis, SyntheticChaoticDuffing) {
  const std::string path = temp_path("ra_duffing_chaos");
  Synthetic s;
  s.gamma = 0.5;
  s.measured_periods = 300;
  write_synthetic(path, s);
  const ga::RunAnalysis a = ga::analyse_run_file(path);
  EXPECT_EQ(a.verdict.regime, ga::Regime::chaotic) << a.verdict.summary;
  {
    h5::File f(path, h5::File::Mode::read);
    const auto g = f.root().open_group("analysis");
    EXPECT_EQ(g.read_string("verdict"), "chaotic");
    EXPECT_GT(g.read_scalar("K"), 0.5);
    EXPECT_GT(g.read_scalar("lyapunov_per_period"), 0.05);
    EXPECT_LT(g.read_scalar("determinism_ratio"), 0.5);
    EXPECT_EQ(dataset_unit(g, "lyapunov_per_period"), "period-1");
    EXPECT_GT(g.open_group("spectra").open_group("z").read_scalar("broadband_fraction"), 0.3);
  }
  std::remove(path.c_str());
}

// Too few measured periods: undetermined, and the strobe alone suffices (no signals stored).
TEST(RunAnalysis, StrobeOnlyShortRunIsUndetermined) {
  ga::ChaosVerdict v = ga::analyse_strobe({1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}, 1.0, 1.0);
  EXPECT_EQ(v.regime, ga::Regime::undetermined);
  EXPECT_EQ(v.reason, ga::VerdictReason::too_few_periods);
}

// Missing data: the error names what is missing.
TEST(RunAnalysis, MissingDataIsNamed) {
  const std::string path = temp_path("ra_missing");
  {
    h5::File f(path, h5::File::Mode::truncate);
    const auto p = f.root().create_group("scene").create_group("parameters");
    p.write_scalar("time.transient", 0.1, "s");
  }
  try {
    ga::analyse_run_file(path);
    FAIL() << "no error";
  } catch (const h5::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/scene/parameters/drive.frequency"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ga::analyse_run_file(path + ".does-not-exist"), h5::Error);
  std::remove(path.c_str());
}

// A real short engine run (flat preset, 20 grains, dt 5e-7 s, 0.5 s with a 0.2 s transient:
// 4 measured periods at 15 Hz), F, Gamma, z, zdot recorded at every step.
//
// Every-step signals: the engine accumulates eq. (3)-(4) by the rectangle rule over the steps
// n in (start, end] with the mean removed; the analysis integrates the stored samples by the
// trapezoidal rule over [start, end]. Over exactly whole periods (dt is aligned to the period) the
// two differ only by half the difference of the first and last samples' terms, relative
// |x_end - x_start| / (N |A|) with N ~ 5e5 steps, plus round-off; the bound is computed from the
// stored end samples (Gamma can sit on an impact spike at either end) and asserted with a 1.5x
// margin.
//
// Decimated to the preset's 1 kHz (66.7 samples per period): the impacts (microseconds long) are
// then sampled, not integrated, so the stored F and Gamma no longer represent the step-by-step
// signals; the difference is measured and reported (README: m/m_p 0.58 instead of 1.39 here), and
// only A_G/g, dominated by the smooth spring-mass motion, is asserted (5 %).
TEST(RunAnalysis, RealRunRecomputedFundamentalsAgree) {
  gds::Scene s = gds::load_scene("flat");
  s.particles.count = 20;
  s.time.dt_s = 5e-7;
  s.time.duration_s = 0.5;
  s.time.transient_s = 0.2;
  s.record.signals = {gds::Signal::F, gds::Signal::Gamma, gds::Signal::z, gds::Signal::zdot};
  s.record.sample_rate_Hz = 1.0 / s.time.dt_s;
  gds::validate_scene(s);
  gds::RunResult run = gds::run_scene(s);
  ASSERT_EQ(run.status, gds::RunStatus::completed);
  ASSERT_GT(run.fundamentals.periods, 0);

  const std::string path = temp_path("ra_real_full");
  gds::write_run_file(run, path);
  const ga::RunAnalysis a = ga::analyse_run_file(path);
  ASSERT_TRUE(a.fundamentals.has_value());
  const auto& rf = *a.fundamentals;
  const auto& otf = run.fundamentals;
  std::printf("every step: samples/period %.3f, periods %zu (engine %lld)\n", rf.samples_per_period,
              rf.loss.force.periods, otf.periods);
  std::printf("  eta %.9f vs %.9f   m/m_p %.9f vs %.9f   A_G/g %.9f vs %.9f   A_F %.9g vs %.9g\n", rf.loss.eta, otf.eta,
              rf.mass_ratio, otf.mass_ratio, rf.loss.scaled_acceleration, otf.A_G_over_g, rf.loss.force.amplitude, otf.A_F);
  std::printf("  verdict: %s\n", a.verdict.summary.c_str());
  EXPECT_EQ(static_cast<long long>(rf.loss.force.periods), otf.periods);
  // The bound of the endpoint weighting, from the data: with x_s, x_e the samples at the window's
  // ends, |dA|/A <= |x_s - x_e| / (N A) and |dphi| <= the same; eta and m/m_p follow.
  double t_first = -1, t_last = -1;
  for (const auto& st : run.strobe)
    if (st.measured) { if (t_first < 0) t_first = st.t; t_last = st.t; }
  const auto i_s = static_cast<std::size_t>(std::llround(t_first / run.provenance.dt_s));
  const auto i_e = static_cast<std::size_t>(std::llround(t_last / run.provenance.dt_s));
  const auto& Fs = run.signals[static_cast<int>(gds::Signal::F)];
  const auto& Gs = run.signals[static_cast<int>(gds::Signal::Gamma)];
  ASSERT_LT(i_e, Gs.size());
  const double N = static_cast<double>(i_e - i_s);
  const double dF = std::abs(Fs[i_s] - Fs[i_e]) / (N * otf.A_F), dG = std::abs(Gs[i_s] - Gs[i_e]) / (N * otf.A_G);
  const double tol = 1.5 * (dF + dG) + 1e-9;
  std::printf("  endpoint bound: dF %.3g dG %.3g\n", dF, dG);
  EXPECT_NEAR(rf.loss.force.amplitude / otf.A_F, 1.0, 1.5 * dF + 1e-9);
  EXPECT_NEAR(rf.loss.acceleration.amplitude / otf.A_G, 1.0, 1.5 * dG + 1e-9);
  EXPECT_NEAR(std::remainder(rf.loss.force.phase - otf.phi_F, 2 * std::numbers::pi), 0.0, 1.5 * dF + 1e-9);
  EXPECT_NEAR(std::remainder(rf.loss.acceleration.phase - otf.phi_G, 2 * std::numbers::pi), 0.0, 1.5 * dG + 1e-9);
  EXPECT_NEAR(rf.loss.eta, otf.eta, (1 + otf.eta * otf.eta) * tol);
  const double m_p = 20 * 9.0817e-4;
  EXPECT_NEAR(rf.mass_ratio, otf.mass_ratio, (otf.A_F / otf.A_G) / m_p * tol);
  // 5 strobe points (4 periods): too few for any verdict.
  EXPECT_EQ(a.verdict.regime, ga::Regime::undetermined);
  EXPECT_EQ(a.verdict.reason, ga::VerdictReason::too_few_periods);
  std::remove(path.c_str());

  // The same run with its signals decimated to the preset's 1 kHz sampling.
  const auto every = static_cast<std::size_t>(std::llround(1.0 / (1000.0 * run.provenance.dt_s)));
  gds::RunResult dec = run;
  dec.scene.record.sample_rate_Hz = 1000.0;
  dec.t.clear();
  for (auto& v : dec.signals) v.clear();
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    if (std::llround(run.t[i] / run.provenance.dt_s) % static_cast<long long>(every) != 0) continue;
    dec.t.push_back(run.t[i]);
    for (auto sg : run.recorded) dec.signals[static_cast<int>(sg)].push_back(run.signals[static_cast<int>(sg)][i]);
  }
  const std::string path2 = temp_path("ra_real_1khz");
  gds::write_run_file(dec, path2);
  const ga::RunAnalysis b = ga::analyse_run_file(path2);
  ASSERT_TRUE(b.fundamentals.has_value());
  const auto& rb = *b.fundamentals;
  std::printf("1 kHz: samples/period %.3f, periods %zu\n", rb.samples_per_period, rb.loss.force.periods);
  std::printf("  eta %.6f vs %.6f   m/m_p %.6f vs %.6f   A_G/g %.6f vs %.6f\n", rb.loss.eta, otf.eta, rb.mass_ratio,
              otf.mass_ratio, rb.loss.scaled_acceleration, otf.A_G_over_g);
  EXPECT_EQ(static_cast<long long>(rb.loss.force.periods), otf.periods);
  EXPECT_NEAR(rb.loss.scaled_acceleration / otf.A_G_over_g, 1.0, 0.05);
  std::remove(path2.c_str());
}

namespace {

// The damper model of tests/analysis/test_twins.cpp written as a run file with a /twins group in
// the engine's layout (analysis/run_analysis.md).
void write_twin_run(const std::string& path, const gt::TwinExperiment& ex, const gt::DamperModel& m, bool with_twins,
                    std::int64_t periods_attr = -1) {
  h5::File f(path, h5::File::Mode::truncate);
  const auto root = f.root();
  root.attr("format", std::string("gdsweep-run"));
  root.attr("status", std::string("completed"));
  const auto p = root.create_group("scene").create_group("parameters");
  const double T = m.T();
  const std::size_t periods = ex.section.size();
  p.write_scalar("drive.frequency", 1.0 / T, "Hz");
  p.write_scalar("time.transient", 0.0, "s");
  p.write_scalar("time.duration", static_cast<double>(periods) * T, "s");
  const auto sig = root.create_group("signals");
  std::vector<double> t(ex.y.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i) * ex.dt;
  sig.write("t", t, "s");
  sig.write("z", ex.y, "m");
  sig.write("zdot", ex.ydot, "m s-1");
  const auto st = root.create_group("strobe");
  st.write("z", ex.section.x, "m");
  st.write("zdot", ex.section.v, "m s-1");
  st.write("measured", std::vector<std::int64_t>(periods, 1), "1");
  if (!with_twins) return;
  const auto& tw = ex.twins;
  const auto g = root.create_group("twins");
  g.attr("pairs", static_cast<std::int64_t>(tw.pairs));
  g.attr("periods", periods_attr >= 0 ? periods_attr : static_cast<std::int64_t>(tw.periods));
  g.attr("epsilon", tw.epsilon);
  g.attr("perturbation", std::string("primary velocity"));
  g.write("start_period", tw.start_period, "1");
  g.write("delta_zdot", tw.delta_zdot, "m s-1");
  std::vector<double> dz, dv;
  for (std::size_t q = 0; q < tw.pairs; ++q) {
    dz.insert(dz.end(), tw.dz[q].begin(), tw.dz[q].end());
    dv.insert(dv.end(), tw.dzdot[q].begin(), tw.dzdot[q].end());
  }
  g.write_matrix("dz", dz.data(), tw.pairs, tw.periods + 1, "m");
  g.write_matrix("dzdot", dv.data(), tw.pairs, tw.periods + 1, "m s-1");
  // status as 16-byte null-terminated strings, as other C writers store them: a layout the wrapper
  // never writes (its fixed strings are null-padded, as wide as the longest), hence the C API here
  const std::size_t w = 16;
  std::vector<char> buf(tw.pairs * w, '\0');
  for (std::size_t q = 0; q < tw.pairs; ++q) std::memcpy(buf.data() + q * w, tw.status[q].c_str(), std::min(w, tw.status[q].size()));
  const hid_t ty = H5Tcopy(H5T_C_S1);
  H5Tset_size(ty, w);
  const hsize_t dims[1] = {tw.pairs};
  const hid_t sp = H5Screate_simple(1, dims, nullptr);
  const hid_t ds = H5Dcreate2(g.id(), "status", ty, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  H5Dclose(ds);
  H5Sclose(sp);
  H5Tclose(ty);
}

}  // namespace

// /twins is read when present and decides; its evidence is written under /analysis with units.
// The jittered cycle (bath kf = 0.01) -> periodic 1 with a measured floor; the strongly driven
// read-out of the chaotic ring (kf = 1) -> chaotic; without /twins the same file says what twins
// would resolve.
TEST(RunAnalysis, TwinsAreReadAndDecide) {
  for (double kf : {0.01, 1.0}) {
    gt::DamperModel m;
    m.kf = kf;
    m.kb = 1.0;
    const auto ex = gt::twin_experiment(m, 300, 120, 8, 60);
    const std::string path = temp_path(kf < 0.1 ? "ra_twins_thin" : "ra_twins_chaos");
    write_twin_run(path, ex, m, true);
    const ga::RunAnalysis a = ga::analyse_run_file(path);
    EXPECT_EQ(a.scale_source, "signals");
    ASSERT_TRUE(a.verdict.evidence.twins.has_value());
    if (kf < 0.1) {
      EXPECT_EQ(a.verdict.regime, ga::Regime::periodic) << a.verdict.summary;
      EXPECT_EQ(a.verdict.evidence.floor_source, "twins");
    } else {
      EXPECT_EQ(a.verdict.regime, ga::Regime::chaotic) << a.verdict.summary;
    }
    {
      h5::File f(path, h5::File::Mode::read);
      const auto g = f.root().open_group("analysis");
      EXPECT_EQ(g.attr_int("format_version"), 2);
      EXPECT_EQ(dataset_unit(g, "chaos_D1"), "1");
      EXPECT_LE(g.read_scalar("chaos_D1_lo"), g.read_scalar("chaos_D1"));
      EXPECT_GE(g.read_scalar("chaos_D1_hi"), g.read_scalar("chaos_D1_lo"));
      EXPECT_EQ(dataset_unit(g, "fsle_lambda"), kf < 0.1 ? "<missing dataset>" : "period-1");
      EXPECT_EQ(g.read_string("twin_behaviour"), kf < 0.1 ? "decay" : "exponential_growth");
      EXPECT_EQ(g.exists("twin_floor"), kf < 0.1);
      EXPECT_EQ(dataset_unit(g, "twin_curve"), "1");
      EXPECT_FALSE(g.read_string("reason_text").empty());
    }
    write_twin_run(path, ex, m, false);
    const ga::RunAnalysis b = ga::analyse_run_file(path);
    EXPECT_FALSE(b.verdict.evidence.twins.has_value());
    if (kf > 0.1) {
      EXPECT_NE(b.verdict.reason_text.find("twins"), std::string::npos) << b.verdict.reason_text;
    }
    std::remove(path.c_str());
  }
}

// A /twins group that does not match its own attributes is refused with a message naming it.
TEST(RunAnalysis, InconsistentTwinsAreNamed) {
  gt::DamperModel m;
  m.kf = 0.01;
  m.kb = 1.0;
  const auto ex = gt::twin_experiment(m, 50, 40, 3, 12);
  const std::string path = temp_path("ra_twins_bad");
  write_twin_run(path, ex, m, true, 20);  // the attribute claims 20 periods, the rows hold 13
  try {
    ga::analyse_run_file(path);
    FAIL() << "no error";
  } catch (const h5::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/twins"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

namespace gds::analysis {
namespace {
// The engine writes each pair's status with h5::Group::write_strings: null-padded, exactly as wide
// as the longest ("ok": 2 bytes, no terminator). read_twins must read every entry whole: a
// null-terminated read of that width cut "ok" to "o" and made every pair unusable.
TEST(RunAnalysis, TwinStatusWrittenByTheEngineIsReadWhole) {
  const std::string path = (std::filesystem::temp_directory_path() / ("gdsweep_twin_status_" + std::to_string(::getpid()) + ".h5")).string();
  const std::vector<std::vector<std::string>> cases{{"ok", "ok", "ok"}, {"ok", "ok", "unstable at step 7"}};
  {
    h5::File f(path, h5::File::Mode::truncate);
    for (std::size_t c = 0; c < cases.size(); ++c) {
      const auto g = f.root().create_group("twins" + std::to_string(c));
      g.attr("pairs", std::int64_t{3});
      g.attr("periods", std::int64_t{1});
      g.write("start_period", std::vector<std::int64_t>{1, 2, 3}, "1");
      g.write("delta_zdot", std::vector<double>{0.1, 0.1, 0.1}, "m s-1");
      const std::vector<double> rows{0, 0, 0, 0, 0, 0};
      g.write_matrix("dz", rows.data(), 3, 2, "m");
      g.write_matrix("dzdot", rows.data(), 3, 2, "m s-1");
      g.write_strings("status", cases[c]);
    }
  }
  h5::File f(path, h5::File::Mode::read);
  for (std::size_t c = 0; c < cases.size(); ++c)
    EXPECT_EQ(read_twins(f.root().open_group("twins" + std::to_string(c))).status, cases[c]) << "case " << c;
  std::filesystem::remove(path);
}

// Variable-length strings (h5py's default for str, the wrapper's Strings::variable) read through the same call.
TEST(RunAnalysis, VariableLengthStringsAreRead) {
  const std::string path = (std::filesystem::temp_directory_path() / ("gdsweep_vlen_" + std::to_string(::getpid()) + ".h5")).string();
  const std::vector<std::string> want{"ok", "", "unstable at step 7"};
  {
    h5::File f(path, h5::File::Mode::truncate);
    f.root().write_strings("status", want, h5::Strings::variable);
  }
  h5::File f(path, h5::File::Mode::read);
  EXPECT_EQ(f.root().read_strings("status"), want);
  std::filesystem::remove(path);
}
}  // namespace
}  // namespace gds::analysis
