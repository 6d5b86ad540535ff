#pragma once
// What the run-time/error study (tests/bench/study/README.md) validated: the run lengths and steps
// whose eta and m/m_p lie within the study's tolerance (1 % or the seed scatter) of the paper's
// protocol. A scene outside them still runs; sweeps and runs say so, and its maps carry the note.
#include <string>

#include "engine/scene/scene.hpp"

namespace gds {

struct ValidatedProtocol {
  // 1.2 s driven / 0.2 s transient at 15 Hz: 15 measured periods after 0.2 s, the shortest
  // lengths the study measured within tolerance of 6 s / 2 s runs.
  static constexpr int min_measured_periods = 15;
  static constexpr double min_transient_s = 0.2;
  // Steps: `predicted` up to 1e-6 s (the default); `half_step` (first order) only at the paper's
  // 8.75e-8 s, its reference (at 5e-7 and 1e-6 m/m_p already left the tolerance in the flat cavity).
  static constexpr double max_dt_predicted_s = 1.0e-6;
  static constexpr double max_dt_half_step_s = 8.75e-8;
  // time.step_rule = "impact", eq. (7): the drive impact speed of the slowest-impact cell the
  // driven study validated the fast step in (flat, U = 0.5r, 15 Hz: 3.53 m/s), and the largest
  // stretch, 2x: the dense study (f = 10 Hz) completed every run up to 3e-6 s and kept eta and
  // m/m_p within tolerance up to 3-4e-6 s; its energy residual at 2e-6 s in the barely lifted
  // beds is that of 1e-6 s in the fluidised presets.
  static constexpr double impact_rule_reference_speed_m_per_s = 3.5;
  static constexpr double impact_rule_max_stretch = 2.0;
  // contact.softening (MODEL.md §3.1): the study ran the material's own stiffness only. Its steps
  // above are those of that law; a softened law's validated steps are s^(2/5) larger, eq. (13).
  static constexpr double max_softening = 1.0;
};

// Empty if the scene's run length and step are within what the study validated (spring-mass
// drive); otherwise one sentence naming what falls short, by how much, and the reference. An
// undriven scene (amplitude 0) is named as such: its results mean nothing.
std::string outside_validated_protocol(const Scene& scene);

}  // namespace gds
