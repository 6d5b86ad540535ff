#pragma once
// Small scenes for the validation tests.
#include "engine/scene/scene.hpp"
#include "engine/system/system.hpp"

namespace gds::test {

// A large, static, gravity-free box with n grains (positions to be set by the test).
inline Scene free_space(int n, double dt = 1e-8) {
  Scene s = preset_scene("flat");
  s.particles.count = n;
  s.gravity_m_per_s2 = 0.0;
  s.drive.mode = DriveMode::prescribed;
  s.drive.amplitude_m = 0.0;
  s.box.side_m = 0.2;
  s.box.height_m = 0.2;
  s.time.dt_s = dt;
  s.time.align_dt_to_period = false;
  s.record.signals.clear();
  return s;
}

// A System whose cavity is held still with its floor at z = 0.
inline System held_system(const Scene& s) {
  System sys(s);
  sys.set_motion(CavityMotion::held);
  return sys;
}

inline double grain_mass(const Scene& s) { return derive_material(s, build_geometry(s)).mass_kg; }

}  // namespace gds::test
