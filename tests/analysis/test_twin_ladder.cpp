// The chaos verdict with a ladder of kicks (issue 32; analysis/chaos_verdict.cpp weigh_rungs) on
// systems whose truth is known, each checked across the ladder's scales (every kick halved and
// doubled) and the twin lengths 32 and 64, so that the verdict is seen not to flip with its own
// knobs:
//   (a) a stable 6-cycle with independent jitter inside each cluster: periodic 6, its floor D6;
//   (b) twins that decay for a few periods and diverge after 3-11 more (onset drawn per pair):
//       chaotic, found without being told when;
//   (c) a thin orbit (a linear oscillator) driven weakly by a chaotic 40-site bath: a kick below
//       the many-body floor is carried up to the floor, which alone looks like chaos; with a kick
//       above the floor in the ladder the verdict is periodic 1.
// Each also with the engine's settled stop (twins.stop = "settled", engine/twins/twins.hpp): every rung
// cut where its first pair's separation is flat (the engine's own test, twin_settled), the rows
// after it NaN as the engine leaves them: the same verdict, at a fraction of the twin periods.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

#include "analysis/answer.hpp"
#include "analysis/chaos_verdict.hpp"
#include "analysis/run_analysis.hpp"
#include "analysis/twins.hpp"
#include "engine/common/rng.hpp"
#include "engine/twins/twins.hpp"
#include "twin_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;
using ga::Regime;

