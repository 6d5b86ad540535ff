// The rules a runnable scene obeys (beyond the per-key rules of the parser): geometry that
// holds together, grains that fit, a time step below the stability bound the scene implies.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/contact/contact_law.hpp"
#include "engine/surfaces/geometry.hpp"
#include "engine/common/input_error.hpp"
#include "engine/common/number_text.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/surfaces/surfaces.hpp"

namespace gds {

namespace {

std::string fmt(double v) { return significant_text(v, 6); }

// |Z / U| of a body of mass m on the spring and damper, driven through them: eq. (1) with
// F_part = (m - M) z'', |K + jwC| / |K - m w^2 + jwC|; 1 for a prescribed drive (Z = U).
double spring_gain(const Scene& s, double m) {
  if (s.drive.mode != DriveMode::spring_mass) return 1.0;
  const double w = 2.0 * std::numbers::pi * s.drive.frequency_Hz;
  const double K = s.primary.stiffness_N_per_m, C = s.primary.damping_N_s_per_m;
  return std::hypot(K, C * w) / std::hypot(K - m * w * w, C * w);
}

}  // namespace

double reference_impact_speed(const Scene& s) {
  const double w = 2.0 * std::numbers::pi * s.drive.frequency_Hz;
  const double H = build_geometry(s).ceiling_m;
  const double cavity_amplitude = s.drive.amplitude_m * spring_gain(s, s.primary.mass_kg);  // the empty cavity's
  return std::sqrt(2.0 * s.gravity_m_per_s2 * H) + 2.0 * w * cavity_amplitude;
}

double rigid_device_gain(const Scene& s) { return spring_gain(s, s.primary.mass_kg + s.particles.count * grain_mass_kg(s)); }

double inelastic_bed_landing_speed(double G) {
  if (!(G > 1.0)) return 0.0;  // the bed never leaves the floor
  if (G >= 4.0) return 2.0;    // beyond the first doubling (3.72); the bound of eq. (7) holds
  // Floor z = sin(p) (units Z, w = 1, g = 1/G); take-off where the floor's downward acceleration
  // reaches g, sin(p0) = 1/G; free flight until the gap closes. Just after take-off the gap grows
  // as cos(p0) s^3 / 6, so march out of it and bisect the landing.
  const double g = 1.0 / G, p0 = std::asin(g), z0 = std::sin(p0), v0 = std::cos(p0);
  auto gap = [&](double p) {
    const double s = p - p0;
    return z0 + v0 * s - 0.5 * g * s * s - std::sin(p);
  };
  constexpr double h = 1e-3;
  double a = p0 + h, b = a;
  while (gap(b) > 0) {
    a = b;
    b += h;
  }
  for (int k = 0; k < 60; ++k) {
    const double m = 0.5 * (a + b);
    (gap(m) > 0 ? a : b) = m;
  }
  return std::abs(v0 - g * (b - p0) - std::cos(b));
}

double bed_landing_factor(const Scene& s) {
  const double w = 2.0 * std::numbers::pi * s.drive.frequency_Hz;
  // the cavity's amplitude lies between the grains moving with it and the grains decoupled from
  // it (the empty cavity's): the larger of the two, so as not to underrate the acceleration
  const double gain = std::max(rigid_device_gain(s), spring_gain(s, s.primary.mass_kg));
  const double G = w * w * s.drive.amplitude_m * gain / s.gravity_m_per_s2;
  // only on the landing speed's rising branch: it reaches 2 at G = 2.12 and stays above up to 2.2;
  // beyond, it falls again towards the period doubling at 3.72, a softer landing this rule does
  // not count on
  return G < kBedLandingBranchEnd ? std::min(1.0, 0.5 * inelastic_bed_landing_speed(G)) : 1.0;
}

double drive_impact_speed(const Scene& s) {
  const double w = 2.0 * std::numbers::pi * s.drive.frequency_Hz;
  return 2.0 * w * s.drive.amplitude_m * rigid_device_gain(s) * bed_landing_factor(s);
}

double nominal_dt(const Scene& s) {
  if (s.time.step_rule == StepRule::fixed) return s.time.dt_s;
  // eq. (7): keep the impacts resolved by as many steps as at the validated reference speed, never
  // below time.dt and at most the validated stretch.
  const double stretch = contact_time_stretch(ValidatedProtocol::impact_rule_reference_speed_m_per_s, drive_impact_speed(s));
  return s.time.dt_s * std::clamp(stretch, 1.0, ValidatedProtocol::impact_rule_max_stretch);
}

// Twin runs (engine/twins/twins.hpp): a perturbed copy of the spring-mass system compared with the
// main run at period boundaries, which must be step boundaries, all inside the measurement.
void validate_twins(const Scene& s) {
  if (s.twins.pairs <= 0) return;
  const std::string pairs = std::to_string(s.twins.pairs);
  constexpr int kMaxTwinPairs = 1000;
  if (s.twins.ladder > kMaxTwinPairs)
    throw InputError("twins.ladder", std::to_string(s.twins.ladder), "at most " + std::to_string(kMaxTwinPairs) + " rungs");
  if (static_cast<long long>(s.twins.pairs) * s.twins.ladder > kMaxTwinPairs)
    throw InputError("twins.pairs", pairs, "twins.pairs x twins.ladder = " + std::to_string(static_cast<long long>(s.twins.pairs) * s.twins.ladder) +
                                               ": at most " + std::to_string(kMaxTwinPairs) + " twin pairs (each costs as much per step as the main run)");
  if (s.twins.stop == TwinStop::settled && (s.twins.min_periods < 8 || s.twins.min_periods > s.twins.periods))
    throw InputError("twins.min_periods", std::to_string(s.twins.min_periods),
                     "with twins.stop = \"settled\" must lie in 8..twins.periods = " + std::to_string(s.twins.periods) +
                         " (the plateau test compares two quarters of the periods followed; twins.periods is the cap)");
  if (s.twins.ladder > 1 && !(s.twins.ladder_ratio > 1.0))
    throw InputError("twins.ladder_ratio", fmt(s.twins.ladder_ratio), "must be > 1 (rung j is kicked by epsilon / ladder_ratio^j)");
  constexpr long long kMaxTwinRows = 10000000;  // pairs x (periods + 1) values of dz and of dz', held in memory
  if (static_cast<long long>(s.twins.total_pairs()) * (static_cast<long long>(s.twins.periods) + 1) > kMaxTwinRows)
    throw InputError("twins.periods", std::to_string(s.twins.periods), "twins.pairs x twins.ladder x (twins.periods + 1) must not exceed " + std::to_string(kMaxTwinRows) + " recorded separations");
  if (s.stop.when == StopWhen::answer && s.twins.stop != TwinStop::fixed)
    throw InputError("twins.stop", "\"settled\"", "cannot be combined with stop.when = \"answer\" (the answer stop decides the run's length from the verdict; its twins are followed twins.periods periods)");
  if (s.stop.when == StopWhen::answer && s.twins.periods > kAnswerPeriods - 1 - kAnswerExactPeriods)
    throw InputError("twins.periods", std::to_string(s.twins.periods),
                     "with stop.when = \"answer\" must be at most " + std::to_string(kAnswerPeriods - 1 - kAnswerExactPeriods) +
                         ": the twins start after " + std::to_string(kAnswerExactPeriods) + " measured periods and end by the period at which the section first holds " +
                         std::to_string(kAnswerPeriods) + " points (the verdict's minimum)");
  if (s.drive.mode != DriveMode::spring_mass)
    throw InputError("twins.pairs", pairs, "twin runs need drive.mode = \"spring_mass\" (the twin's perturbation is a kick of the primary mass's velocity z'); the scene has drive.mode = \"prescribed\"");
  if (!s.time.align_dt_to_period)
    throw InputError("twins.pairs", pairs, "twin runs need time.align_dt_to_period = true (twin and main run are compared at period boundaries, which must fall on step boundaries)");
  const long long p0 = first_measured_period(s), p1 = last_measured_period(s);
  if (p0 < 1)
    throw InputError("twins.pairs", pairs, "twin runs need at least one whole drive period before the measurement window (the perturbation is scaled by the rms of z' over the period before a twin starts): set time.transient to at least T = " + fmt(1.0 / s.drive.frequency_Hz) + " s or time.transient_periods >= 1");
  if (p1 - p0 < s.twins.periods)
    throw InputError("twins.periods", std::to_string(s.twins.periods),
                     "each twin is followed for twins.periods periods inside the measurement window (periods " + std::to_string(p0) + ".." + std::to_string(p1) +
                         ", " + std::to_string(p1 - p0) + " periods after the first): needs twins.periods <= " + std::to_string(p1 - p0) + ", or a longer run");
}

// stop.when = "answer": the verdict needs kAnswerPeriods measured periods; the early stop of
// stop.early_stop is another rule for the same thing.
static void validate_answer_stop(const Scene& s) {
  if (s.stop.when != StopWhen::answer) return;
  if (s.stop.early_stop)
    throw InputError("stop.early_stop", "true", "cannot be combined with stop.when = \"answer\" (two rules for when the run ends): set one");
  const long long measured = last_measured_period(s) - first_measured_period(s);
  if (measured < kAnswerPeriods)
    throw InputError("stop.when", "\"answer\"", "needs at least " + std::to_string(kAnswerPeriods) + " measured periods (the chaos verdict's minimum); the scene measures " +
                                                   std::to_string(measured) + ": set time.periods or time.duration longer");
  if (!s.record.strobe) throw InputError("stop.when", "\"answer\"", "needs record.strobe = true (the verdict reads the stroboscopic section)");
}

// record.particles*: what the frame schedule (engine/output/particle_frames.hpp) needs.
static void validate_particle_frames(const Scene& s) {
  const auto& p = s.record.particles;
  if (p.mode == ParticleFrames::off) return;
  if (!(p.phase_rad < 2.0 * std::numbers::pi))
    throw InputError("record.particles_phase", fmt(p.phase_rad), "must lie in [0, 2 pi) rad (the drive phase w t mod 2 pi)");
  if (p.start_s >= driven_time_s(s))
    throw InputError("record.particles_start", fmt(p.start_s), "must be before the end of the driven time (" + fmt(driven_time_s(s)) + " s): no frame would be written");
  if (p.mode == ParticleFrames::phase) {
    // two frames of one period on one step would be the same frame twice
    const double steps_per_T = 1.0 / (s.drive.frequency_Hz * nominal_dt(s));
    if (p.per_period > steps_per_T + 1e-9)
      throw InputError("record.particles_per_period", std::to_string(p.per_period),
                       "must not exceed the steps per drive period (" + fmt(std::floor(steps_per_T + 1e-9)) + ")");
  }
}

void validate_scene(const Scene& s) {
  const double r = s.particles.radius_m;
  // Before the geometry is built: obstacles.layers = 2000000000 would allocate 4e9 obstacles (and
  // check them pairwise); no cavity holds more than a few hundred.
  constexpr std::size_t kMaxObstacles = 1000;
  if (s.obstacles.layout == ObstacleLayout::layered && static_cast<std::size_t>(s.obstacles.layers) > kMaxObstacles / 2)
    throw InputError("obstacles.layers", std::to_string(s.obstacles.layers), "at most " + std::to_string(kMaxObstacles / 2) + " layers (" + std::to_string(kMaxObstacles) + " obstacles)");
  if (s.obstacles.layout == ObstacleLayout::list && s.obstacles.list.size() > kMaxObstacles)
    throw InputError("obstacles.positions", std::to_string(s.obstacles.list.size()) + " obstacles", "at most " + std::to_string(kMaxObstacles) + " obstacles");
  const CavityGeometry geo = build_geometry(s);
  const double H = geo.ceiling_m;
  if (s.box.side_m < 2.0 * r) throw InputError("box.side", fmt(s.box.side_m), "must be at least one grain diameter (" + fmt(2 * r) + " m)");
  if (s.box.height_m < 2.0 * r) throw InputError("box.height", fmt(s.box.height_m), "must be at least one grain diameter (" + fmt(2 * r) + " m)");
  if (s.drive.mode == DriveMode::spring_mass && !(s.primary.stiffness_N_per_m > 0))
    throw InputError("primary.stiffness", fmt(s.primary.stiffness_N_per_m), "must be > 0 in spring_mass mode");

  if (s.cone.enabled) {
    if (s.cone.diameter_m > s.box.side_m * (1 + 1e-12))
      throw InputError("cone.diameter", fmt(s.cone.diameter_m), "must not exceed the box side " + fmt(s.box.side_m) + " m (the base is inscribed in the floor)");
    if (s.cone.height_m > H - 2.0 * r)
      throw InputError("cone.height", fmt(s.cone.height_m), "the cone must leave at least one grain diameter below the ceiling at " + fmt(H) + " m");
  }

  for (std::size_t i = 0; i < geo.obstacles.size(); ++i) {
    const auto& o = geo.obstacles[i];
    const std::string key = s.obstacles.layout == ObstacleLayout::list ? "obstacles.positions[" + std::to_string(i) + "]" : "obstacles (layered, obstacle " + std::to_string(i) + ")";
    const std::string shown = "[" + fmt(o.centre_m[0]) + ", " + fmt(o.centre_m[1]) + ", " + fmt(o.centre_m[2]) + "]";
    const double R = o.radius_m;
    const auto& c = o.centre_m;
    const auto planes = box_planes(geo);
    if (std::any_of(planes.begin(), planes.end(), [&](const PlaneSurface& pl) { return pl.overlap(c[0], c[1], c[2], R) > 0; }))
      throw InputError(key, shown, "the obstacle (radius " + fmt(R) + " m) must lie inside the cavity without touching its walls");
    for (std::size_t j = 0; j < i; ++j)
      if (SphereSurface{geo.obstacles[j]}.overlap(c[0], c[1], c[2], R) > 0) throw InputError(key, shown, "overlaps obstacle " + std::to_string(j));
    Eigen::Vector3d n;
    if (geo.has_cone && ConeSurface{geo.cone}.overlap(c[0], c[1], c[2], R, n) > 0) throw InputError(key, shown, "overlaps the cone");
  }

  // Grains must fit: their volume at most 50 % of the free volume (random loose packing is
  // about 55-60 %; placement needs room).
  const double grain_volume = s.particles.count * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  if (grain_volume > 0.5 * geo.free_volume_m3())
    throw InputError("particles.count", std::to_string(s.particles.count),
                     "the grains take " + fmt(100 * grain_volume / geo.free_volume_m3()) + " % of the free volume; at most 50 % fit");

  const double T = 1.0 / s.drive.frequency_Hz;
  const double duration = driven_time_s(s), transient = transient_time_s(s);
  const char* duration_key = s.time.periods > 0 ? "time.periods" : "time.duration";
  const std::string duration_shown = s.time.periods > 0 ? std::to_string(s.time.periods) : fmt(duration);
  if (transient >= duration)
    throw InputError(s.time.transient_periods > 0 ? "time.transient_periods" : "time.transient",
                     s.time.transient_periods > 0 ? std::to_string(s.time.transient_periods) : fmt(transient),
                     s.time.periods > 0 ? "must be shorter than the driven time (time.periods = " + duration_shown + ", " + fmt(duration) + " s)"
                                        : "must be shorter than time.duration = " + duration_shown + " s");
  if (std::floor(duration / T + 1e-9) - std::ceil(transient / T - 1e-9) < 1)
    throw InputError(duration_key, duration_shown, "leaves no whole drive period (T = " + fmt(T) + " s) after the transient");
  // The step checked is the one the run takes: time.dt, or what time.step_rule makes of it.
  const double dt = nominal_dt(s);
  const std::string dt_shown = s.time.step_rule == StepRule::fixed ? fmt(dt) : fmt(s.time.dt_s) + " (stretched to " + fmt(dt) + " s by time.step_rule = \"impact\")";
  // (a frequency near 0 with time.periods, or a huge duration: the fuzzer's f = 1.5e-299 Hz)
  if (!(duration / dt <= 1e12))
    throw InputError(duration_key, duration_shown, "gives " + fmt(duration / dt) + " steps of " + fmt(dt) +
                     " s; at most 1e12 steps (the paper's run is 1e8)");
  if (dt > 0.05 * T)
    throw InputError("time.dt", dt_shown, "must be below T/20 = " + fmt(0.05 * T) + " s (drive period resolution)");
  if (s.particles.count > 0) {
    const double bound = stability_dt_bound(s, reference_impact_speed(s));
    if (dt > bound)
      throw InputError("time.dt", dt_shown, "exceeds the stability bound " + fmt(bound) +
                       " s of the stiffest Hertz contact at the scene's largest impact speed " + fmt(reference_impact_speed(s)) + " m/s");
  }
  if (s.neighbor.inner_skin_m > s.neighbor.skin_m)
    throw InputError("neighbor.inner_skin", fmt(s.neighbor.inner_skin_m), "must not exceed neighbor.skin = " + fmt(s.neighbor.skin_m) + " m");
  if (s.neighbor.skin_m > 4.0 * r) throw InputError("neighbor.skin", fmt(s.neighbor.skin_m), "must be at most 4 grain radii");
  if (s.record.sample_rate_Hz * dt > 1.0 + 1e-9)
    throw InputError("record.sample_rate", fmt(s.record.sample_rate_Hz), "must not exceed 1/dt = " + fmt(1.0 / dt) + " Hz");
  validate_particle_frames(s);
  validate_answer_stop(s);
  validate_twins(s);
}

}  // namespace gds
