// Newton's third law: grain-grain contacts conserve momentum; the force of the grains on the
// cavity, F_part, is exactly what changes the grains' momentum (MODEL.md §1, issue test 3).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/system/placement.hpp"
#include "engine/common/rng.hpp"
#include "model_md.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

// A cloud of 40 grains collapsing onto itself in free space: many grain-grain contacts, none
// with a wall. Total linear momentum is conserved to round-off.
TEST(Momentum, ConservedInGrainGrainContacts) {
  Scene s = test::free_space(40, 2e-8);
  System sys = test::held_system(s);
  auto& g = sys.grains();
  Rng rng(7, 1);
  const double r = s.particles.radius_m;
  int placed = 0;
  while (placed < 40) {  // random non-overlapping cloud in a 12r cube at the box centre
    Eigen::Vector3d p(rng.uniform(-6 * r, 6 * r), rng.uniform(-6 * r, 6 * r), 0.1 + rng.uniform(-6 * r, 6 * r));
    bool ok = true;
    for (int j = 0; j < placed; ++j) ok &= (p - row3(g.x, j)).norm() > 2.05 * r;
    if (!ok) continue;
    g.x.row(placed) << p.x(), p.y(), p.z();
    g.v.row(placed) << -p.x() * 100 + rng.uniform(-0.1, 0.1), -p.y() * 100, -(p.z() - 0.1) * 100;  // inward
    g.w.row(placed) << rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50);
    ++placed;
  }
  sys.refresh();
  const Eigen::Vector3d P0 = g.v.colwise().sum().matrix().transpose();
  double scale = g.v.abs().sum();
  long long contacts_seen = 0;
  for (int k = 0; k < 200000; ++k) {
    sys.step(false);
    if (sys.forces().max_overlap_m > 0) ++contacts_seen;
  }
  ASSERT_GT(contacts_seen, 1000) << "the cloud must actually collide";
  for (int w = 0; w < kWallCount; ++w)
    for (int i : list_of<BoxWalls>(sys.lists().surfaces)[w]) ADD_FAILURE() << "grain " << i << " near a wall: the test is not wall-free";
  const Eigen::Vector3d P1 = g.v.colwise().sum().matrix().transpose();
  EXPECT_LT((P1 - P0).norm(), 1e-12 * scale);
}

// In a driven cavity (prescribed motion, gravity on, 60 grains), the grains' vertical momentum
// changes only through F_part and their weight: with the trapezoidal kicks of velocity Verlet,
// P_z(n+1) - P_z(n) = -dt/2 (F_part(n) + F_part(n+1)) - m_p g dt, exactly up to round-off.
TEST(Momentum, FpartIsTheRateOfChangeOfGrainMomentumPlusWeight) {
  Scene s = preset_scene("flat");
  s.particles.count = 60;
  s.drive.mode = DriveMode::prescribed;
  s.drive.amplitude_m = 3 * 9.8 / std::pow(2 * M_PI * 15, 2);  // Gamma = 3: grains fly
  s.time.dt_s = 2e-7;
  const SettledState st = settle(s, false);
  System sys(s);
  sys.set_motion(CavityMotion::prescribed);
  sys.cavity() = {s.drive.amplitude_m, 0, 0};
  load_settled(sys, st);
  sys.refresh();
  const double m = sys.material().mass_kg, g = s.gravity_m_per_s2, dt = sys.dt();
  const double P0 = m * sys.grains().v.col(2).sum();
  double impulse = 0, abs_impulse = 0, Fprev = sys.forces().F_part, Fmax = 0;
  const long long steps = std::llround(0.1 / dt);
  for (long long k = 0; k < steps; ++k) {
    sys.step(false);
    const double F = sys.forces().F_part;
    impulse += 0.5 * dt * (Fprev + F);
    abs_impulse += 0.5 * dt * (std::abs(Fprev) + std::abs(F));
    Fmax = std::max(Fmax, std::abs(F));
    Fprev = F;
  }
  const double P1 = m * sys.grains().v.col(2).sum();
  const double m_p = m * s.particles.count;
  EXPECT_GT(Fmax, 3 * m_p * g) << "the grains must collide with the cavity, not just rest on it";
  EXPECT_NEAR(P1 - P0, -impulse - m_p * g * steps * dt, 1e-9 * abs_impulse);
}