namespace {

void report(const char* name, const ga::ChaosVerdict& v) {
  std::printf("[%s] %s\n    reason: %s\n", name, v.summary.c_str(), v.reason_text.c_str());
  for (std::size_t i = 0; i < v.evidence.rungs.size(); ++i) {
    const auto& r = v.evidence.rungs[i];
    std::printf("    rung %zu: %s d0 %.3g dip %.3g plateau %.3g (flat %d) sat %.2f mu %.3g\n", i, ga::to_string(r.behaviour), r.d0, r.dip,
                r.plateau, r.plateau_flat ? 1 : 0, r.saturation, r.multiplier);
  }
}

// Appends the pairs of `rung` (kicked by `eps`) to `t`, recording each pair's epsilon as the run
// file's /twins/epsilon_pair does.
void add_rung(ga::TwinData& t, const ga::TwinData& rung, double eps) {
  t.periods = rung.periods;
  for (std::size_t p = 0; p < rung.pairs; ++p) {
    t.start_period.push_back(rung.start_period[p]);
    t.delta_zdot.push_back(rung.delta_zdot[p]);
    t.dz.push_back(rung.dz[p]);
    t.dzdot.push_back(rung.dzdot[p]);
    t.status.push_back(rung.status[p]);
    t.epsilon_pair.push_back(eps);
    ++t.pairs;
  }
  t.epsilon = std::max(t.epsilon, eps);
}

// `pairs` synthetic twins of L periods kicked by d0, started 10 + gap p periods in, the rows
// n >= 1 from row(p, n, dz, dzdot) (normalised units: the sections' scales are 1); row 0 is the
// kick as applied, (0, d0).
template <class Row>
ga::TwinData synthetic_twins(std::size_t pairs, std::size_t L, double d0, std::int64_t gap, Row row) {
  ga::TwinData t;
  t.pairs = pairs;
  t.periods = L;
  t.epsilon = d0;
  for (std::size_t p = 0; p < pairs; ++p) {
    std::vector<double> a(L + 1), b(L + 1);
    for (std::size_t n = 1; n <= L; ++n) row(p, n, a[n], b[n]);
    a[0] = 0.0, b[0] = d0;
    t.dz.push_back(a);
    t.dzdot.push_back(b);
    t.start_period.push_back(10 + gap * static_cast<std::int64_t>(p));
    t.delta_zdot.push_back(d0);
    t.status.push_back("ok");
  }
  return t;
}

// The ladder as the engine's settled stop leaves it (engine/twins/twins.hpp): rung r's length is the
// first n >= min_periods at which its first pair is flat (twin_settled_length; omega 1: the synthetic
// rows are in normalised units already), else L; each pair's rows after its rung's length NaN.
ga::TwinData settled(ga::TwinData t, int min_periods = 12) {
  t.periods_pair.assign(t.pairs, t.periods);
  const auto L = static_cast<long long>(t.periods);
  for (std::size_t first = 0; first < t.pairs; ++first) {
    if (first > 0 && t.epsilon_pair[first] == t.epsilon_pair[first - 1]) continue;  // not a rung's first pair
    const long long len = gds::twin_settled_length(t.dz[first], t.dzdot[first], L, 1.0, min_periods);
    for (std::size_t p = first; p < t.pairs && t.epsilon_pair[p] == t.epsilon_pair[first]; ++p) {
      t.periods_pair[p] = static_cast<std::size_t>(len);
      for (long long n = len + 1; n <= L; ++n) t.dz[p][n] = t.dzdot[p][n] = NAN;
    }
  }
  return t;
}

// Twin periods followed, and the verdict with the settled stop: the same regime and period as `v`.
void expect_same_when_settled(const ga::Section& s, const ga::TwinData& ladder, const ga::ChaosVerdict& v) {
  const ga::TwinData cut = settled(ladder);
  std::size_t followed = 0;
  for (const std::size_t n : cut.periods_pair) followed += n;
  const auto w = ga::classify_section(s, cut);
  report(("  settled stop: " + std::to_string(followed) + " of " + std::to_string(ladder.pairs * ladder.periods) + " twin periods").c_str(), w);
  EXPECT_EQ(w.regime, v.regime) << w.summary;
  EXPECT_EQ(w.period, v.period) << w.summary;
}

constexpr double kJitter = 0.03;  // per coordinate, in the section's normalised units
constexpr std::size_t kPoints = 200;

// (a) Six clusters on a circle of radius 1 in the normalised plane (D1 ~ 0.7), Gaussian jitter
// kJitter per coordinate inside each. A twin kicked by d0 at period start keeps its cluster: its
// offset decays with multiplier 0.6 and its own jitter is drawn independently of the main run's,
// so the separation settles at the clusters' spread, about 2 D6, far below the band 2 D1.
ga::Section six_cycle(gds::Rng& rng) {
  ga::Section s;
  for (std::size_t n = 0; n < kPoints; ++n) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(n % 6) / 6.0;
    s.x.push_back(std::cos(a) + kJitter * rng.normal());
    s.v.push_back(std::sin(a) + kJitter * rng.normal());
  }
  s.scale_x = s.scale_v = 1.0;
  return s;
}

ga::TwinData six_cycle_twins(gds::Rng& rng, std::size_t pairs, std::size_t L, double d0) {
  return synthetic_twins(pairs, L, d0, 20, [&](std::size_t p, std::size_t n, double& dz, double& dzdot) {
    const double kick = d0 * std::pow(0.6, static_cast<double>(n));
    const double th = 0.7 * static_cast<double>(n) + static_cast<double>(p);
    dz = kick * std::sin(th) + kJitter * (rng.normal() - rng.normal());
    dzdot = kick * std::cos(th) + kJitter * (rng.normal() - rng.normal());
  });
}

