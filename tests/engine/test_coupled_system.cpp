// The coupled spring-mass + grains system (MODEL.md §1, §5, §6) against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "engine/placement.hpp"
#include "engine/run.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

constexpr double kPi = std::numbers::pi;

double wrap(double a) { return std::remainder(a, 2 * kPi); }

// Empty cavity: eq. (1) is a driven linear oscillator with steady state
// Z / U = (K + jwC) / (K - M w^2 + jwC); and F = M z'' + M g exactly, so m = 0 and eta = 0.
// C is raised to 100 N s/m so the transient (time constant 2M/C = 0.05 s) has died out after 1 s.
void empty_cavity_check(VelocityEstimate ve, double amplitude_tol, double phase_tol) {
  Scene s = preset_scene("flat");
  s.particles.count = 0;
  s.primary.damping_N_s_per_m = 100.0;
  s.time.dt_s = 1e-5;
  s.time.duration_s = 2.0;
  s.time.transient_s = 1.0;
  s.time.velocity_estimate = ve;
  s.record.signals.clear();
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  const auto& p = s.primary;
  const double w = 2 * kPi * s.drive.frequency_Hz;
  const std::complex<double> Z = s.drive.amplitude_m * std::complex<double>(p.stiffness_N_per_m, w * p.damping_N_s_per_m) /
                                 std::complex<double>(p.stiffness_N_per_m - p.mass_kg * w * w, w * p.damping_N_s_per_m);
  const auto& f = r.fundamentals;
  EXPECT_EQ(f.periods, 15);
  // z'' = -w^2 z: A_G = w^2 |Z| and phi_G = arg Z + pi
  EXPECT_NEAR(f.A_G / (w * w) / std::abs(Z), 1.0, amplitude_tol);
  EXPECT_NEAR(wrap(f.phi_G - kPi - std::arg(Z)), 0.0, phase_tol);
  EXPECT_NEAR(f.apparent_mass_kg, 0.0, 1e-12);  // round-off of M (2.37 kg)
  EXPECT_NEAR(f.eta, 0.0, 1e-12);
}

TEST(EmptyCavity, SteadyStateMatchesDrivenOscillatorPredictedVelocities) {
  // second order: errors ~ (w dt)^2 ~ 1e-6
  empty_cavity_check(VelocityEstimate::predicted, 1e-5, 1e-5);
}

TEST(EmptyCavity, SteadyStateMatchesDrivenOscillatorHalfStepVelocities) {
  // the paper's half-step dashpot velocity lags by dt/2: a first-order phase error ~ (C/M) dt / 2
  // relative to the damping term, i.e. ~1e-4 here
  empty_cavity_check(VelocityEstimate::half_step, 1e-3, 1e-3);
}

// Grains that never lift off (A_G = 0.3 g, well below g) move rigidly with the cavity:
// the apparent mass equals the grain mass (m/m_p -> 1) and nothing is dissipated (eta -> 0).
TEST(NoLiftOff, GrainsMoveRigidlyApparentMassIsTheirMass) {
  Scene s = preset_scene("flat");
  s.particles.count = 40;
  s.drive.frequency_Hz = 5.0;  // far below resonance: |Z/U| ~ 1.1
  const double w = 2 * kPi * 5.0;
  const auto& p = s.primary;
  s.drive.amplitude_m = 0.3 * 9.8 / (w * w) * (p.stiffness_N_per_m - p.mass_kg * w * w) / p.stiffness_N_per_m;
  s.time.dt_s = 5e-7;
  s.time.duration_s = 1.2;
  s.time.transient_s = 0.4;
  s.record.signals.clear();
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  EXPECT_NEAR(r.fundamentals.A_G_over_g, 0.3, 0.05);
  EXPECT_NEAR(r.fundamentals.mass_ratio, 1.0, 0.01);
  EXPECT_NEAR(r.fundamentals.eta, 0.0, 0.01);
}

