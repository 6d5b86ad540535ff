// Binary impacts through the full engine (System::step), against closed forms of MODEL.md §3.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/contact/contact_law.hpp"
#include "engine/scene/scene_io.hpp"
#include "model_md.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

struct Impact {
  double contact_time = 0, max_overlap = 0, restitution = 0;
  double max_energy_error = 0;  // max |E(t) - E(0)| / E(0) during the impact (elastic energy included)
};

// Two grains meet head-on along x at relative speed v (or one grain hits the floor at speed v).
Impact head_on(Scene s, double v, bool wall) {
  s.particles.count = wall ? 1 : 2;
  System sys = test::held_system(s);
  auto& g = sys.grains();
  const double r = s.particles.radius_m;
  const double gap = 0.2 * v * sys.dt() * 10;  // a few steps before contact
  if (wall) {
    g.x.row(0) << 0.0, 0.0, r + gap;
    g.v.row(0) << 0.0, 0.0, -v;
  } else {
    g.x.row(0) << -(r + gap), 0.0, 0.05;
    g.x.row(1) << r + gap, 0.0, 0.05;
    g.v.row(0) << 0.5 * v, 0.0, 0.0;
    g.v.row(1) << -0.5 * v, 0.0, 0.0;
  }
  sys.refresh();
  const double E0 = sys.kinetic_energy_grains();
  Impact out;
  bool started = false;
  double t_in = 0;
  for (long long k = 0; k < 50000000; ++k) {
    sys.step(false);
    const double a = wall ? r - g.x(0, 2) : 2 * r - (g.x(1, 0) - g.x(0, 0));
    if (a > 0 && !started) {  // first step in contact
      started = true;
      t_in = sys.time();
    }
    if (started) {
      out.max_overlap = std::max(out.max_overlap, a);
      const double E = sys.kinetic_energy_grains() + sys.elastic_energy();
      out.max_energy_error = std::max(out.max_energy_error, std::abs(E - E0) / E0);
      if (a <= 0) {
        out.contact_time = sys.time() - t_in;
        break;
      }
    }
  }
  out.restitution = wall ? g.v(0, 2) / v : (g.v(1, 0) - g.v(0, 0)) / v;
  return out;
}

Scene elastic(double dt) {
  Scene s = test::free_space(2, dt);
  s.contact = {0.0, 0.0, 0.0};  // damping and friction off
  return s;
}

// Hertz (damping off): t_c = 2 (a_max / v) Int_0^1 dx / sqrt(1 - x^{5/2}), with
// a_max = (5 m* v^2 / (4 k_n))^{2/5} and the integral = (2/5) B(2/5, 1/2).
double hertz_time(double m_eff, double k, double v) {
  const double I = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  return 2.0 * std::pow(5.0 * m_eff * v * v / (4.0 * k), 0.4) / v * I;
}
double hertz_overlap(double m_eff, double k, double v) { return std::pow(5.0 * m_eff * v * v / (4.0 * k), 0.4); }

TEST(Impact, GrainGrainHertzContactTimeAndOverlap) {
  for (double v : {0.1, 1.0, 4.0}) {
    const Scene s = elastic(2e-9);
    const Impact im = head_on(s, v, false);
    const Material m = derive_material(s, build_geometry(s));
    const double tc = hertz_time(0.5 * m.mass_kg, m.contact.k_grain, v), am = hertz_overlap(0.5 * m.mass_kg, m.contact.k_grain, v);
    // contact time resolved to one step (dt / t_c < 2e-4 here)
    EXPECT_NEAR(im.contact_time / tc, 1.0, 2e-3) << "v = " << v;
    EXPECT_NEAR(im.max_overlap / am, 1.0, 1e-4) << "v = " << v;
    EXPECT_NEAR(im.restitution, 1.0, 1e-6) << "elastic: no energy lost";
  }
}