TEST(TwinLadder, JitteredSixCycleIsPeriodSixAtEveryScaleAndLength) {
  for (const std::size_t L : {32u, 64u})
    for (const double scale : {0.5, 1.0, 2.0}) {
      gds::Rng rng = gds::Rng::from_seed(7);
      const ga::Section s = six_cycle(rng);
      ga::TwinData ladder;  // a kick above the floor (2 D6 ~ 0.06) and one below it
      add_rung(ladder, six_cycle_twins(rng, 3, L, 0.4 * scale), 0.4 * scale);
      add_rung(ladder, six_cycle_twins(rng, 3, L, 0.025 * scale), 0.025 * scale);
      const auto v = ga::classify_section(s, ladder);
      report(("six-cycle ladder L " + std::to_string(L) + " scale " + std::to_string(scale)).c_str(), v);
      EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
      EXPECT_EQ(v.period, 6u);
      EXPECT_EQ(v.evidence.rungs.size(), 2u);
      EXPECT_FALSE(v.evidence.scatter_above_floor) << "the floor is the clusters' own jitter";
      expect_same_when_settled(s, ladder, v);
      // one rung alone, below the floor: the plateau at the clusters' spread decides (rule S)
      const auto below = ga::classify_section(s, six_cycle_twins(rng, 3, L, 0.02 * scale));
      report("six-cycle, one kick below the floor", below);
      EXPECT_EQ(below.regime, Regime::periodic) << below.summary;
      EXPECT_EQ(below.period, 6u);
      EXPECT_EQ(below.evidence.floor_source, "twins_cluster_spread");
      EXPECT_NEAR(below.evidence.floor / below.evidence.Dk.value, 1.0, 0.35);
    }
}

// (b) A chaotic section (a Gaussian cloud of SD 0.5: no clusters, band 2 D1 ~ 1.4). Each twin's
// kick first decays (multiplier 0.5 per period for 3 periods), then grows exponentially from the
// 4th period after an onset drawn per pair (0-8 periods), until the twin is an independent point
// of the cloud; from then on its separation is the difference of two independent draws.
ga::TwinData late_divergence(gds::Rng& rng, std::size_t pairs, std::size_t L, double d0) {
  std::vector<double> onset;  // per pair: 3 + 0..8 periods
  for (std::size_t p = 0; p < pairs; ++p) onset.push_back(3.0 + std::floor(9.0 * rng.uniform()));
  std::vector<bool> independent(pairs, false);
  return synthetic_twins(pairs, L, d0, 15, [&](std::size_t p, std::size_t n, double& dz, double& dzdot) {
    const double x = static_cast<double>(n);
    const double g = x <= 3.0 ? d0 * std::pow(0.5, x) : d0 * 0.125 * std::exp(0.6 * std::max(0.0, x - onset[p]));
    independent[p] = independent[p] || g > 0.5;
    const double th = 0.9 * x + static_cast<double>(p);
    dz = independent[p] ? 0.5 * (rng.normal() - rng.normal()) : g * std::sin(th);
    dzdot = independent[p] ? 0.5 * (rng.normal() - rng.normal()) : g * std::cos(th);
  });
}

TEST(TwinLadder, LateDivergenceIsChaoticAtEveryScaleAndLength) {
  for (const std::size_t L : {32u, 64u})
    for (const double scale : {0.5, 1.0, 2.0}) {
      gds::Rng rng = gds::Rng::from_seed(11);
      ga::Section s;
      for (std::size_t n = 0; n < kPoints; ++n) s.x.push_back(0.5 * rng.normal()), s.v.push_back(0.5 * rng.normal());
      s.scale_x = s.scale_v = 1.0;
      ga::TwinData ladder;
      add_rung(ladder, late_divergence(rng, 3, L, 0.2 * scale), 0.2 * scale);
      add_rung(ladder, late_divergence(rng, 3, L, 0.05 * scale), 0.05 * scale);
      const auto v = ga::classify_section(s, ladder);
      report(("late divergence L " + std::to_string(L) + " scale " + std::to_string(scale)).c_str(), v);
      EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
      ASSERT_TRUE(v.evidence.twins);
      EXPECT_GE(v.evidence.twins->saturation, 0.5);
      expect_same_when_settled(s, ladder, v);
    }
}