// A single, completely inelastic grain on a floor moving as z = Z cos(wt) leaves the floor when
// the floor's downward acceleration reaches g: cos(w t) = 1/Gamma, Gamma = Z w^2 / g (the
// issue's sin(wt) = 1/Gamma for a floor z = Z sin(wt)). Starting at the bottom (wt = pi) the
// first lift-off is at wt = 2 pi - arccos(1/Gamma).
TEST(LiftOff, SingleInelasticGrainLeavesAtTheClassicalPhase) {
  for (double Gamma : {1.5, 2.0, 4.0}) {
    Scene s = preset_scene("flat");
    s.particles.count = 1;
    s.contact.gamma_n = 3e4;  // heavily damped: the grain sticks after landing
    s.drive.mode = DriveMode::prescribed;
    const double w = 2 * kPi * s.drive.frequency_Hz;
    s.drive.amplitude_m = Gamma * s.gravity_m_per_s2 / (w * w);
    s.time.dt_s = 5e-8;
    s.time.align_dt_to_period = false;
    System sys(s);
    sys.set_motion(CavityMotion::prescribed);
    sys.set_clock(kPi / w, 0);
    const double r = s.particles.radius_m;
    const Material& m = sys.material();
    const double static_overlap = std::pow(m.mass_kg * (s.gravity_m_per_s2 + Gamma * s.gravity_m_per_s2) / m.k_wall, 2.0 / 3.0);
    sys.cavity() = {-s.drive.amplitude_m, 0, 0};
    sys.grains().x.row(0) << 0.0, 0.0, -s.drive.amplitude_m + r - static_overlap;
    sys.refresh();
    double lift_phase = -1;
    for (long long k = 0; k < 10000000 && lift_phase < 0; ++k) {
      sys.step(false);
      if (sys.time() * w > 1.2 * kPi && sys.forces().F_part == 0.0) lift_phase = sys.time() * w;
    }
    EXPECT_NEAR(lift_phase, 2 * kPi - std::acos(1 / Gamma), 0.01) << "Gamma = " << Gamma;
  }
}

// §6 energy balance: Int F z' dt = dE_device + E_dissipated. The residual of the discrete
// account is the integration error; with the second-order (predicted) velocity estimate it
// shrinks as dt^2, with the paper's half-step velocities as dt.
double relative_residual(VelocityEstimate ve, double dt, const SettledState& st) {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.drive.amplitude_m = 0.5 * 0.003;
  s.time.dt_s = dt;
  s.time.duration_s = 0.08;
  s.time.transient_s = 0.0;
  s.time.velocity_estimate = ve;
  s.settle.dt_s = 2e-7;
  s.record.signals.clear();
  RunOptions o;
  o.settled = st;
  const RunResult r = run_scene(s, o);
  EXPECT_EQ(r.status, RunStatus::completed);
  EXPECT_GT(r.energy.dissipated_J, 1e-4);
  return std::abs(r.energy.residual_J) / r.energy.dissipated_J;
}

TEST(EnergyBalance, ResidualSmallAndSecondOrderWithPredictedVelocities) {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.settle.dt_s = 2e-7;
  const SettledState st = settle(s, false);
  const double e1 = relative_residual(VelocityEstimate::predicted, 4e-7, st);
  const double e2 = relative_residual(VelocityEstimate::predicted, 2e-7, st);
  const double e3 = relative_residual(VelocityEstimate::predicted, 1e-7, st);
  RecordProperty("residual_predicted", std::to_string(e1) + " " + std::to_string(e2) + " " + std::to_string(e3));
  EXPECT_LT(e1, 1e-2);
  EXPECT_GT(std::log2(e1 / e3) / 2, 1.6) << e1 << " " << e2 << " " << e3;
}

TEST(EnergyBalance, ResidualFirstOrderWithHalfStepVelocities) {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.settle.dt_s = 2e-7;
  const SettledState st = settle(s, false);
  const double e1 = relative_residual(VelocityEstimate::half_step, 4e-7, st);
  const double e3 = relative_residual(VelocityEstimate::half_step, 1e-7, st);
  RecordProperty("residual_half_step", std::to_string(e1) + " " + std::to_string(e3));
  const double order = std::log2(e1 / e3) / 2;
  EXPECT_GT(order, 0.7) << e1 << " " << e3;
  EXPECT_LT(order, 1.4) << e1 << " " << e3;
}

}  // namespace
}  // namespace gds

namespace gds {
namespace {

// Early stop (StopConfig): once eta and m/m_p move less than the tolerance over the window, the
// measurement ends and the result says so; the fundamentals then equal those of a full run to
// within the tolerance. Empty cavity with C = 100 N s/m: steady after ~0.2 s.
TEST(EarlyStop, EndsOnceConvergedAndSaysSo) {
  Scene s = preset_scene("flat");
  s.particles.count = 0;
  s.primary.damping_N_s_per_m = 100.0;
  s.time.dt_s = 1e-5;
  s.time.duration_s = 4.0;
  s.time.transient_s = 0.5;
  s.record.signals.clear();
  const RunResult full = run_scene(s);
  ASSERT_EQ(full.status, RunStatus::completed);
  s.stop.early_stop = true;
  s.stop.tolerance = 1e-3;
  s.stop.min_periods = 5;
  s.stop.window_periods = 3;
  const RunResult early = run_scene(s);
  EXPECT_EQ(early.status, RunStatus::converged_early);
  EXPECT_LT(early.provenance.steps, full.provenance.steps / 2);
  EXPECT_GE(early.fundamentals.periods, 5);
  EXPECT_NEAR(early.fundamentals.A_G / full.fundamentals.A_G, 1.0, 1e-3);
}

}  // namespace
}  // namespace gds
