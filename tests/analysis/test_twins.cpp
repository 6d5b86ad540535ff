// Twin-run analysis (analysis/twins.hpp), the block bootstrap of D_k (analysis/bootstrap.hpp) and
// the verdict built on them, on systems whose truth is known and that look like a granular
// damper: a driven, damped oscillator (the primary mass) two-way coupled to a Lorenz-96 ring of
// 40 sites (the grains' stand-in: extensive high-dimensional chaos). The twins are made by the
// tests exactly as the engine makes them (tests/analysis/twin_systems.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/bootstrap.hpp"
#include "analysis/chaos_verdict.hpp"
#include "engine/common/rng.hpp"
#include "analysis/twins.hpp"
#include "twin_systems.hpp"

namespace ga = gds::analysis;
namespace gt = gds::analysis::testing;
using ga::Regime;
using ga::TwinBehaviour;

namespace {

// One line per system for analysis/README.md's validation table.
void report(const char* name, const ga::ChaosVerdict& v) {
  const auto& e = v.evidence;
  std::printf("[%s] %s\n", name, v.summary.c_str());
  if (e.twins) {
    const auto& t = *e.twins;
    std::printf("    twins: %s | D%zu corrected %.3g | floor %.3g (%s)\n", t.description.c_str(), e.Dk.k, e.Dk.corrected,
                e.floor, e.floor_source.c_str());
  }
  std::printf("    reason: %s\n", v.reason_text.c_str());
}

// Synthetic twin data with a prescribed separation d_p(n) (the vector turns by 1 rad per period
// in the normalised plane, so the norm is exactly d_p(n)).
ga::TwinData synthetic(std::size_t pairs, std::size_t L, double sz, double szd,
                       const std::function<double(std::size_t, std::size_t)>& d) {
  ga::TwinData t;
  t.pairs = pairs;
  t.periods = L;
  for (std::size_t p = 0; p < pairs; ++p) {
    std::vector<double> a(L + 1), b(L + 1);
    for (std::size_t n = 0; n <= L; ++n) {
      const double th = static_cast<double>(n) + 0.3 * static_cast<double>(p);
      a[n] = d(p, n) * sz * std::cos(th);
      b[n] = d(p, n) * szd * std::sin(th);
    }
    t.dz.push_back(a);
    t.dzdot.push_back(b);
    t.start_period.push_back(static_cast<std::int64_t>(10 * p));
    t.delta_zdot.push_back(b[0]);
    t.status.push_back("ok");
  }
  return t;
}

gt::DamperModel bath(double kf) {
  gt::DamperModel m;
  m.kf = kf;
  m.kb = 1.0;
  return m;
}

// exp(-zeta w0 T): the exact Floquet multiplier of the linear oscillator's stroboscopic map
double linear_multiplier(const gt::DamperModel& m) { return std::exp(-m.zeta * m.w0 * m.T()); }

constexpr std::size_t kTransient = 300, kMeasured = 120, kPairs = 8, kL = 60;

}  // namespace

// ---- the twin analysis on curves of known law ----

// Exponential separation d = d0 e^{lambda n} up to a plateau: the FSLE is lambda at every scale
// (crossing times interpolated in ln d are exact for an exponential) and flat in delta.
TEST(Twins, ExponentialGrowthGivesItsExponent) {
  const double lam = 0.4, d0 = 0.01, P = 1.0;
  const auto t = synthetic(6, 50, 2.0, 3.0, [&](std::size_t p, std::size_t n) {
    return std::min(d0 * (1.0 + 0.01 * static_cast<double>(p)) * std::exp(lam * static_cast<double>(n)), P);
  });
  const auto r = ga::analyse_twins(t, 2.0, 3.0, 0.5);
  EXPECT_EQ(r.behaviour, TwinBehaviour::exponential_growth) << r.description;
  ASSERT_GE(r.fsle.size(), 8u);
  // exact where both crossings lie on the exponential part (r delta at least one step, e^lambda,
  // below the cap; the last scale's crossing interpolates towards the capped sample)
  std::size_t exact = 0;
  for (const auto& s : r.fsle)
    if (s.delta * std::sqrt(2.0) * std::exp(lam) * 1.06 < P) {
      EXPECT_NEAR(s.lambda, lam, 1e-9) << s.delta;
      ++exact;
    }
  EXPECT_GE(exact, 8u);
  EXPECT_GT(r.fsle_slope, -0.1);  // flat in delta (the capped last scale tilts it slightly)
  EXPECT_NEAR(r.plateau, P, 1e-12);
  EXPECT_NEAR(r.saturation, 1.0, 1e-12);  // P = 2 D1 with D1 = 0.5
  EXPECT_TRUE(std::isnan(r.multiplier));  // grows from the start: no decay phase
}