// (c) The thin real orbits' stand-in (tests/analysis/test_twins.cpp "JitteredCycleIsPeriodOne":
// D1 ~ 0.016): a kick of epsilon 0.002 lies below the floor and the bath carries it up to the
// floor's plateau, which is also the section's spread; a kick of 0.05 x scale decays onto that
// same plateau. The ladder's verdict is periodic 1 with the floor measured, and says why the
// small kick's growth is not chaos.
TEST(TwinLadder, KickBelowTheFloorIsNotChaos) {
  gt::DamperModel m;
  m.kf = 0.01;
  m.kb = 1.0;
  for (const double scale : {0.5, 1.0, 2.0})
    for (const std::size_t L : {32u, 64u}) {
      const double big = 0.1 * scale, small = 0.004 * scale;
      const auto hi = gt::twin_experiment(m, 300, 120, 6, L, big);
      const auto lo = gt::twin_experiment(m, 300, 120, 6, L, small);
      ga::TwinData ladder;
      add_rung(ladder, hi.twins, big);
      add_rung(ladder, lo.twins, small);
      const auto v = ga::classify_section(hi.section, ladder);
      report(("bath kf 0.01 ladder scale " + std::to_string(scale) + " L " + std::to_string(L)).c_str(), v);
      EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
      EXPECT_EQ(v.period, 1u);
      EXPECT_EQ(v.evidence.floor_source, "twins");
      ASSERT_EQ(v.evidence.rungs.size(), 2u);
      EXPECT_EQ(v.evidence.rungs[0].behaviour, ga::TwinBehaviour::decay);
      const auto& low = v.evidence.rungs[1];
      const bool grew = low.behaviour == ga::TwinBehaviour::exponential_growth || low.behaviour == ga::TwinBehaviour::diffusive_growth ||
                        low.behaviour == ga::TwinBehaviour::fast_growth;
      if (grew && low.saturation >= 0.5) {  // it reached the section's spread: the verdict says why that is not chaos
        EXPECT_NE(v.evidence.rung_note.find("below the many-body floor"), std::string::npos) << v.evidence.rung_note;
      }
      expect_same_when_settled(hi.section, ladder, v);
      // (the small kick alone, as one fixed epsilon: the verdict the ladder corrects, printed)
      report("  the small kick alone", ga::classify_section(lo.section, lo.twins));
    }
}

// One rung is the verdict as before the ladder: the same twins given with and without a uniform
// epsilon_pair decide alike (a run file without /twins/epsilon_pair is one rung).
TEST(TwinLadder, OneRungIsTheVerdictWithoutALadder) {
  gds::Rng rng = gds::Rng::from_seed(3);
  const ga::Section s = six_cycle(rng);
  ga::TwinData one = six_cycle_twins(rng, 3, 32, 0.4);
  const auto plain = ga::classify_section(s, one);
  one.epsilon_pair.assign(one.pairs, 0.4);
  const auto tagged = ga::classify_section(s, one);
  EXPECT_EQ(plain.summary, tagged.summary);
  EXPECT_EQ(plain.reason_text, tagged.reason_text);
  EXPECT_EQ(tagged.evidence.rungs.size(), 1u);
  EXPECT_TRUE(tagged.evidence.rung_note.empty());
}

// twin_rungs cuts each rung at its pairs' followed length (/twins/periods_pair): the rung's
// `periods` is that length and its rows end there, so the NaN the engine leaves after it are
// never read; without periods_pair nothing is cut.
TEST(TwinLadder, RungsAreCutWhereTheirTwinsStopped) {
  gds::Rng rng = gds::Rng::from_seed(5);
  ga::TwinData ladder;
  add_rung(ladder, six_cycle_twins(rng, 2, 32, 0.4), 0.4);
  add_rung(ladder, six_cycle_twins(rng, 2, 32, 0.1), 0.1);
  EXPECT_EQ(ga::twin_rungs(ladder)[0].periods, 32u);
  ladder.periods_pair = {14, 14, 20, 20};
  for (std::size_t p = 0; p < 4; ++p)
    for (std::size_t n = ladder.periods_pair[p] + 1; n <= 32; ++n) ladder.dz[p][n] = ladder.dzdot[p][n] = NAN;
  const auto rungs = ga::twin_rungs(ladder);
  ASSERT_EQ(rungs.size(), 2u);
  EXPECT_EQ(rungs[0].epsilon, 0.4);
  EXPECT_EQ(rungs[0].periods, 14u);
  EXPECT_EQ(rungs[1].periods, 20u);
  for (const auto& r : rungs)
    for (std::size_t p = 0; p < r.pairs; ++p) {
      ASSERT_EQ(r.dz[p].size(), r.periods + 1);
      for (const double x : r.dz[p]) EXPECT_TRUE(std::isfinite(x));
    }
  EXPECT_EQ(ga::analyse_twins(rungs[1], 1.0, 1.0).periods, 20u);
}


