// Newton's third law: grain-grain contacts conserve momentum; the force of the grains on the
// cavity, F_part, is exactly what changes the grains' momentum (MODEL.md §1, issue test 3).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/placement.hpp"
#include "engine/rng.hpp"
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
    for (int i : sys.lists().wall[w]) ADD_FAILURE() << "grain " << i << " near a wall: the test is not wall-free";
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

}  // namespace
}  // namespace gds