// Diffusive separation d^2 = d0^2 + c n (a random walk): T_r(delta) = (r^2 - 1) delta^2 / c, so
// lambda(delta) ~ delta^-2 (slope -2 in log-log): diffusive, not exponential.
TEST(Twins, DiffusiveGrowthIsNotExponential) {
  const double d0 = 0.01, c = 2e-3;
  const auto t = synthetic(6, 200, 1.0, 1.0, [&](std::size_t p, std::size_t n) {
    return std::sqrt(d0 * d0 * (1.0 + 0.02 * static_cast<double>(p)) + c * static_cast<double>(n));
  });
  const auto r = ga::analyse_twins(t, 1.0, 1.0, 0.5);
  EXPECT_EQ(r.behaviour, TwinBehaviour::diffusive_growth) << r.description;
  EXPECT_LT(r.fsle_slope, -1.5) << r.description;
  EXPECT_GT(r.fsle_slope, -2.5) << r.description;
}

// Decay onto a jitter plateau, d^2 = P^2 + (d0^2 - P^2) mu^{2n}: the floor is P / 2 (a dispersion);
// a pure decay (P = 0) returns its multiplier mu and an upper bound for the floor.
TEST(Twins, DecayGivesFloorAndMultiplier) {
  const double d0 = 0.05, P = 0.01, mu = 0.6;
  auto t = synthetic(5, 60, 1.0, 1.0, [&](std::size_t, std::size_t n) {
    return std::sqrt(P * P + (d0 * d0 - P * P) * std::pow(mu, 2.0 * static_cast<double>(n)));
  });
  auto r = ga::analyse_twins(t, 1.0, 1.0, 0.005);
  EXPECT_EQ(r.behaviour, TwinBehaviour::decay) << r.description;
  EXPECT_TRUE(r.plateau_flat);
  EXPECT_FALSE(r.floor_upper_bound);
  EXPECT_NEAR(r.floor, P / 2.0, 1e-6);
  t = synthetic(5, 40, 1.0, 1.0, [&](std::size_t, std::size_t n) { return d0 * std::pow(mu, static_cast<double>(n)); });
  r = ga::analyse_twins(t, 1.0, 1.0, 0.005);
  EXPECT_EQ(r.behaviour, TwinBehaviour::decay);
  EXPECT_NEAR(r.multiplier, mu, 1e-9);
  EXPECT_TRUE(r.floor_upper_bound);
  EXPECT_LT(r.floor, d0 * std::pow(mu, 39.0));
  ASSERT_FALSE(r.fsle.empty());
  for (const auto& s : r.fsle) EXPECT_NEAR(s.lambda, std::log(mu), 1e-9) << s.delta;  // exact for an exponential
}

// Failed twins (status not "ok", NaN rows) are left out; too few usable pairs -> no twin behaviour.
TEST(Twins, FailedPairsAreLeftOut) {
  auto t = synthetic(4, 30, 1.0, 1.0, [](std::size_t, std::size_t n) { return 0.05 * std::pow(0.7, static_cast<double>(n)); });
  t.status[1] = "unstable: overlap";
  for (std::size_t n = 10; n <= 30; ++n) t.dz[1][n] = t.dzdot[1][n] = NAN;
  auto r = ga::analyse_twins(t, 1.0, 1.0);
  EXPECT_EQ(r.pairs_ok, 3u);
  EXPECT_EQ(r.behaviour, TwinBehaviour::decay);
  t.status[2] = "failed";
  r = ga::analyse_twins(t, 1.0, 1.0);
  EXPECT_EQ(r.behaviour, TwinBehaviour::none);
  EXPECT_NE(r.description.find("usable pairs"), std::string::npos);
}