// ---- The answer stop (stop.when = "answer", analysis/answer.hpp) on the same systems ----
// The run as the stop sees it, period by period (p0 = 0): section points 0..p; the twins laid into
// the engine's answer window (start_k = 32 + round(k (67 - L) / (P - 1)), engine twin_start_periods;
// their rows are the ones computed for them), "ok" once finished, cut at p and "not completed"
// before; exact per-period integrals (eta and m/m_p known: the verdict alone decides); the continuous
// y, y' as the stored signals when given, else the scales 1 from A_G. Returns the first stop, its
// verdict (verdict_so_far: what the run file would give), and the verdict of the whole run.
struct AnswerLoop {
  long long stopped = -1;
  ga::ChaosVerdict at_stop, full;
  std::string reason;
};
AnswerLoop answer_loop(const ga::Section& s, const ga::TwinData& ladder, const std::vector<double>* y = nullptr,
                       const std::vector<double>* ydot = nullptr, double dt = 0.0, double T = 0.0) {
  AnswerLoop out;
  const std::size_t N = s.size(), P = ladder.pairs, L = ladder.periods;
  std::vector<std::int64_t> start(P);
  for (std::size_t k = 0; k < P; ++k)
    start[k] = 32 + static_cast<std::int64_t>((2 * k * (67 - L) + (P - 1)) / (2 * (P - 1)));
  gds::StopConfig stop;
  stop.when = gds::StopWhen::answer;
  const std::complex<double> F0 = std::polar(7.0, -0.1), G0(-3.0, 0.0);
  std::vector<std::array<double, 4>> sums;
  const std::size_t per = y ? static_cast<std::size_t>(std::llround(T / dt)) : 0;
  ga::RunSoFar run;
  run.frequency_Hz = y ? 1.0 / T : 1.0 / (2.0 * std::numbers::pi);
  run.periods = static_cast<double>(N);
  run.have_results = true;
  run.v.have_A_G = true;
  run.v.A_G = std::numbers::sqrt2;  // without signals: the section's scales 1, 1
  run.v.have_strobe = true;
  run.v.have_twins = true;
  for (std::size_t p = 0; p < N; ++p) {
    run.v.strobe_z.push_back(s.x[p]), run.v.strobe_zdot.push_back(s.v[p]), run.v.measured.push_back(1);
    run.measured_periods = static_cast<long long>(p);
    if (p > 0) sums.push_back({F0.real(), F0.imag(), G0.real(), G0.imag()});
    if (y) {
      run.have_signals = run.v.have_z = run.v.have_zdot = true;
      run.t.clear();
      for (std::size_t i = 0; i <= per * p; ++i) run.t.push_back(static_cast<double>(i) * dt);
      run.v.z.assign(y->begin(), y->begin() + static_cast<std::ptrdiff_t>(per * p + 1));
      run.v.zdot.assign(ydot->begin(), ydot->begin() + static_cast<std::ptrdiff_t>(per * p + 1));
    }
    ga::TwinData t = ladder;
    t.start_period = start;
    for (std::size_t k = 0; k < P; ++k) {
      const auto s0 = static_cast<std::size_t>(start[k]);
      t.status[k] = s0 + L <= p ? "ok" : "not completed";
      for (std::size_t n = 0; n <= L; ++n)
        if (s0 + n > p) t.dz[k][n] = t.dzdot[k][n] = NAN;
      if (s0 > p) t.delta_zdot[k] = NAN;
    }
    run.v.twins = t;
    const gds::AnswerDecision d = ga::decide_answer(run, sums, stop, 1.0, 1.0, static_cast<long long>(p));
    if (d.stop) {
      if (p + 1 >= 100)  // a verdict that is not an exact period: every twin had finished
        for (std::size_t k = 0; k < P; ++k) EXPECT_EQ(t.status[k], "ok") << "pair " << k << " at period " << p;
      out.stopped = static_cast<long long>(p);
      out.reason = d.reason;
      out.at_stop = ga::verdict_so_far(run).verdict;
      break;
    }
  }
  out.full = ga::classify_section(s, ladder);
  return out;
}