TEST(Impact, GrainWallHertzContactTimeAndOverlap) {
  for (double v : {0.1, 1.0, 4.0}) {
    const Scene s = elastic(2e-9);
    const Impact im = head_on(s, v, true);
    const Material m = derive_material(s, build_geometry(s));
    EXPECT_NEAR(im.contact_time / hertz_time(m.mass_kg, m.contact.k_wall, v), 1.0, 2e-3) << "v = " << v;
    EXPECT_NEAR(im.max_overlap / hertz_overlap(m.mass_kg, m.contact.k_wall, v), 1.0, 1e-4) << "v = " << v;
  }
}

// Energy conservation with damping and friction off: velocity Verlet's energy error is O(dt^2),
// so halving dt divides the largest energy excursion during the impact by ~4.
TEST(Impact, EnergyErrorIsSecondOrderInDt) {
  const double v = 1.0;
  const Impact coarse = head_on(elastic(4e-8), v, false);
  const Impact fine = head_on(elastic(2e-8), v, false);
  const double order = std::log2(coarse.max_energy_error / fine.max_energy_error);
  EXPECT_NEAR(order, 2.0, 0.25) << coarse.max_energy_error << " -> " << fine.max_energy_error;
  EXPECT_LT(coarse.max_energy_error, 1e-3);
}

// Independent reference for the restitution: the 1-D collision ODE of the §3 normal law,
// m* a'' = -max(k a^{3/2} + gamma_n a' sqrt(a), 0), integrated by RK4 with 1e5 steps per
// contact (not the engine's integrator, not its code).
double restitution_ode(double m_eff, double k, double gamma, double v) {
  const double h = hertz_time(m_eff, k, v) / 1e5;
  auto acc = [&](double a, double ad) { return a <= 0 ? 0.0 : -std::max(k * a * std::sqrt(a) + gamma * ad * std::sqrt(a), 0.0) / m_eff; };
  double a = 0, ad = v;
  for (long long n = 0; n < 100000000; ++n) {
    const double k1a = ad, k1v = acc(a, ad);
    const double k2a = ad + 0.5 * h * k1v, k2v = acc(a + 0.5 * h * k1a, ad + 0.5 * h * k1v);
    const double k3a = ad + 0.5 * h * k2v, k3v = acc(a + 0.5 * h * k2a, ad + 0.5 * h * k2v);
    const double k4a = ad + h * k3v, k4v = acc(a + h * k3a, ad + h * k3v);
    const double an = a + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
    const double adn = ad + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (an <= 0 && n > 10) return -adn / v;  // free flight after this: velocity is final
    a = an;
    ad = adn;
  }
  return NAN;
}

// Viscoelastic-Hertz restitution (Ramirez et al. 1999, Schwager & Poschel 2008): for small
// damping 1 - e = C1 delta - ..., delta = (gamma_n / k_n) (k_n / m*)^{2/5} v^{1/5}, C1 = 1.15344.
TEST(Impact, RestitutionLowVelocityLimitOfViscoelasticTheory) {
  const Scene s = preset_scene("flat");
  const Material m = derive_material(s, build_geometry(s));
  const double me = 0.5 * m.mass_kg, k = m.contact.k_grain, g = s.contact.gamma_n;
  for (double v : {1e-6, 1e-5}) {
    const double delta = g / k * std::pow(k / me, 0.4) * std::pow(v, 0.2);
    const double e = restitution_ode(me, k, g, v);
    // the next term is O(delta^2) ~ 0.7 delta: within 1.5 % at delta <= 0.011
    EXPECT_NEAR((1 - e) / delta, 1.15344, 0.015 * 1.15344) << "v = " << v << " delta = " << delta;
  }
}

