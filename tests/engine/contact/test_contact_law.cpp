// MODEL.md §3: the contact law in isolation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/contact/contact_law.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system.hpp"
#include "model_md.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

// §3 reference figures: k_n = 5.687e9 N/m^1.5 grain-grain and 8.043e9 grain-wall (steel walls
// share E and nu with the grains, R_wall = inf).
TEST(ContactLaw, ReferenceStiffnessesOfTheSpec) {
  const Scene s = preset_scene("flat");
  const Material m = derive_material(s, build_geometry(s));
  EXPECT_NEAR(m.contact.k_grain, 5.687e9, 0.0005e9);
  EXPECT_NEAR(m.contact.k_wall, 8.043e9, 0.0005e9);
  EXPECT_NEAR(m.mass_kg, 9.0817e-4, 0.00005e-4);  // §3: particle mass
}

// §3: Hertz contact time 2.87 (m*^2/(R* E*^2 v))^{1/5} = 1.86e-5 s at 1 m/s grain-grain.
TEST(ContactLaw, HertzContactTimeOfTheSpec) {
  const Scene s = preset_scene("flat");
  EXPECT_NEAR(contact_time(s, 1.0), 1.86e-5, 0.005e-5);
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


namespace mm = model_md;

// A unit normal and an orthogonal unit tangent for the law checks below (any direction works).
const Eigen::Vector3d kN = Eigen::Vector3d(1, 2, 2) / 3.0;
const Eigen::Vector3d kT = Eigen::Vector3d(2, -1, 0) / std::sqrt(5.0);

// §3 normal law F_n = k_n a^{3/2} - gamma_n v_n sqrt(a) (clamped at 0), with the preset's law
// (derive_material of the "flat" preset) against the literal gamma_n = 3.660e3 and k_n from the
// literal E, nu, r. The overlap 1e-7 m and speeds of order 1 m/s make the damping term the
// larger one, so a gamma_n taken from gamma_t (1.098e4) is off by a factor ~3.
TEST(ContactLaw, NormalForceWithTheLiteralDampingOfTheSpec) {
  const Scene s = preset_scene("flat");
  const Material mat = derive_material(s, build_geometry(s));
  EXPECT_NEAR(mat.contact.k_grain / mm::k_grain(), 1.0, 1e-12);
  EXPECT_NEAR(mat.contact.k_wall / mm::k_wall(), 1.0, 1e-12);
  for (double a : {1e-7, 1e-6})
    for (double vn : {-1.0, -0.1, 0.0, 0.01, 0.05}) {
      const double expected = std::max(mm::k_grain() * std::pow(a, 1.5) - mm::gamma_n * vn * std::sqrt(a), 0.0);
      const ContactForce c = evaluate_contact(mat.contact.law, mat.contact.k_grain, a, kN, vn * kN);
      EXPECT_NEAR(c.force.dot(kN), expected, 1e-12 * std::max(expected, 1e-3)) << "a = " << a << " v_n = " << vn;
      EXPECT_LT((c.force - c.force.dot(kN) * kN).norm(), 1e-14 * c.force.norm()) << "no tangential force without sliding";
      // §6: what the contact takes beyond the elastic part, gamma_n v_n^2 sqrt(a) unless clamped
      if (expected > 0) {
        EXPECT_NEAR(c.dissipation_W, mm::gamma_n * vn * vn * std::sqrt(a), 1e-12 * (1 + std::abs(expected * vn)));
      }
    }
  // the clamp: receding fast, the damping would pull; F_n = 0 instead
  const ContactForce c = evaluate_contact(mat.contact.law, mat.contact.k_grain, 1e-7, kN, 1.0 * kN);
  EXPECT_EQ(c.force.norm(), 0.0);
}

// §3 tangential law at small slip, the viscous branch: |F_t| = gamma_t |v_t| sqrt(a) when that
// is below mu F_n, and mu F_n (mu = 0.3) above; F_t opposes v_t. The crossover speed is
// v* = mu F_n / (gamma_t sqrt(a)); the law is checked at 1e-3 v*, 0.5 v*, 0.99 v*, 1.01 v*, 10 v*.
TEST(ContactLaw, ViscousBranchBelowTheCoulombCap) {
  const Scene s = preset_scene("flat");
  const Material mat = derive_material(s, build_geometry(s));
  for (double a : {1e-8, 1e-6}) {
    for (double vn : {0.0, -0.02}) {
      const double Fn = mm::k_grain() * std::pow(a, 1.5) - mm::gamma_n * vn * std::sqrt(a);
      const double v_star = mm::mu * Fn / (mm::gamma_t * std::sqrt(a));
      for (double x : {1e-3, 0.5, 0.99, 1.01, 10.0}) {
        const double vt = x * v_star;
        const ContactForce c = evaluate_contact(mat.contact.law, mat.contact.k_grain, a, kN, vn * kN + vt * kT);
        const double expected = x < 1 ? mm::gamma_t * vt * std::sqrt(a) : mm::mu * Fn;
        EXPECT_NEAR(c.tangential.dot(kT), -expected, 1e-12 * expected) << "a = " << a << " v_t = " << x << " v*";
        EXPECT_NEAR((c.tangential + expected * kT).norm(), 0.0, 1e-12 * expected) << "F_t is antiparallel to v_t";
        EXPECT_NEAR(c.force.dot(kN), Fn, 1e-12 * Fn);
        // §6: friction dissipates |F_t| |v_t| on top of the normal damping
        EXPECT_NEAR(c.dissipation_W, mm::gamma_n * vn * vn * std::sqrt(a) + expected * vt, 1e-12 * (Fn * (vt + std::abs(vn))));
      }
    }
  }
}

// The same laws evaluated by the engine's force loop (System::refresh) for two touching grains
// with translation and spin: contact-point velocities v_c = v + w x (x_c - x), x_c = x_i - r n
// on grain i and x_j + r n on grain j (§3: "relative velocity of the contact points, rotation
// included"); force F on i, -F on j; torque (-r n) x F_t on i and (-r n) x F_t on j (Newton's
// third law with the contact point of j on the other side). The spin dominates the sliding
// velocity, so a sign error in the lever arm reverses F_t.
TEST(ContactLaw, GrainPairForceAndTorqueThroughTheForceLoop) {
  Scene s = test::free_space(2);
  System sys = test::held_system(s);
  auto& g = sys.grains();
  const double r = mm::r;
  std::vector<double> branch;  // |F_t| / (mu F_n) per case: < 1 viscous, 1 Coulomb
  for (double a : {2e-8, 2e-6}) {
    const Eigen::Vector3d xi(0.001, 0.0, 0.1), n = Eigen::Vector3d(-3, 1, 2).normalized();
    const Eigen::Vector3d xj = xi - (2 * r - a) * n;
    const Eigen::Vector3d vi(0.02, -0.01, 0.005), vj(-0.01, 0.0, 0.003), wi(30, -10, 20), wj(-5, 25, 10);
    g.x.row(0) << xi.x(), xi.y(), xi.z();
    g.x.row(1) << xj.x(), xj.y(), xj.z();
    g.v.row(0) << vi.x(), vi.y(), vi.z();
    g.v.row(1) << vj.x(), vj.y(), vj.z();
    g.w.row(0) << wi.x(), wi.y(), wi.z();
    g.w.row(1) << wj.x(), wj.y(), wj.z();
    sys.refresh();
    const Eigen::Vector3d vci = vi + wi.cross(-r * n), vcj = vj + wj.cross(r * n), v = vci - vcj;
    const double v_n = v.dot(n);
    const Eigen::Vector3d v_t = v - v_n * n;
    const double Fn = std::max(mm::k_grain() * std::pow(a, 1.5) - mm::gamma_n * v_n * std::sqrt(a), 0.0);
    const double Ft = std::min(mm::gamma_t * v_t.norm() * std::sqrt(a), mm::mu * Fn);
    const Eigen::Vector3d F_t = -Ft * v_t.normalized(), F = Fn * n + F_t;
    const Eigen::Vector3d tau_i = (-r * n).cross(F_t), tau_j = (r * n).cross(-F_t);
    const double scale = F.norm();
    EXPECT_LT((row3(g.f, 0) - F).norm(), 1e-9 * scale) << "a = " << a << ": " << row3(g.f, 0).transpose() << " vs " << F.transpose();
    EXPECT_LT((row3(g.f, 1) + F).norm(), 1e-9 * scale);
    EXPECT_LT((row3(g.tau, 0) - tau_i).norm(), 1e-9 * r * scale) << row3(g.tau, 0).transpose() << " vs " << tau_i.transpose();
    EXPECT_LT((row3(g.tau, 1) - tau_j).norm(), 1e-9 * r * scale);
    branch.push_back(Ft / (mm::mu * Fn));
  }
  EXPECT_EQ(branch[0], 1.0) << "a = 2e-8: Coulomb branch";
  EXPECT_LT(branch[1], 0.9) << "a = 2e-6: viscous branch";
}

// One grain against the floor and against the x+ wall of a cavity whose walls are of another
// material (E = 7.0e10, nu = 0.33): k_wall = 4/3 E* sqrt(r) with 1/E* = (1-nu^2)/E + (1-nu_w^2)/E_w;
// the contact point x - r n moves with v + w x (-r n), the wall's is at rest (held cavity).
TEST(ContactLaw, GrainWallForceAndTorqueThroughTheForceLoop) {
  Scene s = test::free_space(1);
  s.walls.youngs_modulus_Pa = 7.0e10;
  s.walls.poisson_ratio = 0.33;
  s.box.side_m = 0.05;
  const double r = mm::r, k = mm::k_n(mm::E_star(mm::E, mm::nu, 7.0e10, 0.33), r);
  System sys = test::held_system(s);
  EXPECT_NEAR(sys.material().contact.k_wall / k, 1.0, 1e-12);
  auto& g = sys.grains();
  struct Case { Eigen::Vector3d x, n; };
  const double a = 1e-7;
  for (const Case& c : {Case{{0.001, -0.002, r - a}, {0, 0, 1}}, Case{{0.025 - r + a, 0.003, 0.02}, {-1, 0, 0}}}) {
    const Eigen::Vector3d v(0.003, -0.002, -0.004), w(-2.0, 3.0, 1.5);
    g.x.row(0) << c.x.x(), c.x.y(), c.x.z();
    g.v.row(0) << v.x(), v.y(), v.z();
    g.w.row(0) << w.x(), w.y(), w.z();
    sys.refresh();
    const Eigen::Vector3d vc = v + w.cross(-r * c.n);
    const double v_n = vc.dot(c.n);
    const Eigen::Vector3d v_t = vc - v_n * c.n;
    const double Fn = std::max(k * std::pow(a, 1.5) - mm::gamma_n * v_n * std::sqrt(a), 0.0);
    const double Ft = std::min(mm::gamma_t * v_t.norm() * std::sqrt(a), mm::mu * Fn);
    const Eigen::Vector3d F_t = -Ft * v_t.normalized(), F = Fn * c.n + F_t;
    EXPECT_LT((row3(g.f, 0) - F).norm(), 1e-9 * F.norm()) << row3(g.f, 0).transpose() << " vs " << F.transpose();
    EXPECT_LT((row3(g.tau, 0) - (-r * c.n).cross(F_t)).norm(), 1e-9 * r * F.norm());
    EXPECT_GT(Ft, 0.1 * mm::mu * Fn) << "the check needs a real tangential force";
  }
}

}  // namespace
}  // namespace gds
