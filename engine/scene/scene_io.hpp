#pragma once
// Scene files (TOML) to Scene and back. A file starts from a preset (`preset = "flat"`, the
// default) and overrides any key; lengths may be given in metres (`side = 0.03675`) or in
// units of the particle radius (`side_r = 12.25`). Every error is an InputError naming the key,
// the value and the rule. The resolved scene is written back with every key, in SI.
#include <string>
#include <vector>

#include "engine/scene/scene.hpp"

namespace toml { inline namespace v3 { class table; class node; } }

namespace gds {

// Parses TOML text; a syntax error becomes an InputError whose key is "origin:line:column".
toml::table parse_toml(const std::string& text, const std::string& origin);

// The whole text of an input file; a file that cannot be opened or read (a folder, say) is an
// InputError named `what` ("scene file", "plan").
std::string read_input_file(const std::string& path, const std::string& what);

Scene parse_scene_toml(const std::string& text, const std::string& origin = "scene");
Scene load_scene_file(const std::string& path);
// A preset name or a path to a scene file.
Scene load_scene(const std::string& preset_or_path);
// The name in `names` nearest to `word` (edit distance at most max_distance), or "": for
// "did you mean" suggestions.
std::string nearest_name(const std::string& word, const std::vector<std::string>& names, std::size_t max_distance);

// Applies the keys of `table` (same layout as a scene file, without `preset`) onto `scene`.
void apply_scene_table(Scene& scene, const toml::table& table, const std::string& origin);
// One override "section.key" (e.g. "contact.mu", "drive.amplitude_r") with a TOML value.
void apply_scene_override(Scene& scene, const std::string& dotted_key, const toml::node& value);

std::string scene_to_toml(const Scene& scene);
// The text a run's results are identified by: scene_to_toml with the keys that change no result,
// only the speed (neighbor.skin, neighbor.inner_skin), written at fixed values. Run ids, a plan's
// base hash and settle keys are taken from it, so a sweep resumes under another skin and keeps
// its stored runs. A checkpoint's scene hash is taken from the full text: the neighbour lists it
// holds were built with the scene's skin.
std::string scene_identity_text(const Scene& scene);

// The rules a runnable scene obeys (throws InputError). Run after every change.
void validate_scene(const Scene& scene);
// The part of it about [twins] (also checked when a run starts its twins).
void validate_twins(const Scene& scene);

// Every scalar of the resolved scene as (dotted key, value, SI unit), for HDF5 attributes and plan
// columns; `recorded`: written to a run file's /scene/parameters (false for a key added later, at
// its default: contact.softening = 1).
struct SceneEntry { std::string key; double value; std::string unit; bool recorded = true; };
std::vector<SceneEntry> scene_entries(const Scene& scene);

// Largest impact speed the scene can produce (m/s): free fall over the cavity height plus twice
// the cavity's peak speed (the empty-cavity response, an upper bound on the driven one).
double reference_impact_speed(const Scene& scene);
// |Z / U| of the rigid device (M + m_p moving as one body) driven through the spring and
// damper, eq. (1) with F_part = m_p z''; 1 for a prescribed drive (Z = U).
double rigid_device_gain(const Scene& scene);
// Landing speed, in units of w Z, of a completely inelastic body on a floor z = Z sin(wt) at the
// scaled acceleration G = w^2 Z / g, from rest on the floor (MODEL.md eq. 7a): 0 for G <= 1
// (it never takes off), 0.37 at G = 1.16, 1.23 at 1.5, 2.04 at 2.2; 2 from G = 4 on.
double inelastic_bed_landing_speed(double G);
// min(1, landing speed / 2 w Z) at the larger of the rigid device's and the empty cavity's
// acceleration, for G below kBedLandingBranchEnd, 1 from there on: how much slower than 2 w |Z|
// a barely lifted bed lands (eq. 7a). Below 1 only for G < 2.12.
inline constexpr double kBedLandingBranchEnd = 2.2;
double bed_landing_factor(const Scene& scene);
// Speed of the drive's impacts (m/s): 2 w |Z| of the rigid device, a grain falling back at the
// cavity's peak speed onto a floor moving up at it, times bed_landing_factor where the bed barely
// takes off. Sets the step of time.step_rule = "impact".
double drive_impact_speed(const Scene& scene);
// The step the scene asks for, before time.align_dt_to_period: time.dt, or eq. (7) for
// time.step_rule = "impact".
double nominal_dt(const Scene& scene);
}  // namespace gds
