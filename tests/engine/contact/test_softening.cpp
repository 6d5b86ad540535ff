// MODEL.md §3.1: softened contacts (contact.softening = s, eq. 9) keep every binary HKK impact,
// eq. (11), and stretch it in time by s^(2/5), eq. (12). Binary impacts through the full engine
// (System::step), gravity off, as in test_impacts.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/contact/contact_law.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "engine/scene/scene_io.hpp"
#include "scene_errors.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

constexpr double kSoftenings[] = {10.0, 100.0, 1000.0};

Scene softened(double s, int grains, double dt) {
  Scene k = test::free_space(grains, dt);
  k.contact.softening = s;
  return k;
}

struct Outcome {
  double restitution = 0, contact_time = 0;
  double J_n = 0, J_t = 0;  // impulses of the grain-wall contact on the grain (normal +z, tangential x)
};

// Two grains head-on along x at relative speed v, or one grain on the floor at normal speed v and
// tangential speed vt. The grains start half a step's travel out of contact, so that at a step
// scaled with the contact time the impacts of every s start at the same phase of a step.
Outcome impact(const Scene& s, double v, double vt, bool wall) {
  System sys = test::held_system(s);
  auto& g = sys.grains();
  const double r = s.particles.radius_m, gap = 0.5 * v * sys.dt(), m = sys.material().mass_kg;
  if (wall) {
    g.x.row(0) << 0.0, 0.0, r + gap;
    g.v.row(0) << vt, 0.0, -v;
  } else {
    g.x.row(0) << -(r + 0.5 * gap), 0.0, 0.05;
    g.x.row(1) << r + 0.5 * gap, 0.0, 0.05;
    g.v.row(0) << 0.5 * v, 0.0, 0.0;
    g.v.row(1) << -0.5 * v, 0.0, 0.0;
  }
  sys.refresh();
  Outcome out;
  double t_in = -1;
  for (long long k = 0; k < 10000000; ++k) {
    sys.step(false);
    const double a = wall ? r - g.x(0, 2) : 2 * r - (g.x(1, 0) - g.x(0, 0));
    if (a > 0 && t_in < 0) t_in = sys.time();
    if (a <= 0 && t_in >= 0) {
      out.contact_time = sys.time() - t_in;
      break;
    }
  }
  out.restitution = wall ? g.v(0, 2) / v : (g.v(1, 0) - g.v(0, 0)) / v;
  out.J_n = m * (g.v(0, 2) + v);
  out.J_t = m * (g.v(0, 0) - vt);
  return out;
}

// A step of 1/N of the scene's contact time at v (eq. 13: the same resolution at every s).
double resolved_dt(double s, double v, double N) { return contact_time(softened(s, 1, 1e-8), v) / N; }

// eq. (11): beta, and so e(v), is unchanged by eq. (9), grain-grain and grain-wall, 0.01-4 m/s.
// Tolerance: the integrator's error at N steps per contact, measured at s = 1 by halving the step.
// (A damping exponent of -1/2 instead of -3/5 moves e by 1e-2 at s = 10.)
TEST(Softening, RestitutionOfBinaryImpactsIsInvariant) {
  constexpr double N = 200;
  for (const bool wall : {false, true})
    for (const double v : {0.01, 0.1, 1.0, 4.0}) {
      const double e1 = impact(softened(1, wall ? 1 : 2, resolved_dt(1, v, N)), v, 0, wall).restitution;
      const double e1_fine = impact(softened(1, wall ? 1 : 2, resolved_dt(1, v, 2 * N)), v, 0, wall).restitution;
      const double err = std::abs(e1 - e1_fine);
      ASSERT_LT(err, 1e-3) << "the integrator resolves the impact";
      ASSERT_LT(e1, 0.99) << "the impact is damped (the check needs a damping to keep)";
      for (const double s : kSoftenings) {
        const double es = impact(softened(s, wall ? 1 : 2, resolved_dt(s, v, N)), v, 0, wall).restitution;
        EXPECT_NEAR(es, e1, err) << (wall ? "grain-wall" : "grain-grain") << " v = " << v << " s = " << s;
      }
      RecordProperty(std::string(wall ? "e_pw_" : "e_pp_") + std::to_string(v), std::to_string(e1));
    }
}

// eq. (12): contact time proportional to s^(2/5), measured at one fixed step for every s (the
// impacts of s = 1 resolved by 2000 steps; tolerance one step at each end of each measurement);
// the law's own contact time, stability bound and contact_time_scale to rounding.
TEST(Softening, ContactTimeGrowsAsTheTwoFifthsPower) {
  for (const bool wall : {false, true})
    for (const double v : {0.1, 1.0, 4.0}) {
      const double dt = resolved_dt(1, v, 2000);
      const double t1 = impact(softened(1, wall ? 1 : 2, dt), v, 0, wall).contact_time;
      for (const double s : kSoftenings) {
        const double ts = impact(softened(s, wall ? 1 : 2, dt), v, 0, wall).contact_time;
        const double expected = std::pow(s, 0.4);
        EXPECT_NEAR(ts / t1 / expected, 1.0, dt / t1 + dt / ts) << (wall ? "grain-wall" : "grain-grain") << " v = " << v << " s = " << s;
      }
    }
  const Scene stiff = softened(1, 2, 1e-8);
  for (const double s : kSoftenings) {
    const Scene soft = softened(s, 2, 1e-8);
    EXPECT_NEAR(contact_time(soft, 1.0) / contact_time(stiff, 1.0), std::pow(s, 0.4), 1e-12 * std::pow(s, 0.4));
    EXPECT_NEAR(stability_dt_bound(soft, 1.0) / stability_dt_bound(stiff, 1.0), std::pow(s, 0.4), 1e-12 * std::pow(s, 0.4));
    EXPECT_NEAR(contact_time_scale(soft), std::pow(s, 0.4), 1e-12 * std::pow(s, 0.4));
  }
}