// The engine's restitution (full 3-D System, half-step velocities as the paper) against the
// independent ODE result, grain-grain and grain-wall, at the §3 velocities; the paper's dt.
TEST(Impact, RestitutionMatchesViscoelasticHertz) {
  Scene s = test::free_space(2, 8.75e-8);
  s.contact.mu = 0.0;
  const Material m = derive_material(s, build_geometry(s));
  for (double v : {0.1, 1.0, 4.0}) {
    const double e_pp = restitution_ode(0.5 * m.mass_kg, m.contact.k_grain, s.contact.gamma_n, v);
    const double e_pw = restitution_ode(m.mass_kg, m.contact.k_wall, s.contact.gamma_n, v);
    // at the paper's dt an impact at 4 m/s lasts ~160 steps; the first-order velocity lag of
    // the half-step damping shifts e by ~1e-3 there
    EXPECT_NEAR(head_on(s, v, false).restitution, e_pp, 2e-3) << "grain-grain v = " << v;
    EXPECT_NEAR(head_on(s, v, true).restitution, e_pw, 2e-3) << "grain-wall v = " << v;
    RecordProperty("e_pp_" + std::to_string(v), std::to_string(e_pp));
  }
}

// Oblique impact with friction on the floor: the tangential impulse never exceeds mu times the
// normal impulse; the spin follows the torque law I dw = -r J_t (n = +z); no energy is created.
TEST(Impact, ObliqueImpactFrictionBoundSpinAndEnergy) {
  for (double mu : {0.1, 0.3, 1.0}) {
    Scene s = test::free_space(1, 2e-8);
    s.contact.mu = mu;
    System sys = test::held_system(s);
    auto& g = sys.grains();
    const double r = s.particles.radius_m;
    g.x.row(0) << 0.0, 0.0, r + 1e-7;
    g.v.row(0) << 1.0, 0.0, -0.5;
    sys.refresh();
    const Material& m = sys.material();
    const double E0 = sys.kinetic_energy_grains();
    const Eigen::Vector3d p0(m.mass_kg * g.v(0, 0), 0, m.mass_kg * g.v(0, 2));
    double J_n = 0;
    bool touched = false;
    for (int k = 0; k < 10000000; ++k) {
      sys.step(false);
      const bool in = g.x(0, 2) < r;
      touched |= in;
      if (touched && !in) break;
    }
    ASSERT_TRUE(touched);
    J_n = m.mass_kg * g.v(0, 2) - p0.z();
    const double J_t = m.mass_kg * g.v(0, 0) - p0.x();
    EXPECT_GT(J_n, 0.0);
    EXPECT_LE(std::abs(J_t), mu * J_n * (1 + 1e-9)) << "mu = " << mu;
    EXPECT_LT(J_t, 0.0) << "friction opposes the sliding";
    // torque (-r e_z) x (F_t e_x) = -r F_t e_y, so I w_y = -r J_t (> 0: the grain starts rolling)
    EXPECT_NEAR(m.inertia_kg_m2 * g.w(0, 1), -r * J_t, 1e-9 * std::abs(r * J_t));
    EXPECT_LE(sys.kinetic_energy_grains(), E0 * (1 + 1e-12));
  }
}

}  // namespace
}  // namespace gds

