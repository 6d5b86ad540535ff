// A sphere sliding on a plane, through the full engine (System::step), against the closed forms
// of rigid-body mechanics with MODEL.md §3 friction: F_t = -min(gamma_t |v_t| sqrt(a), mu F_n) v_t/|v_t|,
// torque (-r n) x F_t, I = 2/5 m r^2. Every expected number is computed from the literals of
// MODEL.md (model_md.hpp), never from the engine's Material.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model_md.hpp"
#include "test_scenes.hpp"

namespace gds {
namespace {

namespace mm = model_md;

// Laws checked (sphere of radius r on the floor of a held cavity, gravity on, launched along +x
// with speed v0 and no spin, resting at its static overlap a0 = (m g / k_wall)^{2/3} so that
// F_n = m g from the first step on):
//  1. Coulomb sliding: v(t) = v0 - mu g t, omega_y(t) = +5 mu g t / (2 r) (sign: the torque
//     (-r e_z) x (-F e_x) = +r F e_y spins the sphere forward), while the slip
//     s = v_x - r omega_y = v0 - (7/2) mu g t is above v* = mu m g / (gamma_t sqrt(a0)).
//  2. The regularised (viscous) branch below v*: ds/dt = -(1/m + r^2/I) gamma_t sqrt(a0) s,
//     so the slip decays as exp(-t/tau), tau = 2 m / (7 gamma_t sqrt(a0)).
//  3. Rolling: the friction impulse J changes v by -J/m and the slip by -(7/2) J/m whatever the
//     force history, so once the slip has decayed v = 5 v0 / 7 (+ 2 s / 7) and omega = v / r.
//  4. Onset: the Coulomb phase ends at t1 = (v0 - v*)/(3.5 mu g) = t_roll - tau, where
//     t_roll = 2 v0 / (7 mu g) is the rolling time of the unregularised Coulomb law; at t_roll
//     the slip is v* / e.
TEST(Rolling, SlidingSphereRollsAtFiveSevenths) {
  Scene s = test::free_space(1, 1e-6);
  s.gravity_m_per_s2 = mm::g;
  System sys = test::held_system(s);
  auto& gr = sys.grains();
  const double r = mm::r, m = mm::mass(), g = mm::g, mu = mm::mu;
  const double a0 = std::pow(m * g / mm::k_wall(), 2.0 / 3.0);
  const double v0 = 0.2;
  const double v_star = mu * m * g / (mm::gamma_t * std::sqrt(a0));
  const double tau = 2.0 * m / (7.0 * mm::gamma_t * std::sqrt(a0));
  const double t1 = (v0 - v_star) / (3.5 * mu * g);
  const double t_roll = 2.0 * v0 / (7.0 * mu * g);
  ASSERT_GT(t1, 50 * tau) << "the Coulomb phase must dominate";
  const double z0 = r - a0;
  gr.x.row(0) << -0.05, 0.0, z0;
  gr.v.row(0) << v0, 0.0, 0.0;
  sys.refresh();
  const double dt = sys.dt();
  const long long n_end = std::llround((t1 + 40 * tau) / dt);
  std::vector<double> vx(n_end + 1), wy(n_end + 1);
  double max_dz = 0;
  for (long long k = 1; k <= n_end; ++k) {
    sys.step(false);
    vx[k] = gr.v(0, 0);
    wy[k] = gr.w(0, 1);
    max_dz = std::max(max_dz, std::abs(gr.x(0, 2) - z0));
  }
  auto slip = [&](long long k) { return vx[k] - r * wy[k]; };
  auto at = [&](double t) { return std::llround(t / dt); };
  RecordProperty("v_star_m_per_s", std::to_string(v_star));
  RecordProperty("tau_s", std::to_string(tau));

  // 1. Coulomb phase: a constant force is integrated exactly by velocity Verlet, so the closed
  //    forms hold to round-off (1e-9 relative over ~1e4 steps).
  for (double frac : {0.25, 0.5, 0.99}) {
    const long long k = at(frac * t1);
    const double t = k * dt;
    EXPECT_NEAR(vx[k] / (v0 - mu * g * t), 1.0, 1e-9) << "v(t) = v0 - mu g t at t = " << t;
    EXPECT_NEAR(wy[k] / (2.5 * mu * g * t / r), 1.0, 1e-9) << "omega_y(t) = 5 mu g t / (2 r) at t = " << t;
  }
  // 2. Viscous branch: the decay rate of the slip between t1 + 2 tau and t1 + 8 tau. The force
  //    uses a velocity estimate; dt / tau = 4.4e-3 bounds the rate error (first order), 1 %.
  {
    const long long ka = at(t1 + 2 * tau), kb = at(t1 + 8 * tau);
    ASSERT_GT(slip(kb), 0.0) << "the slip must decay without changing sign";
    const double rate = std::log(slip(ka) / slip(kb)) / ((kb - ka) * dt);
    EXPECT_NEAR(rate * tau, 1.0, 0.01) << "slip ~ exp(-t/tau), tau = 2m/(7 gamma_t sqrt a0) = " << tau << " s";
  }
  // 3. Rolling: after 40 tau the slip is below 1e-17 v*, so v = 5 v0/7 and r omega = v to round-off.
  EXPECT_NEAR(vx[n_end] / (5.0 * v0 / 7.0), 1.0, 1e-9) << "v = 5 v0 / 7 once rolling";
  EXPECT_NEAR(r * wy[n_end] / vx[n_end], 1.0, 1e-9) << "rolling without slipping: v = omega r";
  // 4. Onset: the slip at the Coulomb rolling time t_roll = t1 + tau is v*/e; the crossing of
  //    v* falls inside a step (dt / tau = 0.44 %) and the decay rate is good to 1 %: 2 %.
  EXPECT_NEAR(slip(at(t_roll)) / (v_star / std::exp(1.0)), 1.0, 0.02) << "t_roll = 2 v0/(7 mu g) = " << t_roll << " s";
  EXPECT_GT(slip(at(t1 - 5 * dt)), v_star) << "still sliding just before t1";
  // The normal force stays m g: the sphere does not move vertically beyond round-off.
  EXPECT_LT(max_dz, 1e-3 * a0);
}

}  // namespace
}  // namespace gds
