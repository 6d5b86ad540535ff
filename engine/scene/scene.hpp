#pragma once
// The resolved scene: every parameter of one run, in SI units, with all defaults filled in.
// MODEL.md is the specification; section numbers below refer to it. A Scene is plain data:
// parsing lives in scene_toml.cpp, the paper's presets in scene_presets.cpp, the rules that a
// valid scene obeys in scene_validate.cpp.
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

namespace gds {

// §1: the primary mass on its spring and dashpot.
struct PrimaryConfig {
  double mass_kg = 2.37;               // M (enclosure and obstacles included)
  double stiffness_N_per_m = 21500.0;  // K
  double damping_N_s_per_m = 7.6;      // C
};

enum class DriveMode {
  spring_mass,  // eq. (1): the platform moves u = U cos(wt), the mass responds
  prescribed    // shaker mode: the cavity moves z = Z cos(wt); no spring-mass is integrated
};

struct DriveConfig {
  DriveMode mode = DriveMode::spring_mass;
  double amplitude_m = 0.75 * 0.003;  // U (spring_mass) or Z (prescribed)
  double frequency_Hz = 15.0;         // f, w = 2 pi f
};

// §2: the square box in the cavity frame (x, y centred, floor at z = 0).
struct BoxConfig {
  double side_m = 12.25 * 0.003;
  double height_m = 36.5 * 0.003;  // floor-to-ceiling, before any ceiling raise for the cone
};

enum class ConeOrientation { apex_up, funnel };

struct ConeConfig {
  bool enabled = false;
  double height_m = 12.25 * 0.003;
  double diameter_m = 12.25 * 0.003;  // base (apex_up) or mouth (funnel) diameter
  ConeOrientation orientation = ConeOrientation::apex_up;
  // Raise the ceiling by (solid volume of the cone)/(floor area) so that the free volume equals
  // the box's without the cone (§2.2: 36.5r -> 39.707r for the preset).
  bool raise_ceiling = true;
};

struct Obstacle {
  std::array<double, 3> centre_m{};  // cavity frame
  double radius_m = 0.25 * 0.003;
};

enum class ObstacleLayout { none, layered, list };

struct ObstacleConfig {
  ObstacleLayout layout = ObstacleLayout::none;
  // layered (§2.3): `layers` layers at z_k = k H / (layers + 1), two obstacles per layer near
  // opposite corners on one diagonal, the diagonal alternating from layer to layer.
  int layers = 4;
  double radius_m = 0.25 * 0.003;
  double corner_offset_m = 2.0 * 0.003;  // centre distance from each of the two nearest side walls
  std::vector<Obstacle> list;            // layout = list: the explicit obstacles
};

// §3: the grains (monodisperse spheres) and their material.
struct ParticleConfig {
  int count = 250;
  double radius_m = 0.003;
  double density_kg_per_m3 = 8030.0;
  double youngs_modulus_Pa = 2.03e11;
  double poisson_ratio = 0.28;
};

// Walls, cone and obstacles are steel like the grains unless said otherwise (§2).
struct WallMaterialConfig {
  double youngs_modulus_Pa = 2.03e11;
  double poisson_ratio = 0.28;
};

// §3: the contact law's coefficients (same for every contact pair; engine/contact/contact_law.hpp derives
// the law's parameters from them).
struct ContactConfig {
  double gamma_n = 3.660e3;  // kg s^-1 m^-1/2, normal damping
  double gamma_t = 1.098e4;  // kg s^-1 m^-1/2, shear damping
  double mu = 0.3;           // dynamic friction
  // s >= 1 of MODEL.md §3.1, eq. (9): every k_n / s, gamma_n and gamma_t / s^(3/5); binary impacts
  // keep e(v) and their impulses, contacts last s^(2/5) longer (eq. 12), so the step may grow (13)
  double softening = 1.0;
};

enum class VelocityEstimate {
  half_step,  // §4 as the paper: dissipative forces use the half-step velocities (first order)
  predicted   // v(t+dt) ~ v(t+dt/2) + dt/2 a(t): second order for the dissipative forces
};

// How the step is chosen (issue 14). `impact`: time.dt is the step for impacts as fast as those
// of the cells the fast protocol was validated in, and it is stretched by the ratio of Hertz
// contact times where the drive's impacts are slower, eq. (7) of MODEL.md (nominal_dt).
enum class StepRule {
  fixed,  // dt = time.dt
  impact  // dt = time.dt x min(2, max(1, (v_ref / v_drive)^(1/5))), eq. (7)
};

enum class StartState {
  rigid_steady_state,  // z, z' (and the grains) on the steady state of the rigid device, M + m_p
  rest                 // the mass at static equilibrium, at rest, when the drive starts
};

// Time protocol defaults. "fast" (the default) is the one chosen from the run-time/error study
// (tests/bench/study/README.md): dt = 1e-6 s with the second-order velocity estimate keeps eta
// and m/m_p within 1 % or the seed scatter of the paper's dt, at 1/12 of its cost; 1.2 s driven
// after a 0.2 s transient (15 periods measured). "paper" is the published protocol: dt = 8.75e-8 s,
// half-step velocities, 8.75 s (1e8 steps), 1 s transient.
struct TimeConfig {
  std::string protocol = "fast";
  double dt_s = 1.0e-6;
  StepRule step_rule = StepRule::fixed;
  double duration_s = 1.2;    // driven time after settling (transient included)
  double transient_s = 0.2;   // discarded before the fundamentals are measured
  // Counted in drive periods instead (0: use the seconds above): one plan can then sweep the
  // frequency at a fixed number of measured periods, as a chaos verdict needs (~200).
  int periods = 0;            // driven periods, transient included
  int transient_periods = 0;  // discarded periods
  // Snap dt so that a drive period is a whole number of steps: the stroboscopic samples fall
  // exactly on drive phase 0 and eq. (3)-(4) integrate over exactly whole periods.
  bool align_dt_to_period = true;
  VelocityEstimate velocity_estimate = VelocityEstimate::predicted;
  // Spring-mass mode: starting on the rigid device's steady state removes most of the start
  // transient (the free oscillation at f0 decays only as exp(-C t / 2M), 0.6 s for the paper).
  StartState start = StartState::rigid_steady_state;
};

struct SettleConfig {
  // Settling is not measured, only its end state (a packing at rest) is used: it runs with its
  // own step, by default (0) the Hertz contact time at 1 m/s over 20, capped by the run's
  // stability bound; the static packing does not depend on the step.
  double dt_s = 0;
  // Normal damping used while settling (0: contact.gamma_n). Settling needs some dissipation to
  // come to rest; a scene without damping (the stress test's elastic grains) settles with this.
  double gamma_n = 0;
  double max_time_s = 3.0;                   // settling gives up (and fails the run) after this
  double kinetic_energy_per_grain_J = 1e-8;  // "at rest": mean KE per grain below this (rms speed ~5 mm/s)
};

struct NeighborConfig {
  // outer Verlet skin; rebuild when a grain may have crossed it (MODEL.md eq. 8). 0.6r, for the default fast step:
  // up to 4 % faster than 0.3r in fluidised beds, the same in dense ones; at the paper's step 0.3r
  // is 4 % faster (tests/bench/study/README.md). Changes no result.
  double skin_m = 0.6 * 0.003;
  double inner_skin_m = 0.03 * 0.003;  // widest near-list skin (<= skin); the run narrows it for slow grains (System::step)
};

// Signals the recorder can store (§5 and issue 2); the fundamentals need none of them.
enum class Signal : int {
  F, Gamma, z, zdot, u, F_part, floor, ceiling, grain_top, grain_bottom, grain_com_z,
  kinetic_energy, dissipated_energy, energy_residual, count_
};
inline constexpr int kSignalCount = static_cast<int>(Signal::count_);

// Grain frames (record.particles*): VTK files of the grains and the cavity beside the run file,
// for ParaView and `gdsweep plot movie`. Output only: no result changes, and the keys are not part
// of the run id (scene_identity_text), only of the checkpoint's scene hash.
enum class ParticleFrames {
  off,    // none (the default)
  steps,  // a frame every `every_steps` driven steps
  phase   // `per_period` frames per drive period, at drive phases phase + 2 pi j / per_period
};

struct ParticleFramesConfig {
  ParticleFrames mode = ParticleFrames::off;
  int every_steps = 1000;
  int per_period = 1;
  double phase_rad = 0;  // drive phase w t mod 2 pi of the first frame of each period, [0, 2 pi)
  double start_s = 0;    // no frame before this driven time (e.g. the transient)
};

struct RecordConfig {
  std::vector<Signal> signals;   // empty: no time series stored, only fundamentals and strobe
  double sample_rate_Hz = 2000.0;
  bool strobe = true;            // (z, z') once per period at drive phase 0
  bool record_transient = true;  // signals also during the transient
  // Keep the §6 energy account every step (contact dissipation and the work of F): needed for
  // the energy signals, the residual in the results and the energy-growth check.
  bool energy_balance = true;
  ParticleFramesConfig particles;  // grain frames for ParaView (engine/output/particle_frames.hpp); off by default
};

// stop.when: "end" (default) runs the whole measurement window; "answer" stops the run once the
// chaos verdict and eta, m/m_p are known (engine/MODEL.md §5.1, analysis/README.md "Runs that stop
// when the answer is known"): the engine asks RunOptions::answer at period boundaries.
enum class StopWhen { end, answer };

// stop.when = "answer" (engine/MODEL.md §5.1): the verdict's minimum section points for an exactly
// periodic section and for every other verdict (analysis VerdictOptions min_periods_periodic and
// min_periods; asserted equal in analysis/answer.cpp). With the stop on, the twins start no earlier
// than kAnswerExactPeriods measured periods (a section that is exactly periodic by then needs none)
// and end by the period at which the section first holds kAnswerPeriods points (p0 + 99: n measured
// periods give n + 1 points): start_k = p0 + 32 + round(k (67 - L) / max(P - 1, 1)).
inline constexpr int kAnswerExactPeriods = 32;
inline constexpr int kAnswerPeriods = 100;

struct StopConfig {
  // Early stop: end the measurement once eta and m/m_p have changed by less than `tolerance`
  // (relative, for m/m_p; absolute for eta) over the last `window_periods`, after `min_periods`.
  bool early_stop = false;
  double tolerance = 0.01;
  int min_periods = 20;
  int window_periods = 10;
  // stop.when = "answer": the half-widths the 90 % block-bootstrap intervals of eta and m/m_p must
  // be below (the run-time/error study's 2 SE of a 15-period seed mean: tests/bench/study/README.md).
  StopWhen when = StopWhen::end;
  double eta_tolerance = 0.002;
  double mass_ratio_tolerance = 0.02;
};

struct ChecksConfig {
  double max_overlap_fraction = 0.1;   // overlap above this fraction of r means blow-up
  int check_interval_steps = 1000;     // how often grains are checked for escape and NaN
};

// Twin runs for the chaos verdict (issue 12): after the transient, copies of the system started
// from the main run's state at `pairs` periods spread over the measurement window, each with the
// primary mass's velocity kicked by epsilon times the rms of z' over the period before, followed
// for `periods` periods beside the main run (engine/twins/twins.hpp). 0 pairs: off, no cost.
enum class TwinStop { fixed, settled };

struct TwinsConfig {
  int pairs = 0;
  int periods = 16;  // twins of a growing separation saturate within ~6-10 periods (issue 12 runs)
  double epsilon = 0.05;  // relative perturbation (of the ladder's first rung)
  // A ladder of kicks (issue 32): `ladder` rungs of `pairs` twins each, rung j kicked by
  // epsilon / ladder_ratio^j, so that one verdict sees kicks above the grain-scale floor decay
  // (or grow) and kicks below it; 1: one epsilon for every twin.
  int ladder = 1;
  double ladder_ratio = 4.0;
  // How long a twin is followed (issue 32): fixed, `periods` periods; settled, until its rung's
  // first pair has a flat plateau (engine/twins/twins.hpp), at least min_periods and at most `periods`.
  TwinStop stop = TwinStop::fixed;
  int min_periods = 12;  // the analysis's shortest usable twin (analysis/twins.hpp TwinOptions)
  int total_pairs() const { return pairs * ladder; }
  // Pair i's rung is i % ladder (rungs interleaved, each spread over the measurement window).
  double pair_epsilon(int i) const { return epsilon / std::pow(ladder_ratio, i % ladder); }
};

struct Scene {
  std::string name = "flat";   // preset it started from, or the user's label
  PrimaryConfig primary;
  DriveConfig drive;
  double gravity_m_per_s2 = 9.8;
  BoxConfig box;
  ConeConfig cone;
  ObstacleConfig obstacles;
  ParticleConfig particles;
  WallMaterialConfig walls;
  ContactConfig contact;
  TimeConfig time;
  SettleConfig settle;
  NeighborConfig neighbor;
  RecordConfig record;
  StopConfig stop;
  ChecksConfig checks;
  TwinsConfig twins;
  std::uint64_t seed = 1;
};

// One grain's mass (§3), 4/3 pi r^3 rho.
inline double grain_mass_kg(const Scene& s) {
  return s.particles.density_kg_per_m3 * 4.0 / 3.0 * std::numbers::pi * std::pow(s.particles.radius_m, 3);
}

// The driven time and the transient in seconds, from time.periods / time.transient_periods when
// those are set (> 0), else from time.duration / time.transient.
inline double driven_time_s(const Scene& s) {
  return s.time.periods > 0 ? s.time.periods / s.drive.frequency_Hz : s.time.duration_s;
}
inline double transient_time_s(const Scene& s) {
  return s.time.transient_periods > 0 ? s.time.transient_periods / s.drive.frequency_Hz : s.time.transient_s;
}

// The measured periods p0..p1 (drive period indices, t = k T): p0 is the first period boundary at
// or after the transient, p1 the last boundary within the driven time; the fundamentals integrate
// over (p0 T, p1 T] and the stroboscopic samples of p0..p1 are flagged `measured`.
inline long long first_measured_period(const Scene& s) {
  return static_cast<long long>(std::ceil(transient_time_s(s) / (1.0 / s.drive.frequency_Hz) - 1e-9));
}
inline long long last_measured_period(const Scene& s) {
  return static_cast<long long>(std::floor(driven_time_s(s) / (1.0 / s.drive.frequency_Hz) + 1e-9));
}

// Sets dt, duration, transient and velocity estimate of a protocol ("fast" or "paper"); throws
// InputError for another name.
void apply_time_protocol(TimeConfig& t, const std::string& protocol);

const char* signal_name(Signal s);
const char* signal_unit(Signal s);
bool signal_from_name(const std::string& name, Signal& out);

// Presets reproducing MODEL.md §2-3 exactly. Throws InputError for an unknown name.
Scene preset_scene(const std::string& name);
std::vector<std::string> preset_names();

}  // namespace gds