namespace gds {
namespace {

// A grain falling head-on onto a fixed obstacle (radius 0.25r, R* = r R_o / (r + R_o)) bounces
// back with the Hertz contact time of that pair (damping and friction off).
TEST(Impact, GrainObstacleHertzContact) {
  Scene s = test::free_space(1, 2e-9);
  s.contact = {0.0, 0.0, 0.0};
  s.obstacles.layout = ObstacleLayout::list;
  s.obstacles.radius_m = 0.25 * 0.003;
  s.obstacles.list = {Obstacle{{0.0, 0.0, 0.05}, 0.25 * 0.003}};
  System sys = test::held_system(s);
  const double r = s.particles.radius_m, R = s.obstacles.radius_m, v = 1.0;
  sys.grains().x.row(0) << 0.0, 0.0, 0.05 + r + R + 1e-8;
  sys.grains().v.row(0) << 0.0, 0.0, -v;
  sys.refresh();
  ASSERT_EQ(list_of<Obstacles>(sys.near_lists().surfaces).size(), 1u) << "the grain next to the obstacle is listed";
  double t_in = -1, t_out = -1, amax = 0;
  for (long long k = 0; k < 10000000 && t_out < 0; ++k) {
    sys.step(false);
    const double a = r + R - (sys.grains().x(0, 2) - 0.05);
    if (a > 0 && t_in < 0) t_in = sys.time();
    if (a > 0) amax = std::max(amax, a);
    if (a <= 0 && t_in >= 0) t_out = sys.time();
  }
  const Material& m = sys.material();
  ASSERT_EQ(m.contact.k_obstacle.size(), 1u);
  EXPECT_NEAR(m.contact.k_obstacle[0] / hertz_stiffness(effective_modulus(2.03e11, 0.28, 2.03e11, 0.28), r * R / (r + R)), 1.0, 1e-12);
  EXPECT_NEAR((t_out - t_in) / hertz_time(m.mass_kg, m.contact.k_obstacle[0], v), 1.0, 2e-3);
  EXPECT_NEAR(amax / hertz_overlap(m.mass_kg, m.contact.k_obstacle[0], v), 1.0, 1e-4);
  EXPECT_NEAR(sys.grains().v(0, 2), v, 1e-6) << "elastic bounce";
}

}  // namespace
}  // namespace gds

