// time.step_rule = "impact" (MODEL.md eq. 7): the step follows the Hertz contact time at the
// drive's impact speed, t_c ~ v^(-1/5), from the step validated at the reference speed; a bed
// that barely takes off lands as a completely inelastic body (eq. 7a).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <utility>
#include <vector>

#include "engine/common/input_error.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system.hpp"
#include "scene_errors.hpp"

namespace gds {
namespace {

Scene rule_scene(double U_r, double f_Hz) {
  Scene s = preset_scene("flat");
  s.drive.amplitude_m = U_r * s.particles.radius_m;
  s.drive.frequency_Hz = f_Hz;
  s.time.step_rule = StepRule::impact;
  return s;
}

// |Z| of M + m_p moving as one body on the spring and damper, eq. (1): written out here, apart
// from the engine's rigid_device_gain.
double rigid_cavity_amplitude(const Scene& s) {
  const double w = 2 * std::numbers::pi * s.drive.frequency_Hz;
  const double m_p = s.particles.count * s.particles.density_kg_per_m3 * 4.0 / 3.0 * std::numbers::pi * std::pow(s.particles.radius_m, 3);
  const auto& p = s.primary;
  const std::complex<double> Z = s.drive.amplitude_m * std::complex<double>(p.stiffness_N_per_m, w * p.damping_N_s_per_m) /
                                 std::complex<double>(p.stiffness_N_per_m - (p.mass_kg + m_p) * w * w, w * p.damping_N_s_per_m);
  return std::abs(Z);
}

TEST(StepRule, ReferenceSpeedIsTheSlowestValidatedCell) {
  // The rule's reference is the drive impact speed of flat, U = 0.5r, 15 Hz, the slowest-impact
  // cell of the driven study (where 1e-6 s was validated): 2 w |Z| = 3.53 m/s.
  const Scene s = rule_scene(0.5, 15.0);
  const double v = 2 * 2 * std::numbers::pi * 15.0 * rigid_cavity_amplitude(s);
  EXPECT_NEAR(drive_impact_speed(s), v, 1e-12 * v);
  EXPECT_NEAR(v, 3.53, 0.005);
  EXPECT_LE(ValidatedProtocol::impact_rule_reference_speed_m_per_s, v);
  EXPECT_GT(ValidatedProtocol::impact_rule_reference_speed_m_per_s, 0.99 * v);
  // There, and at every faster drive, the rule keeps time.dt exactly.
  for (double U_r : {0.5, 0.75, 1.0, 2.0}) EXPECT_EQ(nominal_dt(rule_scene(U_r, 15.0)), 1e-6) << U_r;
}

TEST(StepRule, StretchIsTheRatioOfHertzContactTimes) {
  for (double f : {10.0, 12.5, 20.0}) {
    for (double U_r : {0.2, 0.5, 1.0}) {
      const Scene s = rule_scene(U_r, f);
      const double v = drive_impact_speed(s);
      // t_c(v_ref) / t_c(v) from the contact time itself, not from the exponent
      const double ratio = contact_time(s, v) / contact_time(s, ValidatedProtocol::impact_rule_reference_speed_m_per_s);
      const double expect = 1e-6 * std::clamp(ratio, 1.0, ValidatedProtocol::impact_rule_max_stretch);
      EXPECT_NEAR(nominal_dt(s), expect, 1e-12 * expect) << "U = " << U_r << "r, f = " << f;
    }
  }
  // flat, U = 0.5r, 10 Hz (A_G/g = 1.16): 2 w |Z| = 0.36 m/s, but the bed lands at 0.063 m/s
  // (eq. 7a): stretch 2.2, capped at 2
  EXPECT_NEAR(drive_impact_speed(rule_scene(0.5, 10.0)), 0.063, 0.001);
  EXPECT_EQ(nominal_dt(rule_scene(0.5, 10.0)), 2e-6);
}

// The landing of a completely inelastic body on a floor z = sin(p) with g = 1/G, computed here
// apart from the engine: the free flight from take-off (sin p0 = 1/G) scanned on a grid of
// 2e-6 rad, from 1e-3 rad after take-off (closer, the gap, ~s^3, is below round-off), to the
// first grid point below the floor.
double scanned_landing_speed(double G) {
  const double g = 1.0 / G, p0 = std::asin(g), z0 = std::sin(p0), v0 = std::cos(p0);
  for (long k = 500;; ++k) {
    const double s = 2e-6 * k;
    if (z0 + v0 * s - 0.5 * g * s * s < std::sin(p0 + s)) return std::abs(v0 - g * s - std::cos(p0 + s));
  }
}

TEST(StepRule, BarelyLiftedBedLandsAsACompletelyInelasticBody) {
  for (double G : {1.02, 1.16, 1.5, 2.0, 2.2, 3.0, 3.5})
    EXPECT_NEAR(inelastic_bed_landing_speed(G), scanned_landing_speed(G), 1e-5) << "G = " << G;
  // no take-off below G = 1; the landing softens continuously to nothing as G -> 1
  EXPECT_EQ(inelastic_bed_landing_speed(0.5), 0.0);
  EXPECT_EQ(inelastic_bed_landing_speed(1.0), 0.0);
  EXPECT_LT(inelastic_bed_landing_speed(1.0001), 1e-3);
  double last = 0;
  for (double G = 1.01; G < 2.2; G += 0.01) {
    const double v = inelastic_bed_landing_speed(G);
    EXPECT_GT(v, last) << G;
    last = v;
  }
  EXPECT_EQ(inelastic_bed_landing_speed(5.0), 2.0);
  // the rule uses the rising branch only: 2 w Z is reached at G = 2.12 and exceeded up to the
  // branch's end, so the factor is continuous there
  EXPECT_LT(inelastic_bed_landing_speed(2.11), 2.0);
  for (double G = 2.12; G <= kBedLandingBranchEnd; G += 0.01) EXPECT_GE(inelastic_bed_landing_speed(G), 2.0) << G;
  EXPECT_LT(inelastic_bed_landing_speed(3.3), 2.0);  // falling again beyond (not used)
}

TEST(StepRule, LandingFactorOnlyActsWhereTheBedBarelyTakesOff) {
  // The rule's cells of the chaos map other than 10 Hz, U = 0.5r are lifted beyond G ~ 2.1:
  // eq. (7) as it was, factor exactly 1.
  for (const auto& [U_r, f] : std::vector<std::pair<double, double>>{{1.0, 10.0}, {1.5, 10.0}, {0.5, 12.5}, {0.5, 15.0}, {0.5, 17.5}, {0.5, 20.0}, {0.1, 15.0}})
    EXPECT_EQ(bed_landing_factor(rule_scene(U_r, f)), 1.0) << U_r << "r, " << f << " Hz";
  EXPECT_NEAR(bed_landing_factor(rule_scene(0.5, 10.0)), 0.175, 0.002);  // G = 1.153
  EXPECT_EQ(bed_landing_factor(rule_scene(0.1, 10.0)), 0.0);  // G = 0.23: at rest
  // above the resonance the empty cavity moves more than the rigid device: its acceleration is
  // the one taken (the larger)
  Scene above = rule_scene(0.2, 20.0);
  const double w = 2 * std::numbers::pi * 20.0;
  const double K = above.primary.stiffness_N_per_m, C = above.primary.damping_N_s_per_m, M = above.primary.mass_kg;
  const double empty_gain = std::abs(std::complex<double>(K, w * C) / std::complex<double>(K - M * w * w, w * C));
  ASSERT_GT(empty_gain, rigid_cavity_amplitude(above) / above.drive.amplitude_m);
  const double G = w * w * above.drive.amplitude_m * empty_gain / above.gravity_m_per_s2;
  ASSERT_LT(G, kBedLandingBranchEnd);
  EXPECT_NEAR(bed_landing_factor(above), 0.5 * inelastic_bed_landing_speed(G), 1e-12);
  const double G_rigid = w * w * rigid_cavity_amplitude(above) / above.gravity_m_per_s2;
  EXPECT_GT(bed_landing_factor(above), 0.5 * inelastic_bed_landing_speed(G_rigid) + 0.05);
}

TEST(StepRule, SlowerDrivesNeverGetShorterStepsAndTheStretchIsCapped) {
  double last = 0;
  for (double U_r = 2.0; U_r > 0.005; U_r *= 0.8) {
    const double dt = nominal_dt(rule_scene(U_r, 10.0));
    EXPECT_GE(dt, last) << U_r;
    EXPECT_LE(dt, ValidatedProtocol::impact_rule_max_stretch * 1e-6);
    last = dt;
  }
  EXPECT_EQ(last, ValidatedProtocol::impact_rule_max_stretch * 1e-6);  // a resting bed
  Scene rest = rule_scene(0.0, 10.0);
  EXPECT_EQ(nominal_dt(rest), ValidatedProtocol::impact_rule_max_stretch * 1e-6);
  // the rule scales the user's step: half of time.dt, half the step
  Scene half = rule_scene(0.5, 10.0);
  half.time.dt_s = 5e-7;
  EXPECT_NEAR(nominal_dt(half), 0.5 * nominal_dt(rule_scene(0.5, 10.0)), 1e-20);
}

TEST(StepRule, PrescribedDriveMovesTheCavityByU) {
  Scene s = rule_scene(2.0, 10.0);
  s.drive.mode = DriveMode::prescribed;
  EXPECT_DOUBLE_EQ(drive_impact_speed(s), 2 * 2 * std::numbers::pi * 10.0 * s.drive.amplitude_m);
}

TEST(StepRule, FixedIsTimeDtAndLeavesTheResolvedSceneAsItWas) {
  Scene s = rule_scene(0.5, 10.0);
  s.time.step_rule = StepRule::fixed;
  EXPECT_EQ(nominal_dt(s), s.time.dt_s);
  // Scenes without the rule are written without the key: their run ids, settle keys and
  // checkpoint hashes are those of the sweeps stored before it existed.
  EXPECT_EQ(scene_to_toml(s).find("step_rule"), std::string::npos);
}

TEST(StepRule, ResolvedSceneCarriesTheRuleAndItsStepAndRoundTrips) {
  const Scene s = parse_scene_toml("[drive]\nfrequency = 10\namplitude_r = 0.5\n[time]\nstep_rule = \"impact\"\n");
  EXPECT_EQ(s.time.step_rule, StepRule::impact);
  const std::string text = scene_to_toml(s);
  EXPECT_NE(text.find("step_rule = 'impact'"), std::string::npos) << text;
  EXPECT_NE(text.find("# the step rule's dt (before time.align_dt_to_period): 1.9999999999999999e-06"), std::string::npos) << text;
  const Scene b = parse_scene_toml("preset = \"flat\"\n" + text.substr(text.find('\n') + 1));
  EXPECT_EQ(scene_to_toml(b), text);
  // the step is part of the text the run id is taken of
  Scene c = s;
  c.drive.amplitude_m *= 1.01;
  EXPECT_NE(scene_to_toml(c).find("# the step rule's dt"), std::string::npos);
  EXPECT_NE(scene_to_toml(c), text);
}

TEST(StepRule, BadInputAndTheStretchedStepAreChecked) {
  test::expect_scene_error("[time]\nstep_rule = \"auto\"\n", "time.step_rule", "fixed, impact");
  // 5e-6 s is below the stability bound at 10 Hz, U = 0.1r (8.5e-6 s); doubled by the rule it is not.
  const std::string slow = "[drive]\nfrequency = 10\namplitude_r = 0.1\n[time]\ndt = 5e-6\n";
  EXPECT_NO_THROW(parse_scene_toml(slow));
  try {
    parse_scene_toml(slow + "step_rule = \"impact\"\n");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "time.dt");
    EXPECT_NE(std::string(e.what()).find("stretched to 1e-05 s by time.step_rule = \"impact\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("stability bound"), std::string::npos) << e.what();
  }
}

// The rule study (tests/bench/study/rule/) validated the stretch on the fast step; the same step
// set by hand is outside what the driven study validated and says so.
TEST(StepRule, TheStretchedFastStepIsWithinTheValidatedProtocol) {
  Scene rule = rule_scene(0.5, 10.0);
  rule.time.periods = 20;  // 15 measured periods at 10 Hz
  rule.time.transient_periods = 5;
  EXPECT_EQ(outside_validated_protocol(rule), "");
  Scene by_hand = rule;
  by_hand.time.step_rule = StepRule::fixed;
  by_hand.time.dt_s = nominal_dt(rule);
  EXPECT_NE(outside_validated_protocol(by_hand).find("dt 2e-06 s with predicted velocities"), std::string::npos) << outside_validated_protocol(by_hand);
  Scene coarse = rule;
  coarse.time.dt_s = 2e-6;  // a stretched step on top of an unvalidated one
  EXPECT_NE(outside_validated_protocol(coarse).find("dt 2e-06 s"), std::string::npos) << outside_validated_protocol(coarse);
}

// time.align_dt_to_period snaps the fast step by at most half a step per period: at 13 Hz the
// study's 1e-6 s becomes 1.0000013e-6 s, which is still the validated step (the note said "dt
// 1e-06 s (validated: <= 1e-06 s)"); a step 1 % coarser is not.
TEST(StepRule, TheSnappedFastStepIsTheValidatedStep) {
  Scene s = preset_scene("flat");
  s.drive.frequency_Hz = 13.0;
  s.time.periods = 40;
  s.time.transient_periods = 5;
  ASSERT_GT(effective_dt(s), s.time.dt_s) << "13 Hz must snap the step up for this test";
  EXPECT_EQ(outside_validated_protocol(s), "");
  Scene coarse = s;
  coarse.time.dt_s = 1.01e-6;
  EXPECT_NE(outside_validated_protocol(coarse).find("dt 1.01e-06 s"), std::string::npos) << outside_validated_protocol(coarse);
}

// A run takes the rule's step (aligned to the period): provenance and step count say so. The
// empty cavity keeps it cheap (the rule then sees M alone); its identity F = M z'' (MODEL.md §6)
// gives m = 0 at any step.
TEST(StepRule, RunTakesTheStretchedStep) {
  Scene s = rule_scene(0.5, 10.0);
  s.particles.count = 0;
  s.time.duration_s = 0.3;
  s.time.transient_s = 0.1;
  validate_scene(s);
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  EXPECT_EQ(r.provenance.dt_s, effective_dt(s));
  EXPECT_NEAR(r.provenance.dt_s, nominal_dt(s), 1e-4 * nominal_dt(s));  // aligned to whole steps per period
  EXPECT_GT(r.provenance.dt_s, 1.5e-6);
  EXPECT_EQ(r.provenance.steps, std::llround(0.3 / r.provenance.dt_s));
  EXPECT_NEAR(r.fundamentals.apparent_mass_kg, 0.0, 1e-10);
}

}  // namespace
}  // namespace gds
