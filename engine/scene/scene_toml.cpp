#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"

namespace gds {

namespace {

std::string format_double(double v);  // the text of a double in the resolved scene (below)

// ---- the schema: every key a scene file may hold --------------------------------------------

enum class Kind { number, length, integer, boolean, text };
enum class Rule { none, positive, nonnegative, ratio_poisson, fraction, at_least_one };

struct Key {
  const char* section;  // "" for top-level keys
  const char* name;
  Kind kind;
  const char* unit;
  Rule rule;
  std::function<double&(Scene&)> num;          // number / length
  std::function<long long(const Scene&)> get_int;
  std::function<void(Scene&, long long)> set_int;
  std::function<bool&(Scene&)> flag;           // boolean
  std::function<std::string(const Scene&)> get_text;
  std::function<void(Scene&, const std::string&, const std::string&)> set_text;  // (scene, value, key) may throw
  // A key that changes no result, only the speed (the neighbour lists' reach: which pairs a list
  // holds beyond the touching ones changes no force, NeighborList.*, SkinsChangeNoResult). The
  // identity text (scene_identity_text: run ids, plan base hashes, settle keys) writes it at this
  // value instead of its own; NaN for every other key.
  double identity_value = std::numeric_limits<double>::quiet_NaN();
  // Written only when this holds (empty: always). For keys added after sweeps were stored: left
  // out at their defaults, so the text of every scene that does not use them, and with it its run
  // id, settle key and checkpoint hash, stays what it was before the key existed.
  std::function<bool(const Scene&)> written = nullptr;
  // Lines written right after the key: what belongs beside it in the resolved text (a value with
  // a layout of its own, a resolved quantity as a comment). Empty: none.
  std::function<std::string(const Scene&)> followed_by = nullptr;
  // A key that changes only what is written beside the run file (record.particles*): left out of
  // the identity text, so that a sweep's run ids, settle keys and base hash do not depend on it;
  // kept in scene_to_toml and so in the checkpoint's scene hash (a resumed run continues the
  // frame series it started, never one of other settings).
  bool output_only = false;
  // Its run-file entry (scene_entries' `recorded`) only when it is written: a key added after
  // stores existed leaves the run files, and so the store digests, of scenes without it unchanged.
  bool recorded_only_when_written = false;
};

// neighbor.skin and neighbor.inner_skin in the identity text: the defaults with which every
// sweep stored before they were marked (0.3 and 0.03 radii of the 3 mm grain), so that those
// sweeps keep their run ids and resume under any skin.
Key performance_only(Key k, double identity_value) {
  k.identity_value = identity_value;
  return k;
}
Key written_when(Key k, std::function<bool(const Scene&)> when) {
  k.written = std::move(when);
  return k;
}
Key recorded_when_written(Key k) {
  k.recorded_only_when_written = true;
  return k;
}
Key followed_by(Key k, std::function<std::string(const Scene&)> lines) {
  k.followed_by = std::move(lines);
  return k;
}

// record.particles*: all of them written when the frames are on (the defaults keep the text, run
// ids and checkpoint hashes of every scene from before they existed), none in the identity text.
bool particles_set(const Scene& s) { return s.record.particles.mode != ParticleFrames::off; }
Key particle_key(Key k) {
  k.written = particles_set;
  k.output_only = true;
  return k;
}

// [twins] as a whole: written when any of its keys differs from its default (off).
bool twins_set(const Scene& s) {
  const TwinsConfig off;
  return !(s.twins.pairs == off.pairs && s.twins.periods == off.periods && s.twins.epsilon == off.epsilon && s.twins.ladder == off.ladder &&
           s.twins.ladder_ratio == off.ladder_ratio && s.twins.stop == off.stop && s.twins.min_periods == off.min_periods);
}
// The ladder's keys only when it has more than one rung: a one-rung scene keeps the resolved text,
// and so the run ids, it had before the ladder existed.
bool twin_ladder_set(const Scene& s) { return twins_set(s) && s.twins.ladder != TwinsConfig{}.ladder; }
// The same for the settled stop: a scene with fixed-length twins keeps its text and run ids.
bool twin_stop_set(const Scene& s) { return twins_set(s) && s.twins.stop != TwinsConfig{}.stop; }

// stop.when = "answer" and its tolerances: written only when the stop is on.
bool answer_stop_set(const Scene& s) { return s.stop.when != StopWhen::end; }

Key num(const char* sec, const char* name, const char* unit, Rule rule, std::function<double&(Scene&)> f, bool length = false) {
  Key k{sec, name, length ? Kind::length : Kind::number, unit, rule, std::move(f), {}, {}, {}, {}, {}};
  return k;
}
Key len(const char* sec, const char* name, Rule rule, std::function<double&(Scene&)> f) { return num(sec, name, "m", rule, std::move(f), true); }
Key integer(const char* sec, const char* name, Rule rule, std::function<long long(const Scene&)> g, std::function<void(Scene&, long long)> s) {
  Key k{sec, name, Kind::integer, "1", rule, {}, std::move(g), std::move(s), {}, {}, {}};
  return k;
}
Key flag(const char* sec, const char* name, std::function<bool&(Scene&)> f) {
  Key k{sec, name, Kind::boolean, "", Rule::none, {}, {}, {}, std::move(f), {}, {}};
  return k;
}
Key text(const char* sec, const char* name, std::function<std::string(const Scene&)> g,
         std::function<void(Scene&, const std::string&, const std::string&)> s) {
  Key k{sec, name, Kind::text, "", Rule::none, {}, {}, {}, {}, std::move(g), std::move(s)};
  return k;
}

template <typename E>
struct EnumName { E value; const char* name; };

template <typename E, std::size_t N>
E enum_from(const EnumName<E> (&names)[N], const std::string& v, const std::string& key) {
  std::string valid;
  for (const auto& n : names) {
    if (v == n.name) return n.value;
    valid += (valid.empty() ? "" : ", ") + std::string(n.name);
  }
  throw InputError(key, "\"" + v + "\"", "must be one of: " + valid);
}
template <typename E, std::size_t N>
std::string enum_to(const EnumName<E> (&names)[N], E v) {
  for (const auto& n : names)
    if (n.value == v) return n.name;
  return "?";
}

constexpr EnumName<DriveMode> kDriveModes[] = {{DriveMode::spring_mass, "spring_mass"}, {DriveMode::prescribed, "prescribed"}};
constexpr EnumName<ConeOrientation> kConeOrient[] = {{ConeOrientation::apex_up, "apex_up"}, {ConeOrientation::funnel, "funnel"}};
constexpr EnumName<ObstacleLayout> kLayouts[] = {{ObstacleLayout::none, "none"}, {ObstacleLayout::layered, "layered"}, {ObstacleLayout::list, "list"}};
constexpr EnumName<StartState> kStart[] = {{StartState::rigid_steady_state, "rigid_steady_state"}, {StartState::rest, "rest"}};
constexpr EnumName<TwinStop> kTwinStop[] = {{TwinStop::fixed, "fixed"}, {TwinStop::settled, "settled"}};
constexpr EnumName<StopWhen> kStopWhen[] = {{StopWhen::end, "end"}, {StopWhen::answer, "answer"}};
constexpr EnumName<StepRule> kStepRule[] = {{StepRule::fixed, "fixed"}, {StepRule::impact, "impact"}};
constexpr EnumName<ParticleFrames> kParticleFrames[] = {{ParticleFrames::off, "off"}, {ParticleFrames::steps, "steps"}, {ParticleFrames::phase, "phase"}};
constexpr EnumName<VelocityEstimate> kVelEst[] = {{VelocityEstimate::half_step, "half_step"}, {VelocityEstimate::predicted, "predicted"}};

const std::vector<Key>& schema() {
  static const std::vector<Key> keys = [] {
    std::vector<Key> k;
    k.push_back(text("", "name", [](const Scene& s) { return s.name; }, [](Scene& s, const std::string& v, const std::string&) { s.name = v; }));
    k.push_back(num("", "gravity", "m s-2", Rule::nonnegative, [](Scene& s) -> double& { return s.gravity_m_per_s2; }));
    k.push_back(integer("", "seed", Rule::nonnegative, [](const Scene& s) { return static_cast<long long>(s.seed); },
                        [](Scene& s, long long v) { s.seed = static_cast<std::uint64_t>(v); }));
    k.push_back(num("primary", "mass", "kg", Rule::positive, [](Scene& s) -> double& { return s.primary.mass_kg; }));
    k.push_back(num("primary", "stiffness", "N m-1", Rule::positive, [](Scene& s) -> double& { return s.primary.stiffness_N_per_m; }));
    k.push_back(num("primary", "damping", "N s m-1", Rule::nonnegative, [](Scene& s) -> double& { return s.primary.damping_N_s_per_m; }));
    k.push_back(text("drive", "mode", [](const Scene& s) { return enum_to(kDriveModes, s.drive.mode); },
                     [](Scene& s, const std::string& v, const std::string& key) { s.drive.mode = enum_from(kDriveModes, v, key); }));
    k.push_back(len("drive", "amplitude", Rule::nonnegative, [](Scene& s) -> double& { return s.drive.amplitude_m; }));
    k.push_back(num("drive", "frequency", "Hz", Rule::positive, [](Scene& s) -> double& { return s.drive.frequency_Hz; }));
    k.push_back(len("box", "side", Rule::positive, [](Scene& s) -> double& { return s.box.side_m; }));
    k.push_back(len("box", "height", Rule::positive, [](Scene& s) -> double& { return s.box.height_m; }));
    k.push_back(flag("cone", "enabled", [](Scene& s) -> bool& { return s.cone.enabled; }));
    k.push_back(len("cone", "height", Rule::positive, [](Scene& s) -> double& { return s.cone.height_m; }));
    k.push_back(len("cone", "diameter", Rule::positive, [](Scene& s) -> double& { return s.cone.diameter_m; }));
    k.push_back(text("cone", "orientation", [](const Scene& s) { return enum_to(kConeOrient, s.cone.orientation); },
                     [](Scene& s, const std::string& v, const std::string& key) { s.cone.orientation = enum_from(kConeOrient, v, key); }));
    k.push_back(flag("cone", "raise_ceiling", [](Scene& s) -> bool& { return s.cone.raise_ceiling; }));
    k.push_back(text("obstacles", "layout", [](const Scene& s) { return enum_to(kLayouts, s.obstacles.layout); },
                     [](Scene& s, const std::string& v, const std::string& key) { s.obstacles.layout = enum_from(kLayouts, v, key); }));
    k.push_back(integer("obstacles", "layers", Rule::at_least_one, [](const Scene& s) { return s.obstacles.layers; },
                        [](Scene& s, long long v) { s.obstacles.layers = static_cast<int>(v); }));
    k.push_back(len("obstacles", "radius", Rule::positive, [](Scene& s) -> double& { return s.obstacles.radius_m; }));
    // the explicit obstacle centres (obstacles.positions, read apart from the table) follow the offset
    k.push_back(followed_by(len("obstacles", "corner_offset", Rule::positive, [](Scene& s) -> double& { return s.obstacles.corner_offset_m; }),
                            [](const Scene& s) {
                              if (s.obstacles.layout != ObstacleLayout::list) return std::string();
                              std::string line = "positions = [";
                              for (std::size_t i = 0; i < s.obstacles.list.size(); ++i) {
                                const auto& c = s.obstacles.list[i].centre_m;
                                line += (i ? ", [" : "[") + format_double(c[0]) + ", " + format_double(c[1]) + ", " + format_double(c[2]) + "]";
                              }
                              return line + "]\n";
                            }));
    k.push_back(integer("particles", "count", Rule::nonnegative, [](const Scene& s) { return s.particles.count; },
                        [](Scene& s, long long v) { s.particles.count = static_cast<int>(v); }));
    k.push_back(num("particles", "radius", "m", Rule::positive, [](Scene& s) -> double& { return s.particles.radius_m; }));
    k.push_back(num("particles", "density", "kg m-3", Rule::positive, [](Scene& s) -> double& { return s.particles.density_kg_per_m3; }));
    k.push_back(num("particles", "youngs_modulus", "Pa", Rule::positive, [](Scene& s) -> double& { return s.particles.youngs_modulus_Pa; }));
    k.push_back(num("particles", "poisson_ratio", "1", Rule::ratio_poisson, [](Scene& s) -> double& { return s.particles.poisson_ratio; }));
    k.push_back(num("walls", "youngs_modulus", "Pa", Rule::positive, [](Scene& s) -> double& { return s.walls.youngs_modulus_Pa; }));
    k.push_back(num("walls", "poisson_ratio", "1", Rule::ratio_poisson, [](Scene& s) -> double& { return s.walls.poisson_ratio; }));
    k.push_back(num("contact", "gamma_n", "kg s-1 m-1/2", Rule::nonnegative, [](Scene& s) -> double& { return s.contact.gamma_n; }));
    k.push_back(num("contact", "gamma_t", "kg s-1 m-1/2", Rule::nonnegative, [](Scene& s) -> double& { return s.contact.gamma_t; }));
    k.push_back(num("contact", "mu", "1", Rule::nonnegative, [](Scene& s) -> double& { return s.contact.mu; }));
    // MODEL.md §3.1 (>= 1: softer only); written when not 1, so every other scene keeps its text and run id
    k.push_back(recorded_when_written(written_when(num("contact", "softening", "1", Rule::at_least_one, [](Scene& s) -> double& { return s.contact.softening; }),
                                                   [](const Scene& s) { return s.contact.softening != 1.0; })));
    k.push_back(text("time", "protocol", [](const Scene& s) { return s.time.protocol; },
                     [](Scene& s, const std::string& v, const std::string&) { apply_time_protocol(s.time, v); }));
    k.push_back(num("time", "dt", "s", Rule::positive, [](Scene& s) -> double& { return s.time.dt_s; }));
    // written when not "fixed", with the step it resolves to (a comment, but part of the text the
    // run id and the checkpoint hash are taken of: a later change of the rule changes them too)
    k.push_back(followed_by(
        written_when(text("time", "step_rule", [](const Scene& s) { return enum_to(kStepRule, s.time.step_rule); },
                          [](Scene& s, const std::string& v, const std::string& key) { s.time.step_rule = enum_from(kStepRule, v, key); }),
                     [](const Scene& s) { return s.time.step_rule != StepRule::fixed; }),
        [](const Scene& s) { return "# the step rule's dt (before time.align_dt_to_period): " + format_double(nominal_dt(s)) + "\n"; }));
    k.push_back(num("time", "duration", "s", Rule::positive, [](Scene& s) -> double& { return s.time.duration_s; }));
    k.push_back(num("time", "transient", "s", Rule::nonnegative, [](Scene& s) -> double& { return s.time.transient_s; }));
    k.push_back(integer("time", "periods", Rule::nonnegative, [](const Scene& s) { return s.time.periods; },
                        [](Scene& s, long long v) { s.time.periods = static_cast<int>(v); }));
    k.push_back(integer("time", "transient_periods", Rule::nonnegative, [](const Scene& s) { return s.time.transient_periods; },
                        [](Scene& s, long long v) { s.time.transient_periods = static_cast<int>(v); }));
    k.push_back(flag("time", "align_dt_to_period", [](Scene& s) -> bool& { return s.time.align_dt_to_period; }));
    k.push_back(text("time", "velocity_estimate", [](const Scene& s) { return enum_to(kVelEst, s.time.velocity_estimate); },
                     [](Scene& s, const std::string& v, const std::string& key) { s.time.velocity_estimate = enum_from(kVelEst, v, key); }));
    k.push_back(text("time", "start", [](const Scene& s) { return enum_to(kStart, s.time.start); },
                     [](Scene& s, const std::string& v, const std::string& key) { s.time.start = enum_from(kStart, v, key); }));
    k.push_back(num("settle", "dt", "s", Rule::nonnegative, [](Scene& s) -> double& { return s.settle.dt_s; }));
    k.push_back(num("settle", "gamma_n", "kg s-1 m-1/2", Rule::nonnegative, [](Scene& s) -> double& { return s.settle.gamma_n; }));
    k.push_back(num("settle", "max_time", "s", Rule::positive, [](Scene& s) -> double& { return s.settle.max_time_s; }));
    k.push_back(num("settle", "kinetic_energy_per_grain", "J", Rule::positive, [](Scene& s) -> double& { return s.settle.kinetic_energy_per_grain_J; }));
    k.push_back(performance_only(len("neighbor", "skin", Rule::positive, [](Scene& s) -> double& { return s.neighbor.skin_m; }), 0.3 * 0.003));
    k.push_back(performance_only(len("neighbor", "inner_skin", Rule::positive, [](Scene& s) -> double& { return s.neighbor.inner_skin_m; }),
                                 0.03 * 0.003));
    // the recorded signals (record.signals, read apart from the table) follow the sample rate
    k.push_back(followed_by(num("record", "sample_rate", "Hz", Rule::positive, [](Scene& s) -> double& { return s.record.sample_rate_Hz; }),
                            [](const Scene& s) {
                              std::string line = "signals = [";
                              for (std::size_t i = 0; i < s.record.signals.size(); ++i)
                                line += std::string(i ? ", " : "") + '"' + signal_name(s.record.signals[i]) + '"';
                              return line + "]\n";
                            }));
    k.push_back(flag("record", "strobe", [](Scene& s) -> bool& { return s.record.strobe; }));
    k.push_back(flag("record", "record_transient", [](Scene& s) -> bool& { return s.record.record_transient; }));
    k.push_back(flag("record", "energy_balance", [](Scene& s) -> bool& { return s.record.energy_balance; }));
    k.push_back(particle_key(text("record", "particles", [](const Scene& s) { return enum_to(kParticleFrames, s.record.particles.mode); },
                                  [](Scene& s, const std::string& v, const std::string& key) {
                                    s.record.particles.mode = enum_from(kParticleFrames, v, key);
                                  })));
    k.push_back(particle_key(integer("record", "particles_every", Rule::at_least_one, [](const Scene& s) { return s.record.particles.every_steps; },
                                     [](Scene& s, long long v) { s.record.particles.every_steps = static_cast<int>(v); })));
    k.push_back(particle_key(integer("record", "particles_per_period", Rule::at_least_one, [](const Scene& s) { return s.record.particles.per_period; },
                                     [](Scene& s, long long v) { s.record.particles.per_period = static_cast<int>(v); })));
    k.push_back(particle_key(num("record", "particles_phase", "rad", Rule::nonnegative, [](Scene& s) -> double& { return s.record.particles.phase_rad; })));
    k.push_back(particle_key(num("record", "particles_start", "s", Rule::nonnegative, [](Scene& s) -> double& { return s.record.particles.start_s; })));
    k.push_back(flag("stop", "early_stop", [](Scene& s) -> bool& { return s.stop.early_stop; }));
    k.push_back(num("stop", "tolerance", "1", Rule::positive, [](Scene& s) -> double& { return s.stop.tolerance; }));
    k.push_back(integer("stop", "min_periods", Rule::at_least_one, [](const Scene& s) { return s.stop.min_periods; },
                        [](Scene& s, long long v) { s.stop.min_periods = static_cast<int>(v); }));
    k.push_back(integer("stop", "window_periods", Rule::at_least_one, [](const Scene& s) { return s.stop.window_periods; },
                        [](Scene& s, long long v) { s.stop.window_periods = static_cast<int>(v); }));
    // stop.when and its tolerances: written (and recorded in run files) only when the stop is on,
    // so every scene without it keeps its text, run id, settle key and checkpoint hash
    k.push_back(recorded_when_written(written_when(text("stop", "when", [](const Scene& s) { return enum_to(kStopWhen, s.stop.when); },
                                                        [](Scene& s, const std::string& v, const std::string& key) { s.stop.when = enum_from(kStopWhen, v, key); }),
                                                   answer_stop_set)));
    k.push_back(recorded_when_written(written_when(num("stop", "eta_tolerance", "1", Rule::positive, [](Scene& s) -> double& { return s.stop.eta_tolerance; }),
                                                   answer_stop_set)));
    k.push_back(recorded_when_written(written_when(num("stop", "mass_ratio_tolerance", "1", Rule::positive,
                                                       [](Scene& s) -> double& { return s.stop.mass_ratio_tolerance; }),
                                                   answer_stop_set)));
    k.push_back(num("checks", "max_overlap_fraction", "1", Rule::fraction, [](Scene& s) -> double& { return s.checks.max_overlap_fraction; }));
    k.push_back(integer("checks", "check_interval_steps", Rule::at_least_one, [](const Scene& s) { return s.checks.check_interval_steps; },
                        [](Scene& s, long long v) { s.checks.check_interval_steps = static_cast<int>(v); }));
    k.push_back(written_when(integer("twins", "pairs", Rule::nonnegative, [](const Scene& s) { return s.twins.pairs; },
                                     [](Scene& s, long long v) { s.twins.pairs = static_cast<int>(v); }),
                             twins_set));
    k.push_back(written_when(integer("twins", "periods", Rule::at_least_one, [](const Scene& s) { return s.twins.periods; },
                                     [](Scene& s, long long v) { s.twins.periods = static_cast<int>(v); }),
                             twins_set));
    k.push_back(written_when(num("twins", "epsilon", "1", Rule::positive, [](Scene& s) -> double& { return s.twins.epsilon; }), twins_set));
    k.push_back(written_when(integer("twins", "ladder", Rule::at_least_one, [](const Scene& s) { return s.twins.ladder; },
                                     [](Scene& s, long long v) { s.twins.ladder = static_cast<int>(v); }),
                             twin_ladder_set));
    k.push_back(written_when(num("twins", "ladder_ratio", "1", Rule::positive, [](Scene& s) -> double& { return s.twins.ladder_ratio; }),
                             twin_ladder_set));
    k.push_back(written_when(text("twins", "stop", [](const Scene& s) { return enum_to(kTwinStop, s.twins.stop); },
                                  [](Scene& s, const std::string& v, const std::string& key) { s.twins.stop = enum_from(kTwinStop, v, key); }),
                             twin_stop_set));
    k.push_back(recorded_when_written(written_when(integer("twins", "min_periods", Rule::at_least_one, [](const Scene& s) { return s.twins.min_periods; },
                                                           [](Scene& s, long long v) { s.twins.min_periods = static_cast<int>(v); }),
                                                   twin_stop_set)));
    return k;
  }();
  return keys;
}

// Keys handled outside the scalar schema.
constexpr const char* kSpecialKeys[][2] = {{"", "preset"}, {"obstacles", "positions"}, {"obstacles", "positions_r"}, {"record", "signals"}};

std::string dotted(const std::string& sec, const std::string& key) { return sec.empty() ? key : sec + "." + key; }

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::string> all_key_names() {
  std::vector<std::string> names;
  for (const auto& k : schema()) {
    names.push_back(dotted(k.section, k.name));
    if (k.kind == Kind::length) names.push_back(dotted(k.section, std::string(k.name) + "_r"));
  }
  for (const auto& s : kSpecialKeys) names.push_back(dotted(s[0], s[1]));
  return names;
}

[[noreturn]] void unknown_key(const std::string& full, const std::string& value) {
  std::string best;
  std::size_t best_d = 1000;
  std::vector<std::string> names = all_key_names();
  if (full.find('.') == std::string::npos)  // a misspelt section ([partcles]) is nearest to a section name
    for (const auto& k : schema())
      if (*k.section) names.push_back(k.section);
  for (const auto& n : names) {
    // compare the whole dotted name, and the last part alone (a key put in the wrong section)
    const std::size_t d = std::min(edit_distance(full, n), edit_distance(full.substr(full.rfind('.') + 1), n.substr(n.rfind('.') + 1)) + 1);
    if (d < best_d) { best_d = d; best = n; }
  }
  throw InputError(full, value, "unknown key" + (best_d <= 4 ? "; did you mean " + best + "?" : std::string("")));
}

std::string show(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else if (n.is_table()) os << "{...}";
  else if (n.is_array()) os << "[...]";
  else if (auto f = n.as_floating_point()) os << f->get();
  else if (auto i = n.as_integer()) os << i->get();
  else if (auto b = n.as_boolean()) os << (b->get() ? "true" : "false");
  else os << "(value)";
  return os.str();
}

double finite_number(const toml::node& n, const std::string& key) {
  double v;
  if (auto f = n.as_floating_point()) v = f->get();
  else if (auto i = n.as_integer()) v = static_cast<double>(i->get());
  else throw InputError(key, show(n), "must be a number");
  if (!std::isfinite(v)) throw InputError(key, show(n), "must be finite");
  return v;
}

void check_rule(Rule rule, double v, const std::string& key, const std::string& shown) {
  switch (rule) {
    case Rule::none: break;
    case Rule::positive: if (!(v > 0)) throw InputError(key, shown, "must be > 0"); break;
    case Rule::nonnegative: if (!(v >= 0)) throw InputError(key, shown, "must be >= 0"); break;
    case Rule::ratio_poisson: if (!(v > -1.0 && v < 0.5)) throw InputError(key, shown, "a Poisson ratio must lie in (-1, 0.5)"); break;
    case Rule::fraction: if (!(v > 0 && v <= 1)) throw InputError(key, shown, "must lie in (0, 1]"); break;
    case Rule::at_least_one: if (!(v >= 1)) throw InputError(key, shown, "must be >= 1"); break;
  }
}

const Key* find_key(const std::string& section, const std::string& name, bool& in_r) {
  in_r = false;
  for (const auto& k : schema()) {
    if (section != k.section) continue;
    if (name == k.name) return &k;
    if (k.kind == Kind::length && name == std::string(k.name) + "_r") { in_r = true; return &k; }
  }
  return nullptr;
}

// obstacles.positions(_r): the list of obstacle centres (in metres or grain radii).
void set_obstacle_positions(Scene& s, const std::string& key, const std::string& name, const toml::node& node) {
  const double scale = name == "positions_r" ? s.particles.radius_m : 1.0;
  const auto* arr = node.as_array();
  if (!arr) throw InputError(key, show(node), "must be a list of [x, y, z] centres");
  s.obstacles.list.clear();
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const auto* p = (*arr)[i].as_array();
    const std::string ek = key + "[" + std::to_string(i) + "]";
    if (!p || p->size() != 3) throw InputError(ek, show((*arr)[i]), "must be [x, y, z]");
    Obstacle o;
    for (int c = 0; c < 3; ++c) o.centre_m[c] = scale * finite_number((*p)[c], ek);
    o.radius_m = s.obstacles.radius_m;
    s.obstacles.list.push_back(o);
  }
  s.obstacles.layout = ObstacleLayout::list;
}

// record.signals: "all", "none" or a list of signal names.
void set_signals(Scene& s, const std::string& key, const toml::node& node) {
  s.record.signals.clear();
  if (auto str = node.as_string()) {
    if (str->get() == "all") {
      for (int k = 0; k < kSignalCount; ++k) s.record.signals.push_back(static_cast<Signal>(k));
      return;
    }
    if (str->get() == "none") return;
    throw InputError(key, show(node), "must be \"all\", \"none\" or a list of signal names");
  }
  const auto* arr = node.as_array();
  if (!arr) throw InputError(key, show(node), "must be \"all\", \"none\" or a list of signal names");
  for (const auto& e : *arr) {
    Signal sig;
    const auto* es = e.as_string();
    if (!es || !signal_from_name(es->get(), sig)) {
      std::string valid;
      for (int k = 0; k < kSignalCount; ++k) valid += (k ? ", " : "") + std::string(signal_name(static_cast<Signal>(k)));
      throw InputError(key, show(e), "unknown signal; valid signals: " + valid);
    }
    if (std::find(s.record.signals.begin(), s.record.signals.end(), sig) == s.record.signals.end()) s.record.signals.push_back(sig);
  }
}

void set_value(Scene& s, const std::string& section, const std::string& name, const toml::node& node) {
  const std::string key = dotted(section, name);
  if (section == "obstacles" && (name == "positions" || name == "positions_r")) {
    set_obstacle_positions(s, key, name, node);
    return;
  }
  if (section == "record" && name == "signals") {
    set_signals(s, key, node);
    return;
  }
  bool in_r = false;
  const Key* k = find_key(section, name, in_r);
  if (!k && section.empty())
    for (const auto& sk : schema())
      if (name == sk.section) throw InputError(key, show(node), "is a section: must be a table ([" + name + "] with its keys)");
  if (!k) unknown_key(key, show(node));
  const std::string shown = show(node);
  switch (k->kind) {
    case Kind::number:
    case Kind::length: {
      double v = finite_number(node, key);
      check_rule(k->rule, v, key, shown);
      if (in_r) v *= s.particles.radius_m;
      k->num(s) = v;
      break;
    }
    case Kind::integer: {
      const auto* i = node.as_integer();
      if (!i) throw InputError(key, shown, "must be an integer");
      check_rule(k->rule, static_cast<double>(i->get()), key, shown);
      if (i->get() > 2000000000LL && std::string(k->name) != "seed") throw InputError(key, shown, "is too large");
      k->set_int(s, i->get());
      break;
    }
    case Kind::boolean: {
      const auto* b = node.as_boolean();
      if (!b) throw InputError(key, shown, "must be true or false");
      k->flag(s) = b->get();
      break;
    }
    case Kind::text: {
      const auto* t = node.as_string();
      if (!t) throw InputError(key, shown, "must be a string");
      k->set_text(s, t->get(), key);
      break;
    }
  }
}

std::string format_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

void apply_scene_table(Scene& s, const toml::table& tbl, const std::string& origin) {
  (void)origin;
  // particles.radius first: lengths given in units of r depend on it; time.protocol first: the
  // time keys given with it override its defaults.
  if (auto p = tbl["particles"].as_table())
    if (auto r = p->get("radius")) set_value(s, "particles", "radius", *r);
  if (auto t = tbl["time"].as_table())
    if (auto pr = t->get("protocol")) set_value(s, "time", "protocol", *pr);
  for (const auto& [k, node] : tbl) {
    const std::string key(k.str());
    if (key == "preset") continue;
    if (const auto* sub = node.as_table()) {
      bool known = false;
      for (const auto& sk : schema()) known |= key == sk.section;
      if (!known) unknown_key(key, "{...}");
      // drive.amplitude_r etc. must see the final radius; apply non-radius keys in file order
      for (const auto& [k2, n2] : *sub) {
        const std::string name(k2.str());
        if ((key == "particles" && name == "radius") || (key == "time" && name == "protocol")) continue;
        set_value(s, key, name, n2);
      }
    } else {
      set_value(s, "", key, node);
    }
  }
}

void apply_scene_override(Scene& s, const std::string& dotted_key, const toml::node& value) {
  const auto dot = dotted_key.find('.');
  if (dot == std::string::npos) set_value(s, "", dotted_key, value);
  else set_value(s, dotted_key.substr(0, dot), dotted_key.substr(dot + 1), value);
}

toml::table parse_toml(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream where;
    where << origin << ":" << e.source().begin.line << ":" << e.source().begin.column;
    throw InputError(where.str(), "(file)", "malformed TOML: " + std::string(e.description()));
  }
}