namespace gds {
namespace {

namespace mm = model_md;

// §3 reference figures of the coefficient of restitution, through the full engine with the
// preset's contact law: grain-grain 0.923, 0.881, 0.848 and grain-wall (steel) 0.952, 0.925,
// 0.902 at 0.1, 1 and 4 m/s. The figures are rounded to three decimals (+-5e-4); the engine's
// integration error at dt = 1e-8 s with the second-order velocity estimate (>= 1400 steps per
// impact) is below 5e-5 (compare RestitutionMatchesViscoelasticHertz, 2e-3 at the paper's dt with
// first-order velocities): tolerance 5.5e-4. A damping constant taken from gamma_t instead moves
// e by more than 0.05.
TEST(Impact, RestitutionFiguresOfTheSpec) {
  Scene s = test::free_space(2, 1e-8);
  s.time.velocity_estimate = VelocityEstimate::predicted;
  const double v[3] = {0.1, 1.0, 4.0};
  const double e_pp[3] = {0.923, 0.881, 0.848};  // MODEL.md §3, particle-particle
  const double e_pw[3] = {0.952, 0.925, 0.902};  // MODEL.md §3, particle-wall ("about")
  for (int q = 0; q < 3; ++q) {
    const double pp = head_on(s, v[q], false).restitution, pw = head_on(s, v[q], true).restitution;
    EXPECT_NEAR(pp, e_pp[q], 5.5e-4) << "grain-grain v = " << v[q];
    EXPECT_NEAR(pw, e_pw[q], 5.5e-4) << "grain-wall v = " << v[q];
    RecordProperty("e_pp_" + std::to_string(q), std::to_string(pp));
    RecordProperty("e_pw_" + std::to_string(q), std::to_string(pw));
  }
}

// Reference integrator of the Hertz-Kuwabara-Kono impact of §3 (written for this test): the
// overlap a(t) of a body of effective mass m* on a stiffness k, m* a'' = -max(k a^{3/2} +
// gamma_n a' sqrt(a), 0), a(0) = 0, a'(0) = v, by RK4 with `steps` steps per Hertz time; returns
// the restitution -a'(t_c)/v and the contact time t_c (end of contact located by linear
// interpolation of a between the last two steps).
struct HkkImpact { double restitution, contact_time; };
HkkImpact hkk_impact(double m_eff, double k, double gamma, double v, double steps = 2e5) {
  const double tH = 3.2 * std::pow(m_eff * m_eff / (k * k * v), 0.2);  // > Hertz time, only sets h
  const double h = tH / steps;
  auto acc = [&](double a, double ad) { return a <= 0 ? 0.0 : -std::max(k * a * std::sqrt(a) + gamma * ad * std::sqrt(a), 0.0) / m_eff; };
  double a = 0, ad = v, t = 0;
  for (long long n = 0; n < 100 * static_cast<long long>(steps); ++n) {
    const double k1a = ad, k1v = acc(a, ad);
    const double k2a = ad + 0.5 * h * k1v, k2v = acc(a + 0.5 * h * k1a, ad + 0.5 * h * k1v);
    const double k3a = ad + 0.5 * h * k2v, k3v = acc(a + 0.5 * h * k2a, ad + 0.5 * h * k2v);
    const double k4a = ad + h * k3v, k4v = acc(a + h * k3a, ad + h * k3v);
    const double an = a + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a), adn = ad + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (an <= 0 && n > 10) return {-adn / v, t + h * a / (a - an)};
    a = an;
    ad = adn;
    t += h;
  }
  return {NAN, NAN};
}

// Walls of another material than the grains (aluminium-like: E = 7.0e10, nu = 0.33; §3: 1/E* =
// (1-nu_i^2)/E_i + (1-nu_j^2)/E_j, R* = r for a plane, R* = r R_o/(r + R_o) for an obstacle):
// k_wall and k_obstacle against the closed form; a grain-floor impact's contact time and
// restitution against the reference integration of the HKK law with that k (literal constants).
// The engine's contact time is resolved to a step (dt = 1e-8 s, < 1e-3 of t_c): tolerance 2 dt;
// restitution as in RestitutionFiguresOfTheSpec, 5e-5.
TEST(Impact, WallOfAnotherMaterialStiffnessContactTimeAndRestitution) {
  Scene s = test::free_space(1, 1e-8);
  s.time.velocity_estimate = VelocityEstimate::predicted;
  s.walls.youngs_modulus_Pa = 7.0e10;
  s.walls.poisson_ratio = 0.33;
  s.obstacles.layout = ObstacleLayout::list;
  s.obstacles.list = {Obstacle{{0.05, 0.05, 0.1}, 0.25 * mm::r}};
  const double Es = mm::E_star(mm::E, mm::nu, 7.0e10, 0.33);
  const double k_wall = mm::k_n(Es, mm::r), R_o = 0.25 * mm::r;
  const Material mat = derive_material(s, build_geometry(s));
  EXPECT_NEAR(mat.contact.k_wall / k_wall, 1.0, 1e-12) << "k_wall = 4/3 E* sqrt(r)";
  ASSERT_EQ(mat.contact.k_obstacle.size(), 1u);
  EXPECT_NEAR(mat.contact.k_obstacle[0] / mm::k_n(Es, mm::r * R_o / (mm::r + R_o)), 1.0, 1e-12);
  EXPECT_NEAR(mat.contact.k_grain / mm::k_grain(), 1.0, 1e-12) << "grain-grain contacts keep the grains' material";
  EXPECT_LT(k_wall, 0.6 * mm::k_wall()) << "the check needs a wall much softer than steel";
  for (double v : {0.1, 1.0, 4.0}) {
    const Impact im = head_on(s, v, true);
    const HkkImpact ref = hkk_impact(mm::mass(), k_wall, mm::gamma_n, v);
    EXPECT_NEAR(im.contact_time, ref.contact_time, 2e-8) << "v = " << v;
    EXPECT_NEAR(im.restitution, ref.restitution, 5e-5) << "v = " << v;
    RecordProperty("wall_tc_" + std::to_string(v), std::to_string(ref.contact_time));
    RecordProperty("wall_e_" + std::to_string(v), std::to_string(ref.restitution));
  }
}

}  // namespace
}  // namespace gds