void expect_answer_as_full(const char* name, const AnswerLoop& a) {
  std::printf("[%s] answer stop at %lld of %zu periods: %s\n    full run: %s\n", name, a.stopped, a.full.periods, a.at_stop.summary.c_str(),
              a.full.summary.c_str());
  ASSERT_GE(a.stopped, 99) << "a verdict other than an exact period needs 100 section points";
  EXPECT_LT(a.stopped, static_cast<long long>(a.full.periods) - 1) << "the stop did not come early";
  EXPECT_EQ(a.at_stop.regime, a.full.regime) << a.at_stop.summary;
  EXPECT_EQ(a.at_stop.period, a.full.period) << a.at_stop.summary;
}

// Law: on the three systems of known truth (a stable 6-cycle with jitter, twins that decay and then
// diverge, a thin orbit in a chaotic bath) the answer stop ends the run at the verdict's minimum
// of 100 section points (of 200) with the verdict of the whole run, which is the truth.
TEST(TwinLadder, AnswerStopEndsEarlyWithTheFullRunsVerdict) {
  {
    gds::Rng rng = gds::Rng::from_seed(7);
    const ga::Section s = six_cycle(rng);
    ga::TwinData ladder;
    add_rung(ladder, six_cycle_twins(rng, 3, 32, 0.4), 0.4);
    add_rung(ladder, six_cycle_twins(rng, 3, 32, 0.025), 0.025);
    const AnswerLoop a = answer_loop(s, ladder);
    expect_answer_as_full("six-cycle", a);
    EXPECT_EQ(a.full.regime, Regime::periodic);
    EXPECT_EQ(a.full.period, 6u);
  }
  {
    gds::Rng rng = gds::Rng::from_seed(11);
    ga::Section s;
    for (std::size_t n = 0; n < kPoints; ++n) s.x.push_back(0.5 * rng.normal()), s.v.push_back(0.5 * rng.normal());
    s.scale_x = s.scale_v = 1.0;
    ga::TwinData ladder;
    add_rung(ladder, late_divergence(rng, 3, 32, 0.2), 0.2);
    add_rung(ladder, late_divergence(rng, 3, 32, 0.05), 0.05);
    const AnswerLoop a = answer_loop(s, ladder);
    expect_answer_as_full("late divergence", a);
    EXPECT_EQ(a.full.regime, Regime::chaotic);
  }
  {
    gt::DamperModel m;
    m.kf = 0.01;
    m.kb = 1.0;
    const auto hi = gt::twin_experiment(m, 300, kPoints, 3, 32, 0.1);
    const auto lo = gt::twin_experiment(m, 300, kPoints, 3, 32, 0.004);
    ga::TwinData ladder;
    add_rung(ladder, hi.twins, 0.1);
    add_rung(ladder, lo.twins, 0.004);
    const AnswerLoop a = answer_loop(hi.section, ladder, &hi.y, &hi.ydot, hi.dt, m.T());
    expect_answer_as_full("bath kf 0.01", a);
    EXPECT_EQ(a.full.regime, Regime::periodic);
    EXPECT_EQ(a.full.period, 1u);
  }
}

}  // namespace
