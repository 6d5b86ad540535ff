// The coupled spring-mass + grains system (MODEL.md §1, §5, §6) against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "engine/system/placement.hpp"
#include "engine/run/recorder.hpp"
#include "engine/run/run.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

constexpr double kPi = std::numbers::pi;

double wrap(double a) { return std::remainder(a, 2 * kPi); }

// The flat cavity without grains, C = 100 N s/m, at dt 1e-5 s.
Scene empty_cavity() {
  Scene s = preset_scene("flat");
  s.particles.count = 0;
  s.primary.damping_N_s_per_m = 100.0;
  s.time.dt_s = 1e-5;
  return s;
}

// Empty cavity: eq. (1) is a driven linear oscillator with steady state
// Z / U = (K + jwC) / (K - M w^2 + jwC); and F = M z'' + M g exactly, so m = 0 and eta = 0.
// C is raised to 100 N s/m so the transient (time constant 2M/C = 0.05 s) has died out after 1 s.
void empty_cavity_check(VelocityEstimate ve, double amplitude_tol, double phase_tol) {
  Scene s = empty_cavity();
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

// Grains that never lift off (A_G = 0.3 g, well below g) move rigidly with the cavity, so the
// device is the rigid mass M + m_p on K and C: Z/U = (K + jwC)/(K - (M + m_p) w^2 + jwC),
// A_G = w^2 |Z|, phi_G = arg Z + pi; the apparent mass equals the grain mass (m/m_p = 1) and
// nothing is dissipated (eta = 0). These hold to a fraction of a per cent, not only to the 17 %
// of a rounded A_G/g: the bed's own compliance enters as (f / f_bed)^2 with f_bed ~ kHz for the
// Hertz contacts of a resting grain (~1e-6 here), the integration error as (w dt)^2 ~ 1e-9; what
// is left is the start transient (the run starts on the rigid steady state, but the bed's static
// compression differs from the settled one) ringing at f0 = 15 Hz, whose leak into the 5 Hz
// fundamental over 2 periods is ~1e-5 (measured 1e-5 on A_G, 2e-6 on eta). Tolerances: 1e-4 on
// A_G and on phi_G; m/m_p = (A_F/A_G - M)/m_p amplifies an error of A_F/A_G by (M + m_p)/m_p = 66,
// so 3e-3 there; eta 1e-4.
TEST(NoLiftOff, GrainsMoveRigidlyApparentMassIsTheirMass) {
  Scene s = preset_scene("flat");
  s.particles.count = 40;
  s.drive.frequency_Hz = 5.0;  // far below resonance: |Z/U| ~ 1.1
  const double w = 2 * kPi * 5.0;
  const double M = 2.37, K = 21500, C = 7.6, g = 9.8;  // MODEL.md §1
  const double m_p = 40 * 8030.0 * 4.0 / 3.0 * kPi * std::pow(0.003, 3);  // MODEL.md §3
  s.drive.amplitude_m = 0.3 * g / (w * w) * (K - M * w * w) / K;
  s.time.dt_s = 1e-6;  // second-order velocity estimate (the fast protocol's dt)
  s.time.duration_s = 0.8;
  s.time.transient_s = 0.4;
  s.record.signals.clear();
  const RunResult r = run_scene(s);
  ASSERT_EQ(r.status, RunStatus::completed);
  const std::complex<double> Z = s.drive.amplitude_m * std::complex<double>(K, w * C) / std::complex<double>(K - (M + m_p) * w * w, w * C);
  const double A_G = w * w * std::abs(Z);
  EXPECT_EQ(r.fundamentals.periods, 2);
  EXPECT_LT(A_G, 0.31 * g) << "the grains must stay on the floor";
  EXPECT_NEAR(r.fundamentals.A_G / A_G, 1.0, 1e-4) << "A_G/g = " << r.fundamentals.A_G_over_g << " vs rigid " << A_G / g;
  EXPECT_NEAR(wrap(r.fundamentals.phi_G - kPi - std::arg(Z)), 0.0, 1e-4);
  EXPECT_NEAR(r.fundamentals.mass_ratio, 1.0, 3e-3);
  EXPECT_NEAR(r.fundamentals.eta, 0.0, 1e-4);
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
    const double static_overlap = std::pow(m.mass_kg * (s.gravity_m_per_s2 + Gamma * s.gravity_m_per_s2) / m.contact.k_wall, 2.0 / 3.0);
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

// The packing both energy-balance tests start from (the scene of relative_residual, settled).
SettledState energy_balance_packing() {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.settle.dt_s = 2e-7;
  return settle(s, false);
}

TEST(EnergyBalance, ResidualSmallAndSecondOrderWithPredictedVelocities) {
  const SettledState st = energy_balance_packing();
  const double e1 = relative_residual(VelocityEstimate::predicted, 4e-7, st);
  const double e2 = relative_residual(VelocityEstimate::predicted, 2e-7, st);
  const double e3 = relative_residual(VelocityEstimate::predicted, 1e-7, st);
  RecordProperty("residual_predicted", std::to_string(e1) + " " + std::to_string(e2) + " " + std::to_string(e3));
  EXPECT_LT(e1, 1e-2);
  EXPECT_GT(std::log2(e1 / e3) / 2, 1.6) << e1 << " " << e2 << " " << e3;
}

TEST(EnergyBalance, ResidualFirstOrderWithHalfStepVelocities) {
  const SettledState st = energy_balance_packing();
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
  Scene s = empty_cavity();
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

namespace gds {
namespace {

// A driven run step by step as run_scene does it (settle, start the drive, System + Recorder),
// keeping the §6 energy account at the start and the end of the Recorder's measurement window
// (whole periods after the transient) and the device energy at every period boundary.
struct DrivenWindow {
  Fundamentals f;
  double W = 0, D = 0, dE = 0, dE_grains = 0;  // work of F, dissipation, change of E_device and of its grain part
  double E_min = 1e300, E_max = -1e300;        // device energy at the period boundaries of the window
  double W_first = 0, W_second = 0, D_first = 0, D_second = 0;  // the two halves of the window
  long long periods = 0;
};

DrivenWindow drive_window(const Scene& s) {
  const SettledState st = settle(s, false);
  EXPECT_TRUE(st.failure.empty()) << st.failure;
  System sys(s);
  sys.set_motion(s.drive.mode == DriveMode::spring_mass ? CavityMotion::spring_mass : CavityMotion::prescribed);
  sys.cavity() = sys.initial_cavity();
  sys.set_clock(0.0, 0);
  load_settled(sys, st);
  sys.refresh();
  sys.reset_energy_account();
  Recorder rec(s, sys);
  rec.after_step(sys);
  const long long spp = steps_per_period(s), start = rec.measure_start_step(), end = rec.measure_end_step();
  const long long mid = start + (end - start) / spp / 2 * spp;
  const double M = s.primary.mass_kg, g = s.gravity_m_per_s2;
  auto E_grains = [&] { return sys.device_energy() - 0.5 * M * sys.cavity().zdot * sys.cavity().zdot - M * g * sys.cavity().z; };
  DrivenWindow out;
  double W0 = 0, D0 = 0, E0 = 0, Eg0 = 0, Wm = 0, Dm = 0;
  while (sys.step_index() < end) {
    sys.step(true);
    rec.after_step(sys);
    const long long k = sys.step_index();
    if (k % spp != 0 || k < start) continue;
    const auto& e = sys.energy();
    const double E = sys.device_energy();
    out.E_min = std::min(out.E_min, E);
    out.E_max = std::max(out.E_max, E);
    if (k == start) { W0 = e.work_F; D0 = e.dissipated; E0 = E; Eg0 = E_grains(); }
    if (k == mid) { Wm = e.work_F; Dm = e.dissipated; }
    if (k == end) {
      out.W = e.work_F - W0;
      out.D = e.dissipated - D0;
      out.dE = E - E0;
      out.dE_grains = E_grains() - Eg0;
      out.W_first = Wm - W0;
      out.D_first = Dm - D0;
      out.W_second = e.work_F - Wm;
      out.D_second = e.dissipated - Dm;
    }
  }
  out.f = rec.fundamentals();
  out.periods = (end - start) / spp;
  return out;
}

// §6, steady state: over whole periods the work of F on the device equals the energy dissipated
// in the contacts. W (Int F z' dt, from the cavity force: F = M z'' + M g - F_part in shaker
// mode) and D (Int D dt, from the contact law's dissipation) are computed by different parts of
// the engine. The full balance W = dE + D + residual holds at every instant (residual: the
// integration error, < 1 % of D here, measured 0.3 %); in steady state dE over the window is
// bounded by the spread of the device energy at the period boundaries (the cavity is at the same
// place and speed at each of them: only the grains' energy fluctuates). So
//     |W - D| <= (E_max - E_min) + |residual|,
// and in a window of 15 periods that bound is a few per cent of D: the identity is checked to it.
// Shaker mode (z = Z cos wt, Gamma = Z w^2 / g = 3 at 15 Hz, 60 grains) reaches the steady state
// within a few periods; the spring-mass device's free oscillation decays only as exp(-C t / 2M),
// over seconds (its dissipation identity is checked through eta below).
TEST(DrivenBed, SteadyStateWorkOfFPerPeriodEqualsContactDissipation) {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.drive.mode = DriveMode::prescribed;
  s.drive.amplitude_m = 3 * 9.8 / std::pow(2 * kPi * 15.0, 2);
  s.time.dt_s = 1e-6;
  s.time.transient_periods = 3;
  s.time.periods = 18;
  s.settle.kinetic_energy_per_grain_J = 1e-6;  // the drive throws the grains up anyway
  s.record.signals.clear();
  const DrivenWindow w = drive_window(s);
  ASSERT_EQ(w.periods, 15);
  const double residual = w.W - w.dE - w.D, spread = w.E_max - w.E_min;
  RecordProperty("W_over_D", std::to_string(w.W / w.D));
  RecordProperty("residual_over_D", std::to_string(residual / w.D));
  RecordProperty("spread_over_D", std::to_string(spread / w.D));
  EXPECT_GT(w.D, 0.0);
  EXPECT_LT(std::abs(residual), 1e-2 * w.D) << "the §6 balance closes to the integration error";
  EXPECT_LT(spread, 0.05 * w.D) << "steady state: the energy at the period boundaries stays in a narrow band";
  EXPECT_LE(std::abs(w.W - w.D), spread + std::abs(residual)) << "W = " << w.W << " D = " << w.D;
  EXPECT_NEAR(w.W / w.D, 1.0, 0.06) << "work of F per period = dissipation per period";
  // the same per period in each half of the window (stationarity); each half has its own spread
  EXPECT_NEAR(w.W_first / w.D_first, 1.0, 0.12);
  EXPECT_NEAR(w.W_second / w.D_second, 1.0, 0.12);
}

// A driven bed dissipates: eta > 0 (§5, a preset at U = 0.75r, 15 Hz, spring-mass mode; 120
// grains instead of 250 to stay short: eta is ~0.05 for both). And eta is the dissipation: over
// whole periods the fundamentals of eq. (3)-(4), F = A_F cos(wt + phi_F) and z' = (A_G/w)
// sin(wt + phi_G), do the work W1 = n pi A_F A_G sin(phi_G - phi_F) / w^2 = -n pi A_F A_G sin(phi) / w^2
// (phi = phi_G + pi - phi_F, eta = tan phi). Of the full balance W = dE + D + residual, the
// change of the primary mass's own energy and the harmonics drop out of W1 (M z'' is in
// quadrature with z'; F's harmonics meet the much smaller harmonics of z'), so
//     W1 = D + dE_grains + residual (+ harmonics),
// i.e. the loss angle from the dissipation, sin(phi) = -(D + dE_grains + residual) w^2 / (n pi A_F A_G),
// gives eta. The measured window starts after 3 periods and is not in steady state (the primary
// mass is still ringing down), which the relation does not need. Tolerance on W1/D: 1.5 x
// (|dE_grains| + |residual|)/D (the budget named above; measured ~2.5 %), + 1 % for the harmonics.
TEST(DrivenBed, LossFactorIsPositiveAndIsTheDissipationPerCycle) {
  Scene s = preset_scene("flat");
  s.particles.count = 120;
  s.drive.amplitude_m = 0.75 * 0.003;
  s.drive.frequency_Hz = 15.0;
  s.time.dt_s = 1e-6;
  s.time.transient_periods = 3;
  s.time.periods = 7;
  s.settle.kinetic_energy_per_grain_J = 1e-6;
  s.record.signals.clear();
  const DrivenWindow w = drive_window(s);
  ASSERT_EQ(w.periods, 4);
  const double om = 2 * kPi * 15.0, n = static_cast<double>(w.periods);
  const double phi = w.f.phi_G + kPi - w.f.phi_F;
  const double W1 = -n * kPi * w.f.A_F * w.f.A_G * std::sin(phi) / (om * om);
  const double residual = w.W - w.dE - w.D;
  const double eta_D = std::tan(std::asin(w.D * om * om / (n * kPi * w.f.A_F * w.f.A_G)));
  RecordProperty("eta", std::to_string(w.f.eta));
  RecordProperty("eta_from_dissipation", std::to_string(eta_D));
  RecordProperty("W1_over_D", std::to_string(W1 / w.D));
  RecordProperty("budget_over_D", std::to_string((std::abs(w.dE_grains) + std::abs(residual)) / w.D));
  RecordProperty("residual_over_D", std::to_string(residual / w.D));
  EXPECT_GT(w.f.A_G_over_g, 1.0) << "a driven bed: the grains leave the floor";
  EXPECT_GT(w.f.eta, 0.02) << "eta > 0: the bed dissipates (about 0.05 at U = 0.75r)";
  EXPECT_GT(w.D, 0.0);
  // the budget may not hide a wrong D: the §6 balance must close to the integration error
  // (residual measured 1 % of D at dt = 1e-6 s, impacts at ~5 m/s last ~15 steps)
  EXPECT_LT(std::abs(residual), 0.02 * w.D) << "residual " << residual << " J, D " << w.D << " J";
  const double tol = 1.5 * (std::abs(w.dE_grains) + std::abs(residual)) / w.D + 0.01;
  EXPECT_NEAR(W1 / w.D, 1.0, tol) << "W1 = " << W1 << " D = " << w.D << " dE_grains = " << w.dE_grains << " residual = " << residual;
  EXPECT_NEAR(eta_D / w.f.eta, 1.0, tol) << "eta from the dissipation " << eta_D << " vs eta from the phases " << w.f.eta;
}

}  // namespace
}  // namespace gds