// ---- the block bootstrap of D_k ----

// Law: for AR(1), tau_int = (1 + rho) / (1 - rho).
TEST(Bootstrap, IntegratedAutocorrelationTimeOfAR1) {
  for (double rho : {0.0, 0.5, 0.9}) {
    auto rng = gds::Rng::from_seed(7);
    std::vector<double> x(40000);
    double a = 0.0;
    for (auto& v : x) v = a = rho * a + std::sqrt(1 - rho * rho) * rng.normal();
    EXPECT_NEAR(ga::integrated_autocorrelation_time(x), (1 + rho) / (1 - rho), 0.1 * (1 + rho) / (1 - rho)) << rho;
  }
}

// Coverage of the population dispersion (sigma per coordinate) by the 90 % interval, over 200
// independent sections. Independent scatter: binomial 99 % band about 0.9 for 200 trials is
// [0.84, 0.95]. AR(1) scatter with rho = 0.9 (tau = 19: n = 200 points are ~10 independent ones):
// the centroids absorb part of the slow scatter (E D^2 = sigma^2 (1 - tau/n)); the bias-corrected
// interval must cover clearly more often than the plain percentile interval. Its coverage stays
// below nominal at such small effective samples (measured, analysis/README.md).
TEST(Bootstrap, CoverageOfTheDispersion) {
  for (double rho : {0.0, 0.9}) {
    int corrected = 0, plain = 0;
    for (int rep = 0; rep < 200; ++rep) {
      auto rng = gds::Rng::from_seed(1000 + static_cast<std::uint64_t>(rep));
      std::vector<ga::Point2> p(200);
      double a = rng.normal(), b = rng.normal();
      for (auto& q : p) {
        a = rho * a + std::sqrt(1 - rho * rho) * rng.normal();
        b = rho * b + std::sqrt(1 - rho * rho) * rng.normal();
        q = {1.0 + 0.02 * a, -1.0 + 0.02 * b};
      }
      ga::BootstrapOptions o;
      o.replicates = 200;
      const auto e = ga::dispersion_estimate(p, 1, o);
      corrected += e.lo <= 0.02 && 0.02 <= e.hi;
      plain += e.boot_lo <= 0.02 && 0.02 <= e.boot_hi;
    }
    std::printf("rho %.1f: coverage corrected %d/200, plain percentile %d/200\n", rho, corrected, plain);
    if (rho == 0.0) {
      EXPECT_GE(corrected, 168);
      EXPECT_LE(corrected, 190);
    } else {
      EXPECT_GT(corrected, plain + 10);
    }
  }
}

// ---- verdicts on systems of known character, twins made as the engine makes them ----

// (a) High-dimensional deterministic chaos seen through a 2-D projection: the oscillator strongly
// driven by the 40-site Lorenz-96 ring (kf = 1). The section fills the attractor and is
// unpredictable in 2-D, so the section alone cannot call it chaos (it says noise_dominated: twins
// decide); the twins grow exponentially (constant FSLE) to the section's spread -> chaotic.
TEST(TwinVerdict, HighDimensionalChaosIsChaotic) {
  const auto ex = gt::twin_experiment(bath(1.0), kTransient, kMeasured, kPairs, kL);
  const auto v = ga::classify_section(ex.section, ex.twins);
  report("L96 read-out kf=1", v);
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
  const auto& t = *v.evidence.twins;
  EXPECT_EQ(t.behaviour, TwinBehaviour::exponential_growth);
  EXPECT_GT(t.fsle_lambda, 0.1);
  EXPECT_GT(t.fsle_slope, -1.0);
  EXPECT_GE(t.saturation, 0.5);
  const auto s = ga::classify_section(ex.section);
  report("L96 read-out kf=1, section only", s);
  EXPECT_EQ(s.regime, Regime::undetermined);
  EXPECT_EQ(s.reason, ga::VerdictReason::noise_dominated);
  EXPECT_NE(s.reason_text.find("twins"), std::string::npos);
  // the shuffled-surrogate test sees noise here: it is blind to high-dimensional chaos
  EXPECT_FALSE(s.determinism->deterministic);
}