Scene parse_scene_toml(const std::string& text, const std::string& origin) {
  const toml::table tbl = parse_toml(text, origin);
  std::string preset = "flat";
  if (auto p = tbl["preset"]) {
    if (!p.is_string()) throw InputError("preset", show(*p.node()), "must be a string naming a preset");
    preset = p.as_string()->get();
  }
  Scene s = preset_scene(preset);
  apply_scene_table(s, tbl, origin);
  validate_scene(s);
  return s;
}

std::string read_input_file(const std::string& path, const std::string& what) {
  const std::string shown = "\"" + path + "\"";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(what, shown, "cannot be opened (missing or unreadable)");
  // A folder or an unreadable special file opens fine and fails on the first read; that must
  // not pass as an empty file (a valid scene or plan: the defaults).
  std::string text;
  try {
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::ios_base::failure& e) {
    throw InputError(what, shown, "cannot be read: " + e.code().message());
  }
  if (in.bad()) throw InputError(what, shown, "cannot be read");
  return text;
}

Scene load_scene_file(const std::string& path) {
  return parse_scene_toml(read_input_file(path, "scene file"), path);
}

Scene load_scene(const std::string& preset_or_path) {
  std::string presets;
  for (const auto& p : preset_names()) {
    if (p == preset_or_path) {
      Scene s = preset_scene(p);
      validate_scene(s);
      return s;
    }
    presets += (presets.empty() ? "" : ", ") + p;
  }
  // a bare word that is no file was meant as a preset: say so rather than "cannot be opened"
  std::error_code ec;
  if (preset_or_path.find('/') == std::string::npos && std::filesystem::path(preset_or_path).extension() != ".toml" &&
      !std::filesystem::exists(preset_or_path, ec)) {
    const std::string near = nearest_name(preset_or_path, preset_names(), 3);
    throw InputError("scene", "\"" + preset_or_path + "\"",
                     "is neither a preset (" + presets + ") nor a scene file" + (near.empty() ? "" : "; did you mean " + near + "?"));
  }
  return load_scene_file(preset_or_path);
}