// §3.1: the tangential impulse of an oblique grain-wall impact (v_n = 0.5 m/s) is unchanged by
// eq. (9) in the Coulomb branch (v_t = 3 m/s: sliding throughout, |J_t| = mu J_n) and in the
// viscous branch (v_t = 0.02 m/s: |J_t| far below mu J_n, set by gamma_t). Tolerance: the
// integrator's error, as above. (Damping exponents of -1/2 move the viscous J_t by 9 % and the
// Coulomb J_t by 0.8 % at s = 10.)
TEST(Softening, TangentialImpulseIsInvariantInBothBranches) {
  constexpr double N = 200, v = 0.5;
  const double mu = Scene{}.contact.mu;
  for (const double vt : {3.0, 0.02}) {
    const bool coulomb = vt > 1.0;
    const Outcome o1 = impact(softened(1, 1, resolved_dt(1, v, N)), v, vt, true);
    const Outcome fine = impact(softened(1, 1, resolved_dt(1, v, 2 * N)), v, vt, true);
    const double err = std::abs(o1.J_t - fine.J_t);
    ASSERT_LT(err, 1e-3 * std::abs(o1.J_t));
    ASSERT_LT(o1.J_t, 0.0) << "friction opposes the sliding";
    if (coulomb) {
      ASSERT_NEAR(-o1.J_t / (mu * o1.J_n), 1.0, 1e-9) << "Coulomb branch throughout";
    } else {
      ASSERT_LT(-o1.J_t, 0.1 * mu * o1.J_n) << "viscous branch";
    }
    for (const double s : kSoftenings) {
      const Outcome os = impact(softened(s, 1, resolved_dt(s, v, N)), v, vt, true);
      EXPECT_NEAR(os.J_t, o1.J_t, err) << (coulomb ? "Coulomb" : "viscous") << " branch, s = " << s;
      EXPECT_NEAR(os.J_n, o1.J_n, std::abs(o1.J_n - fine.J_n)) << "normal impulse, s = " << s;
    }
  }
}

// eq. (9) on every pair kind: grain-grain, walls (and the cone, a plane of k_wall), obstacles;
// s = 1 is the material's law bit for bit.
TEST(Softening, ScalesEveryPairKindAndOneIsTheMaterialsLaw) {
  Scene s = preset_scene("obstacles");
  const ContactParameters own = contact_parameters(s, build_geometry(s));
  s.contact.softening = 1.0;
  const ContactParameters one = contact_parameters(s, build_geometry(s));
  EXPECT_EQ(one.k_grain, own.k_grain);
  EXPECT_EQ(one.k_wall, own.k_wall);
  EXPECT_EQ(one.k_obstacle, own.k_obstacle);
  EXPECT_EQ(one.law.gamma_n, own.law.gamma_n);
  EXPECT_EQ(one.law.gamma_t, own.law.gamma_t);
  ASSERT_FALSE(own.k_obstacle.empty());
  for (const double soft : kSoftenings) {
    s.contact.softening = soft;
    const ContactParameters c = contact_parameters(s, build_geometry(s));
    EXPECT_NEAR(c.k_grain * soft / own.k_grain, 1.0, 1e-14);
    EXPECT_NEAR(c.k_wall * soft / own.k_wall, 1.0, 1e-14);
    for (std::size_t o = 0; o < own.k_obstacle.size(); ++o) EXPECT_NEAR(c.k_obstacle[o] * soft / own.k_obstacle[o], 1.0, 1e-14);
    EXPECT_NEAR(c.law.gamma_n / own.law.gamma_n, std::pow(soft, -0.6), 1e-14);
    EXPECT_NEAR(c.law.gamma_t / own.law.gamma_t, std::pow(soft, -0.6), 1e-14);
    EXPECT_EQ(c.law.mu, own.law.mu);
  }
}

// The scene key: >= 1, written only when not 1 (every other scene keeps its text and run id);
// a softened run's accuracy note says so, with the validated step grown by s^(2/5) (eq. 13).
TEST(Softening, SceneKeyRuleTextAndAccuracyNote) {
  EXPECT_EQ(scene_to_toml(preset_scene("flat")).find("softening"), std::string::npos);
  const Scene s = parse_scene_toml("[contact]\nsoftening = 100\n[time]\ndt = 6e-6\n");
  EXPECT_EQ(s.contact.softening, 100.0);
  EXPECT_NE(scene_to_toml(s).find("softening = 100.0"), std::string::npos) << scene_to_toml(s);
  test::expect_scene_error("[contact]\nsoftening = 0.5\n", "contact.softening", "must be >= 1");
  const std::string note = outside_validated_protocol(s);
  EXPECT_NE(note.find("softer than validated: contact.softening = 100"), std::string::npos) << note;
  EXPECT_EQ(note.find("dt "), std::string::npos) << "6e-6 s is within 1e-6 s x 100^(2/5) = 6.3e-6 s: " << note;
  const Scene coarse = parse_scene_toml("[contact]\nsoftening = 100\n[time]\ndt = 7e-6\n");
  EXPECT_NE(outside_validated_protocol(coarse).find("dt 7e-06 s"), std::string::npos) << outside_validated_protocol(coarse);
}

}  // namespace
}  // namespace gds