// (b) A periodic linear oscillator weakly coupled to the chaotic ring (kf = 0.01, D1 ~ 0.016 like
// the thin real orbits): the kick decays with the oscillator's exact Floquet multiplier
// exp(-zeta w0 T) onto the jitter plateau, which for twins that became independent draws of the
// jitter is 2 D1 -> periodic 1, floor ~ D1. The 0-1 test and Rosenstein see "chaos" (blind).
TEST(TwinVerdict, JitteredCycleIsPeriodOne) {
  for (double kf : {0.005, 0.01}) {
    const auto m = bath(kf);
    const auto ex = gt::twin_experiment(m, kTransient, kMeasured, kPairs, kL);
    const auto v = ga::classify_section(ex.section, ex.twins);
    report(kf == 0.01 ? "bath kf=0.01" : "bath kf=0.005", v);
    EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
    EXPECT_EQ(v.period, 1u);
    const auto& e = v.evidence;
    EXPECT_EQ(e.twins->behaviour, TwinBehaviour::decay);
    EXPECT_EQ(e.floor_source, "twins");
    // the law P = 2 D for independent jitter: floor / D1 = 1 up to the floor's sampling error
    EXPECT_NEAR(e.floor / e.D1.value, 1.0, 0.3) << e.floor << " vs " << e.D1.value;
    EXPECT_FALSE(e.scatter_above_floor);
    // the stroboscopic map of the linear oscillator contracts by exp(-zeta w0 T) = 0.665
    EXPECT_NEAR(e.twins->multiplier, linear_multiplier(m), 0.03);
    EXPECT_GT(v.lyapunov->exponent, 0.5);  // Rosenstein: "positive" for jitter
  }
}

// (b') Period 2 with bath jitter: Duffing (delta 0.3, alpha -1, beta 1, w 1.2, gamma 0.65: a
// period-2 orbit) weakly coupled to the ring. epsilon = 0.02 (above its floor, 2 D2 ~ 0.011):
// decay -> periodic 2. With epsilon = 0.05 the kicked twins jump to the other phase of the
// 2-cycle: they end far further apart than the section's spread (saturation >> 1), the twins are
// set aside with that reason and the section decides (periodic 2).
// The forced Duffing oscillator of the older tests (delta 0.3, alpha -1, beta 1, w 1.2) at forcing gamma.
gt::DamperModel duffing(double gamma) {
  gt::DamperModel d;
  d.duffing = true;
  d.w0 = 1.0;
  d.zeta = 0.15;
  d.alpha = -1.0;
  d.beta = 1.0;
  d.A = gamma;
  d.W = 1.2;
  return d;
}

TEST(TwinVerdict, JitteredPeriodTwo) {
  gt::DamperModel d = duffing(0.65);
  d.kf = 0.0005;
  d.kb = 0.2;
  auto ex = gt::twin_experiment(d, kTransient, kMeasured, kPairs, kL, 0.02);
  auto v = ga::classify_section(ex.section, ex.twins);
  report("Duffing p2 + bath, eps 0.02", v);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.period, 2u);
  EXPECT_EQ(v.evidence.twins->behaviour, TwinBehaviour::decay);
  EXPECT_LT(v.evidence.Dk.value, 0.5 * v.evidence.D1.value);
  ex = gt::twin_experiment(d, kTransient, kMeasured, kPairs, kL, 0.05);
  v = ga::classify_section(ex.section, ex.twins);
  report("Duffing p2 + bath, eps 0.05", v);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.period, 2u);
  EXPECT_GT(v.evidence.twins->saturation, 2.0);
  EXPECT_NE(v.reason_text.find("left the main run's branch"), std::string::npos) << v.reason_text;
}