// Angular momentum of a free cloud (no walls, gravity off), L = sum m (x - c) x v + I w about a
// fixed point c, with I = 2/5 m r^2 from the formula (model_md.hpp).
// Law: a grain pair in contact (n from j to i, |x_i - x_j| = 2r - a) exchanges F = F_n n + F_t
// (on i; -F on j). The orbital part changes at (x_i - x_j) x F = (2r - a) n x F_t; the spins at
// tau_i + tau_j = 2 (-r n) x F_t (§3: lever arm r, not the distance to the contact plane r - a/2).
// So dL/dt = sum_contacts (2r - a - 2r) n x F_t = -sum a n x F_t, and |dL/dt| <= sum a |F_t|
// (F_t is orthogonal to n). Velocity Verlet changes L over a step by exactly dt/2 (G_n + G_{n+1})
// with G = sum x x f + tau, so over the run
//     Delta L = sum_steps dt/2 (G_n + G_{n+1}),   |Delta L| <= B = sum_steps dt/2 (b_n + b_{n+1}),
// G = -sum a n x F_t and b = sum a |F_t|, which the test evaluates from the state after each step
// with its own implementation of the §3 law (the engine's forces use a velocity estimate within
// the step instead of the end-of-step velocities: the difference is O(dt^2) per step, measured
// 1e-5 of B; asserted to 1e-3 of B).
// A lever arm of the wrong sign in the contact velocity and the torque gives dL/dt = sum (4r - a)
// n x F_t instead, ~4r/a ~ 1e3 times the bound; I = 2/3 m r^2 in the engine leaves 40 % of the
// torque impulse unbalanced, ~2r/a times the bound.
TEST(Momentum, AngularMomentumChangesOnlyThroughTheOverlapInTheLeverArm) {
  namespace mm = model_md;
  const int n = 40;
  Scene s = test::free_space(n, 5e-8);
  System sys = test::held_system(s);
  auto& g = sys.grains();
  Rng rng(11, 3);
  const double r = mm::r, m = mm::mass(), I = mm::inertia();
  const Eigen::Vector3d c(0, 0, 0.1);
  int placed = 0;
  while (placed < n) {  // random non-overlapping cloud in a 12r cube around c, collapsing inward
    const Eigen::Vector3d p = c + Eigen::Vector3d(rng.uniform(-6 * r, 6 * r), rng.uniform(-6 * r, 6 * r), rng.uniform(-6 * r, 6 * r));
    bool ok = true;
    for (int j = 0; j < placed; ++j) ok &= (p - row3(g.x, j)).norm() > 2.05 * r;
    if (!ok) continue;
    const Eigen::Vector3d d = p - c;
    g.x.row(placed) << p.x(), p.y(), p.z();
    g.v.row(placed) << -d.x() * 100 + rng.uniform(-0.3, 0.3), -d.y() * 100 + rng.uniform(-0.3, 0.3), -d.z() * 100;
    g.w.row(placed) << rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(-200, 200);
    ++placed;
  }
  auto L = [&](double* scale) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    *scale = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d orb = m * (row3(g.x, i) - c).cross(row3(g.v, i)), spin = I * row3(g.w, i);
      sum += orb + spin;
      *scale += orb.norm() + spin.norm();
    }
    return sum;
  };
  // G = -sum a n x F_t and b = sum a |F_t| over the touching pairs, §3 law with literal constants.
  auto lever_terms = [&](Eigen::Vector3d& G, double& b) {
    G.setZero();
    b = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const Eigen::Vector3d d = row3(g.x, i) - row3(g.x, j);
        const double dist = d.norm(), a = 2 * r - dist;
        if (a <= 0) continue;
        const Eigen::Vector3d nrm = d / dist;
        const Eigen::Vector3d v = row3(g.v, i) + row3(g.w, i).cross(-r * nrm) - row3(g.v, j) - row3(g.w, j).cross(r * nrm);
        const double v_n = v.dot(nrm);
        const Eigen::Vector3d v_t = v - v_n * nrm;
        const double Fn = std::max(mm::k_grain() * a * std::sqrt(a) - mm::gamma_n * v_n * std::sqrt(a), 0.0);
        const double Ft = std::min(mm::gamma_t * v_t.norm() * std::sqrt(a), mm::mu * Fn);
        if (Ft == 0) continue;
        const Eigen::Vector3d F_t = -Ft * v_t.normalized();
        G += -a * nrm.cross(F_t);
        b += a * Ft;
      }
  };
  sys.refresh();
  double S0 = 0, S1 = 0;
  const Eigen::Vector3d L0 = L(&S0);
  Eigen::Vector3d G_prev, G_next, dL_pred = Eigen::Vector3d::Zero();
  double b_prev = 0, b_next = 0, B = 0, torque_impulse = 0;
  lever_terms(G_prev, b_prev);
  const double h = 0.5 * sys.dt();
  long long contact_steps = 0;
  for (int k = 0; k < 80000; ++k) {
    sys.step(false);
    lever_terms(G_next, b_next);
    dL_pred += h * (G_prev + G_next);
    B += h * (b_prev + b_next);
    torque_impulse += sys.dt() * g.tau.matrix().rowwise().norm().sum();
    if (b_next > 0) ++contact_steps;
    G_prev = G_next;
    b_prev = b_next;
  }
  ASSERT_GT(contact_steps, 10000) << "the cloud must actually collide";
  for (int w = 0; w < kWallCount; ++w)
    for (int i : list_of<BoxWalls>(sys.lists().surfaces)[w]) ADD_FAILURE() << "grain " << i << " near a wall: the test is not wall-free";
  const Eigen::Vector3d dL = L(&S1) - L0;
  const double roundoff = 1e-13 * std::max(S0, S1);
  RecordProperty("dL_over_bound", std::to_string(dL.norm() / B));
  RecordProperty("spin_impulse_over_bound", std::to_string(torque_impulse / B));
  RecordProperty("dL_minus_predicted_over_bound", std::to_string((dL - dL_pred).norm() / B));
  // sensitivity: L does change (far above round-off), and a lever arm 2r instead of a would
  // change it by the spin impulse, ~1e3 times more
  EXPECT_GT(dL.norm(), 1e3 * roundoff) << "the lever-arm change must be measurable";
  EXPECT_GT(torque_impulse, 100 * B);
  EXPECT_LE(dL.norm(), B * (1 + 1e-2) + roundoff) << "|dL| = " << dL.norm() << " bound sum dt a|F_t| = " << B;
  EXPECT_LT((dL - dL_pred).norm(), 1e-3 * B + roundoff)
      << "dL = " << dL.transpose() << " vs -sum dt a n x F_t = " << dL_pred.transpose() << " (bound " << B << ")";
}

}  // namespace
}  // namespace gds
