// The paper's three cavities (MODEL.md §2-3), every number as the spec gives it.
#include <algorithm>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene.hpp"

namespace gds {

namespace {

constexpr double r = 0.003;  // particle radius, m

Scene paper_base() {
  Scene s;  // the defaults of scene.hpp are the paper's (§1, §3, §4)
  s.box.side_m = 12.25 * r;
  s.box.height_m = 36.5 * r;
  s.drive.amplitude_m = 0.75 * r;
  s.drive.frequency_Hz = 15.0;
  for (int k = 0; k < kSignalCount; ++k) s.record.signals.push_back(static_cast<Signal>(k));
  s.record.sample_rate_Hz = 1000.0;
  return s;
}

}  // namespace

void apply_time_protocol(TimeConfig& t, const std::string& protocol) {
  if (protocol == "fast") {
    t.dt_s = 1.0e-6;
    t.duration_s = 1.2;
    t.transient_s = 0.2;
    t.velocity_estimate = VelocityEstimate::predicted;
  } else if (protocol == "paper") {
    t.dt_s = 8.75e-8;
    t.duration_s = 8.75;
    t.transient_s = 1.0;
    t.velocity_estimate = VelocityEstimate::half_step;
  } else {
    throw InputError("time.protocol", "\"" + protocol + "\"", "must be one of: fast, paper");
  }
  t.protocol = protocol;
}

std::vector<std::string> preset_names() { return {"flat", "cone", "obstacles"}; }

Scene preset_scene(const std::string& name) {
  Scene s = paper_base();
  s.name = name;
  if (name == "flat") return s;
  if (name == "cone") {  // §2.2: height 12.25r, base 12.25r, apex up, ceiling raised to 39.707r
    s.cone.enabled = true;
    s.cone.height_m = 12.25 * r;
    s.cone.diameter_m = 12.25 * r;
    s.cone.orientation = ConeOrientation::apex_up;
    s.cone.raise_ceiling = true;
    return s;
  }
  if (name == "obstacles") {  // §2.3: 8 spheres of radius 0.25r in 4 layers, 2r from the walls
    s.obstacles.layout = ObstacleLayout::layered;
    s.obstacles.layers = 4;
    s.obstacles.radius_m = 0.25 * r;
    s.obstacles.corner_offset_m = 2.0 * r;
    return s;
  }
  std::string list;
  for (const auto& p : preset_names()) list += (list.empty() ? "" : ", ") + p;
  throw InputError("preset", "\"" + name + "\"", "unknown preset; valid presets: " + list);
}

namespace {
struct SignalInfo { Signal s; const char* name; const char* unit; };
constexpr SignalInfo kSignals[] = {
    {Signal::F, "F", "N"},
    {Signal::Gamma, "Gamma", "m s-2"},
    {Signal::z, "z", "m"},
    {Signal::zdot, "zdot", "m s-1"},
    {Signal::u, "u", "m"},
    {Signal::F_part, "F_part", "N"},
    {Signal::floor, "floor", "m"},
    {Signal::ceiling, "ceiling", "m"},
    {Signal::grain_top, "grain_top", "m"},
    {Signal::grain_bottom, "grain_bottom", "m"},
    {Signal::grain_com_z, "grain_com_z", "m"},
    {Signal::kinetic_energy, "kinetic_energy", "J"},
    {Signal::dissipated_energy, "dissipated_energy", "J"},
    {Signal::energy_residual, "energy_residual", "J"},
};
}  // namespace

const char* signal_name(Signal s) { return kSignals[static_cast<int>(s)].name; }
const char* signal_unit(Signal s) { return kSignals[static_cast<int>(s)].unit; }
bool signal_from_name(const std::string& name, Signal& out) {
  for (const auto& i : kSignals)
    if (name == i.name) { out = i.s; return true; }
  return false;
}

}  // namespace gds