// (c) Red noise (AR(1), rho = 0.95 per period) forcing a periodic, weakly nonlinear oscillator;
// the twins share the noise realisation (what a deterministic simulator does). Their separation
// obeys the linearised, noise-free dynamics: it decays with exp(-zeta w0 T) to round-off. The
// broad scatter (D1 ~ 0.09, as broad as the real broad bands) is therefore not chaos: periodic 1,
// flagged as scatter far above the floor (an outside force). The section alone says nothing
// chaotic either.
TEST(TwinVerdict, RedNoiseIsNotChaotic) {
  gt::DamperModel m;
  m.beta = 0.02;
  m.red_sigma = 0.15;
  m.red_rho = 0.95;
  const auto ex = gt::twin_experiment(m, kTransient, kMeasured, kPairs, kL);
  const auto v = ga::classify_section(ex.section, ex.twins);
  report("red noise AR(1) 0.95", v);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.period, 1u);
  EXPECT_EQ(v.evidence.twins->behaviour, TwinBehaviour::decay);
  EXPECT_TRUE(v.evidence.scatter_above_floor);
  EXPECT_GT(v.evidence.D1.value, 0.05);
  EXPECT_NEAR(v.evidence.twins->multiplier, linear_multiplier(m), 0.03);
  EXPECT_GT(v.evidence.D1.tau, 5.0);  // the red scatter's memory is measured
  const auto s = ga::classify_section(ex.section);
  report("red noise, section only", s);
  EXPECT_NE(s.regime, Regime::chaotic) << s.summary;
}

// (d) Low-dimensional chaos keeps its verdict with twins: Duffing gamma = 0.5 (no bath). The
// twins grow from the first period (no decay phase) exponentially to the attractor's spread.
TEST(TwinVerdict, DuffingChaosWithTwins) {
  const gt::DamperModel d = duffing(0.5);
  const auto ex = gt::twin_experiment(d, kTransient, kMeasured, kPairs, kL);
  const auto v = ga::classify_section(ex.section, ex.twins);
  report("Duffing chaos gamma 0.5", v);
  EXPECT_EQ(v.regime, Regime::chaotic) << v.summary;
  EXPECT_EQ(v.evidence.twins->behaviour, TwinBehaviour::exponential_growth);
  EXPECT_TRUE(std::isnan(v.evidence.twins->multiplier));
  EXPECT_EQ(ga::classify_section(ex.section).regime, Regime::chaotic);  // the section alone agrees
}

// Without twins the verdict uses the section alone and says what would resolve it: a broad
// jittered section (kf = 0.1, D1 ~ 0.16) is not called periodic; a floor measured elsewhere
// (the caller's, e.g. from seed replicates) is used and reported.
TEST(TwinVerdict, WithoutTwinsTheReasonSaysWhatWouldResolveIt) {
  const auto thin = gt::twin_experiment(bath(0.01), kTransient, kMeasured, 0, kL).section;
  auto v = ga::classify_section(thin);
  report("bath kf=0.01, section only", v);
  EXPECT_EQ(v.regime, Regime::periodic) << v.summary;
  EXPECT_EQ(v.evidence.floor_source, "assumed_noisy_tol");
  EXPECT_NE(v.reason_text.find("twins would measure it"), std::string::npos);
  const auto broad = gt::twin_experiment(bath(0.1), kTransient, kMeasured, 0, kL).section;
  v = ga::classify_section(broad);
  report("bath kf=0.1, section only", v);
  EXPECT_EQ(v.regime, Regime::undetermined) << v.summary;
  EXPECT_NE(v.reason_text.find("twins"), std::string::npos) << v.reason_text;
  ga::VerdictOptions o;
  o.jitter_floor = 0.004;  // a floor far below the scatter: not periodic
  v = ga::classify_section(thin, o);
  EXPECT_EQ(v.regime, Regime::undetermined) << v.summary;
  EXPECT_EQ(v.evidence.floor_source, "caller");
  EXPECT_TRUE(v.evidence.scatter_above_floor);
}
