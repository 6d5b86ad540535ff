#include "engine/scene/scene_accuracy.hpp"

#include <cmath>
#include <sstream>

#include "engine/contact/contact_law.hpp"
#include "engine/common/number_text.hpp"
#include "engine/system/system.hpp"

namespace gds {

std::string outside_validated_protocol(const Scene& s) {
  // eq. (5)-(6) divide by the fundamentals of the drive's response: with no drive they are noise
  if (s.drive.amplitude_m == 0)
    return "undriven (drive.amplitude = 0): the fundamentals are then noise, so eta, m/m_p and the chaos verdict are meaningless";
  if (s.drive.mode != DriveMode::spring_mass || s.drive.frequency_Hz <= 0) return {};
  // Under the impact rule the study validated the stretch (tests/bench/study/rule/) on top of the
  // fast step: time.dt is what must lie within the validated step.
  const bool stretched = s.time.step_rule == StepRule::impact && s.time.velocity_estimate == VelocityEstimate::predicted;
  const double dt = stretched ? s.time.dt_s : effective_dt(s);
  const long long measured = last_measured_period(s) - first_measured_period(s);  // as the recorder measures
  const bool predicted = s.time.velocity_estimate == VelocityEstimate::predicted;
  // the validated step follows the contact time (eq. 13)
  const double dt_max = (predicted ? ValidatedProtocol::max_dt_predicted_s : ValidatedProtocol::max_dt_half_step_s) * contact_time_scale(s);
  std::ostringstream why;
  why.precision(3);
  const char* sep = "";
  if (measured < ValidatedProtocol::min_measured_periods) {
    why << measured << " measured periods (validated: >= " << ValidatedProtocol::min_measured_periods << ")";
    sep = ", ";
  }
  if (transient_time_s(s) < ValidatedProtocol::min_transient_s - 1e-12) {
    why << sep << "a " << transient_time_s(s) << " s transient (validated: >= " << ValidatedProtocol::min_transient_s << " s)";
    sep = ", ";
  }
  // time.align_dt_to_period moves dt by at most half a step per period (up or down): the study's
  // dt so snapped is still the study's dt (at 13 Hz, 1e-6 s becomes 1.0000013e-6 s)
  const double snap = s.time.align_dt_to_period ? 0.5 * s.drive.frequency_Hz * dt : 0.0;
  if (dt > dt_max * (1 + snap + 1e-9)) why << sep << "dt " << dt << " s with " << (predicted ? "predicted" : "half_step")
                                           << " velocities (validated: <= " << dt_max << " s)";
  const std::string w = why.str();
  std::string note;
  if (!w.empty())
    note = "below the validated run length or step: " + w +
           "; eta and m/m_p may be outside the tolerance of the run-time/error study (tests/bench/study/README.md)";
  if (s.contact.softening > ValidatedProtocol::max_softening) {
    note += (note.empty() ? "" : "; ") + std::string("softer than validated: contact.softening = ") + shortest_text(s.contact.softening) +
            " (validated: " + shortest_text(ValidatedProtocol::max_softening) +
            "; it keeps binary impacts, MODEL.md §3.1, not enduring contacts, overlaps, the bed's modes or the jitter floor)"
            "; eta, m/m_p and the chaos verdict may be outside the tolerance of the run-time/error study (tests/bench/study/README.md)";
  }
  return note;
}

}  // namespace gds