std::string nearest_name(const std::string& word, const std::vector<std::string>& names, std::size_t max_distance) {
  std::string best;
  std::size_t best_d = max_distance + 1;
  for (const auto& n : names)
    if (const std::size_t d = edit_distance(word, n); d < best_d) {
      best_d = d;
      best = n;
    }
  return best;
}

namespace {

// identity: performance-only keys at their identity values (Key::identity_value).
std::string write_scene(const Scene& s, bool identity) {
  std::ostringstream os;
  os << "# resolved gdsweep scene: every key, SI units\n";
  std::string current = "\x01";
  auto section = [&](const std::string& sec) {
    if (sec == current) return;
    current = sec;
    if (!sec.empty()) os << "\n[" << sec << "]\n";
  };
  Scene copy = s;
  // top-level keys must come before any table
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& k : schema()) {
      const bool top = std::string(k.section).empty();
      if ((pass == 0) != top) continue;
      if (k.written && !k.written(s)) continue;
      if (identity && k.output_only) continue;
      section(k.section);
      os << k.name << " = ";
      switch (k.kind) {
        case Kind::number: case Kind::length:
          os << format_double(identity && !std::isnan(k.identity_value) ? k.identity_value : k.num(copy));
          break;
        case Kind::integer: os << k.get_int(copy); break;
        case Kind::boolean: os << (k.flag(copy) ? "true" : "false"); break;
        case Kind::text: os << toml::value<std::string>(k.get_text(copy)); break;
      }
      os << "\n";
      if (k.followed_by) os << k.followed_by(s);
    }
  return os.str();
}

}  // namespace

std::string scene_to_toml(const Scene& s) { return write_scene(s, false); }
std::string scene_identity_text(const Scene& s) { return write_scene(s, true); }

std::vector<SceneEntry> scene_entries(const Scene& s) {
  std::vector<SceneEntry> out;
  Scene copy = s;
  for (const auto& k : schema()) {
    if (k.output_only && k.written && !k.written(s)) continue;  // (run files without frames keep their parameters)
    const std::string key = dotted(k.section, k.name);
    const bool recorded = !k.recorded_only_when_written || k.written(s);
    switch (k.kind) {
      case Kind::number: case Kind::length: out.push_back({key, k.num(copy), k.unit, recorded}); break;
      case Kind::integer: out.push_back({key, static_cast<double>(k.get_int(copy)), k.unit, recorded}); break;
      case Kind::boolean: out.push_back({key, k.flag(copy) ? 1.0 : 0.0, "bool", recorded}); break;
      case Kind::text: break;
    }
  }
  return out;
}

}  // namespace gds
