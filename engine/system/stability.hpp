#pragma once
// Blow-up detection of one System (issue: never store garbage). The main run and each of its
// twins (engine/twins/twins.hpp) are watched by the same checks.
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/contact/contact_law.hpp"
#include "engine/common/number_text.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system.hpp"

namespace gds {

// Blow-up detection (issue: never store garbage): non-finite state, an overlap above the set
// fraction of r, a grain outside the cavity, energy created without input.
class StabilityWatch {
 public:
  StabilityWatch(const Scene& s, const System& sys) : s_(s), sys_(sys) {
    const double r = s.particles.radius_m;
    overlap_limit_ = s.checks.max_overlap_fraction * r;
    const double m_p = s.particles.count * sys.material().mass_kg;
    energy_scale_ = m_p * s.gravity_m_per_s2 * sys.geometry().ceiling_m;
    const double v_ref = reference_impact_speed(s);
    hint_ = "try time.dt <= " + significant_text(contact_time(s, std::max(v_ref, 0.1)) / 50.0, 3) +
            " s (50 steps per grain-grain contact at " + significant_text(v_ref, 3) + " m/s)" +
            (s.time.step_rule == StepRule::impact ? ", with time.step_rule = \"fixed\" (\"impact\" stretched time.dt to " +
                                                        significant_text(nominal_dt(s), 3) + " s)"
                                                  : "") +
            // softened contacts overlap s^(2/5) more in every impact (MODEL.md eq. 12), whatever the step
            (s.contact.softening > 1.0 ? ", or a smaller contact.softening (" + shortest_text(s.contact.softening) +
                                             ": impact overlaps are s^(2/5) = " + significant_text(contact_time_scale(s), 3) + "x those of the material's own law)"
                                       : "");
  }

  // Returns an empty string while the state is sound.
  std::string every_step() const {
    const double a = sys_.forces().max_overlap_m;
    if (a > overlap_limit_ || !std::isfinite(a))
      return "overlap " + significant_text(a / s_.particles.radius_m) + " r exceeds checks.max_overlap_fraction = " + significant_text(s_.checks.max_overlap_fraction);
    return {};
  }

  std::string periodic() const {
    const auto& g = sys_.grains();
    const auto& c = sys_.cavity();
    if (!std::isfinite(c.z) || !std::isfinite(c.zdot) || !std::isfinite(c.zacc)) return "non-finite primary-mass state";
    if (!g.x.allFinite() || !g.v.allFinite() || !g.w.allFinite()) return "non-finite grain state";
    for (int i = 0; i < g.size(); ++i) {
      const double zr = g.x(i, 2) - c.z;
      if (!cavity_contains(sys_.geometry(), g.x(i, 0), g.x(i, 1), zr))
        return "grain " + std::to_string(i) + " left the cavity (centre at x=" + significant_text(g.x(i, 0)) + ", y=" + significant_text(g.x(i, 1)) +
               ", z-z_floor=" + significant_text(zr) + " m)";
    }
    if (s_.record.energy_balance) {
      const auto& e = sys_.energy();
      const double residual = e.work_F - (sys_.device_energy() - e.E0) - e.dissipated;
      const double scale = e.dissipated + std::abs(e.work_F) + energy_scale_;
      if (-residual > 0.1 * scale)
        return "energy grew without input: " + significant_text(-residual) + " J created (more than 10 % of the energy turnover " + significant_text(scale) + " J)";
    }
    return {};
  }
  const std::string& hint() const { return hint_; }

 private:
  const Scene& s_;
  const System& sys_;
  double overlap_limit_, energy_scale_;
  std::string hint_;
};

}  // namespace gds
