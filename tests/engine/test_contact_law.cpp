// MODEL.md §3: the contact law in isolation.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/contact_law.hpp"
#include "engine/scene_io.hpp"
#include "engine/system.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

// §3 reference figures: k_n = 5.687e9 N/m^1.5 grain-grain and 8.043e9 grain-wall (steel walls
// share E and nu with the grains, R_wall = inf).
TEST(ContactLaw, ReferenceStiffnessesOfTheSpec) {
  const Scene s = preset_scene("flat");
  const Material m = derive_material(s, build_geometry(s));
  EXPECT_NEAR(m.k_grain, 5.687e9, 0.0005e9);
  EXPECT_NEAR(m.k_wall, 8.043e9, 0.0005e9);
  EXPECT_NEAR(m.mass_kg, 9.0817e-4, 0.00005e-4);  // §3: particle mass
}

// §3: Hertz contact time 2.87 (m*^2/(R* E*^2 v))^{1/5} = 1.86e-5 s at 1 m/s grain-grain.
TEST(ContactLaw, HertzContactTimeOfTheSpec) {
  const Scene s = preset_scene("flat");
  EXPECT_NEAR(hertz_contact_time(s, 1.0), 1.86e-5, 0.005e-5);
}

// The clamp F_n >= 0 and the Coulomb bound |F_t| <= mu F_n hold for any velocity; the
// dissipation is never negative (§3 and §6).
TEST(ContactLaw, ClampCoulombBoundAndNonNegativeDissipation) {
  const ContactLaw law{3660.0, 10980.0, 0.3};
  const Eigen::Vector3d n(0, 0, 1);
  for (double vn : {-3.0, -0.1, 0.0, 0.05, 0.5, 5.0})
    for (double vt : {0.0, 1e-6, 0.01, 1.0, 10.0}) {
      const ContactForce c = evaluate_contact(law, 5.687e9, 1e-6, n, Eigen::Vector3d(vt, 0, vn));
      const double Fn = c.force.dot(n);
      EXPECT_GE(Fn, 0.0);
      EXPECT_LE(c.tangential.norm(), 0.3 * Fn * (1 + 1e-12));
      EXPECT_GE(c.dissipation_W, -1e-12 * (1 + std::abs(Fn * vn)));
      if (vt > 0) {  // friction opposes sliding (and vanishes only with the normal force)
        EXPECT_LE(c.tangential.x(), 0.0);
        if (Fn > 0) {
          EXPECT_LT(c.tangential.x(), 0.0) << "vn = " << vn << " vt = " << vt;
        }
      }
    }
}

}  // namespace
}  // namespace gds
