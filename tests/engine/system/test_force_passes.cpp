// The force loops of System (engine/system/system.cpp) are written for speed: the contact law runs in
// passes over arrays, on all near pairs or on the compacted touching ones. What they compute is
// fixed by MODEL.md §3 and by the order of the sums: each touching pair and each grain-surface
// contact evaluated with the law (evaluate_contact), the forces added grain by grain in list
// order. This checks, bit for bit, that both pair passes give exactly what a plain loop over the
// lists with evaluate_contact gives, in a dense, randomly moving packing that touches every kind
// of surface (walls, cone, obstacles). And the same for the integration: steps that leave the
// grains' second half kick to the next step's first pass give the bits of complete steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "engine/contact/contact_law.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/surfaces/surfaces.hpp"
#include "engine/system/system.hpp"

namespace gds {
namespace {

// The reference: one contact at a time, in the order of the near lists, with Eigen vectors.
struct Reference {
  SoA3 f, tau;
  double F_part = 0, D = 0, amax = 0;
  long long touching = 0;
};

Reference reference_forces(const System& sys) {
  const auto& g = sys.grains();
  const auto& L = sys.near_lists();
  const Material& m = sys.material();
  const double r = m.radius_m, zc = sys.cavity().z, zdot = sys.cavity().zdot;
  Reference out;
  out.f.setZero(g.size(), 3);
  out.tau.setZero(g.size(), 3);
  for (std::size_t q = 0; q < L.pair_count(); ++q) {
    const int i = L.pair_i[q], j = L.pair_j[q];
    const Eigen::Vector3d d = row3(g.x, i) - row3(g.x, j);
    if (!(d.squaredNorm() < 4 * r * r)) continue;
    ++out.touching;
    const double dist = std::sqrt(d.squaredNorm());
    const Eigen::Vector3d n = d * (1.0 / dist);
    const Eigen::Vector3d v = row3(g.v, i) - row3(g.v, j) - r * (row3(g.w, i) + row3(g.w, j)).cross(n);
    const ContactForce c = evaluate_contact(m.contact.law, m.contact.k_grain, 2 * r - dist, n, v);
    add_row3(out.f, i, c.force);
    add_row3(out.f, j, -c.force);
    const Eigen::Vector3d t = (-r * n).cross(c.tangential);
    add_row3(out.tau, i, t);
    add_row3(out.tau, j, t);
    out.D += c.dissipation_W;
    out.amax = std::max(out.amax, 2 * r - dist);
  }
  auto surface = [&](int i, double a, const Eigen::Vector3d& n, double k, double& Fz, double& D) {
    if (a <= 0) return;
    Eigen::Vector3d v = row3(g.v, i) - r * row3(g.w, i).cross(n);
    v.z() -= zdot;
    const ContactForce c = evaluate_contact(m.contact.law, k, a, n, v);
    add_row3(out.f, i, c.force);
    add_row3(out.tau, i, (-r * n).cross(c.tangential));
    Fz -= c.force.z();
    D += c.dissipation_W;
    out.amax = std::max(out.amax, a);
  };
  const auto planes = box_planes(sys.geometry());
  for (int w = 0; w < kWallCount; ++w) {
    double Fz = 0, D = 0;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    n[planes[w].axis] = planes[w].sign;
    for (const int i : list_of<BoxWalls>(L.surfaces)[w]) surface(i, planes[w].overlap(g.x(i, 0), g.x(i, 1), g.x(i, 2) - zc, r), n, m.contact.k_wall, Fz, D);
    out.F_part += Fz;
    out.D += D;
  }
  double Fz = 0, D = 0;
  for (const int i : list_of<ConeWall>(L.surfaces)) {
    Eigen::Vector3d n;
    const double a = ConeSurface{sys.geometry().cone}.overlap(g.x(i, 0), g.x(i, 1), g.x(i, 2) - zc, r, n);
    surface(i, a, n, m.contact.k_wall, Fz, D);
  }
  out.F_part += Fz;
  out.D += D;
  Fz = D = 0;
  for (const auto& [i, o] : list_of<Obstacles>(L.surfaces)) {
    Eigen::Vector3d n;
    const double a = SphereSurface{sys.geometry().obstacles[o]}.overlap(g.x(i, 0), g.x(i, 1), g.x(i, 2) - zc, r, n);
    surface(i, a, n, m.contact.k_obstacle[o], Fz, D);
  }
  out.F_part += Fz;
  out.D += D;
  return out;
}

bool same_bits(const SoA3& a, const SoA3& b) {
  return a.rows() == b.rows() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// A packing squeezed to overlaps of up to ~1e-3 r, with random velocities and spins, in a cavity
// with a cone and two obstacles: every kind of contact, most pairs touching.
System dense_system(std::uint64_t seed) {
  Scene s = preset_scene("flat");
  s.particles.count = 120;
  s.cone.enabled = true;
  s.cone.height_m = 2 * s.particles.radius_m;
  s.cone.diameter_m = 4 * s.particles.radius_m;
  s.obstacles.layout = ObstacleLayout::list;
  s.obstacles.radius_m = 0.5 * s.particles.radius_m;
  const double r0 = s.particles.radius_m, pitch = 1.9995 * r0;
  s.box.side_m = 4 * pitch + 2 * 0.9999 * r0;  // five grains per row, pressed against both walls
  const double hs = 0.5 * s.box.side_m;
  s.obstacles.list = {{{hs - 1.5 * s.particles.radius_m, 0.0, 8 * s.particles.radius_m}, 0.0},
                      {{0.0, -hs + 1.5 * s.particles.radius_m, 10 * s.particles.radius_m}, 0.0}};
  System sys(s);
  const double r = r0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-2e-4 * r, 2e-4 * r), vel(-0.3, 0.3), spin(-200.0, 200.0);
  auto& g = sys.grains();
  // a 5 x 5 lattice per layer, touching the side walls, from the floor up (the lowest layer
  // sits on the cone, two layers overlap the obstacles)
  int k = 0;
  for (int layer = 0; k < g.size(); ++layer)
    for (int a = 0; a < 5 && k < g.size(); ++a)
      for (int b = 0; b < 5 && k < g.size(); ++b, ++k) {
        g.x(k, 0) = -hs + 0.9999 * r + a * pitch + jitter(rng);
        g.x(k, 1) = -hs + 0.9999 * r + b * pitch + jitter(rng);
        g.x(k, 2) = 0.9999 * r + layer * pitch + jitter(rng);
        for (int c = 0; c < 3; ++c) {
          g.v(k, c) = vel(rng);
          g.w(k, c) = spin(rng);
        }
      }
  sys.set_motion(CavityMotion::prescribed);
  sys.refresh();
  return sys;
}

TEST(ForcePasses, BothPairPassesEqualThePlainLoopBitForBit) {
  if (!System::block_rows_supported()) std::cout << "note: this CPU has no AVX-512F; GrainSums::block_rows ran as blocks\n";
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    System sys = dense_system(seed);
    const Reference ref = reference_forces(sys);
    ASSERT_GT(ref.touching, 100) << "the packing must be dense for the check to mean anything";
    ASSERT_FALSE(list_of<ConeWall>(sys.near_lists().surfaces).empty());
    ASSERT_FALSE(list_of<Obstacles>(sys.near_lists().surfaces).empty());
    for (const auto pass : {System::PairPass::all_near, System::PairPass::touching_only, System::PairPass::adaptive})
      for (const auto sums : {System::GrainSums::arrays, System::GrainSums::blocks, System::GrainSums::block_rows,
                              System::GrainSums::adaptive}) {
        sys.set_pair_pass(pass);
        sys.set_grain_sums(sums);
        sys.evaluate_forces();
        const std::string where = "seed " + std::to_string(seed) + ", pass " + std::to_string(static_cast<int>(pass)) +
                                  ", sums " + std::to_string(static_cast<int>(sums));
        EXPECT_TRUE(same_bits(sys.grains().f, ref.f)) << where;
        EXPECT_TRUE(same_bits(sys.grains().tau, ref.tau)) << where;
        EXPECT_EQ(sys.forces().F_part, ref.F_part) << where;
        EXPECT_EQ(sys.forces().dissipation_W, ref.D) << where;
        EXPECT_EQ(sys.forces().max_overlap_m, ref.amax) << where;
      }
  }
}

// Pass 1 compacts the near pairs that touch (sixteen at a time from the stored squares, then eight
// at a time from the position rows, where the CPU has AVX-512F). In the
// dense packing above nearly all touch; here the grains are shaken apart until only part of the
// near pairs touch, as in a fluidised bed, so that the compaction drops pairs everywhere in its
// blocks, and the packing is cut to a pair count that leaves a partial last block. The touching-
// only pass must still give the plain loop's forces bit for bit.
TEST(ForcePasses, TouchingPairsFoundWhereOnlySomeCandidatesTouch) {
  int partial_blocks = 0;
  for (std::uint64_t seed : {21u, 22u, 23u, 24u}) {
    System sys = dense_system(seed);
    auto& g = sys.grains();
    const double r = sys.material().radius_m;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> shake(-0.012 * r, 0.012 * r);
    for (int k = 0; k < g.size(); ++k)
      for (int c = 0; c < 3; ++c) g.x(k, c) += shake(rng);
    sys.refresh();
    const Reference ref = reference_forces(sys);
    const auto pairs = static_cast<long long>(sys.near_lists().pair_count());
    ASSERT_GT(ref.touching, pairs / 5) << "seed " << seed;
    ASSERT_LT(ref.touching, 4 * pairs / 5) << "seed " << seed;
    partial_blocks += pairs % 8 != 0 ? 1 : 0;
    sys.set_pair_pass(System::PairPass::touching_only);
    for (const auto sums : {System::GrainSums::arrays, System::GrainSums::block_rows}) {
      sys.set_grain_sums(sums);
      sys.evaluate_forces();
      EXPECT_TRUE(same_bits(sys.grains().f, ref.f)) << "seed " << seed;
      EXPECT_TRUE(same_bits(sys.grains().tau, ref.tau)) << "seed " << seed;
      EXPECT_EQ(sys.forces().dissipation_W, ref.D) << "seed " << seed;
      EXPECT_EQ(sys.forces().max_overlap_m, ref.amax) << "seed " << seed;
    }
  }
  EXPECT_GT(partial_blocks, 0) << "no seed left a partial block of eight pairs";
}

// Pass 1 tests the distance only of the near pairs that were closer than 2r + 2 near_bound().pair at
// the refine (no pair's distance has changed by more than twice that since, eq. 8). That must drop
// no pair that touches now: between refines, grains close their gaps and new contacts form; at every
// step the forces must equal the plain loop's over the whole near lists, bit for bit. (Taking
// 1 near_bound().pair instead of 2 fails this test.)
TEST(ForcePasses, PassOneMissesNoContactThatFormsBetweenRefines) {
  // 120 grains in rows of five pressed between the side walls of a plain cavity, the layers 9 um
  // apart, sent at each other at up to 0.5 m/s: layers collide tens of steps in.
  Scene s = preset_scene("flat");
  s.particles.count = 120;
  const double r = s.particles.radius_m, pitch = 1.9995 * r;
  s.box.side_m = 4 * pitch + 2 * 0.9999 * r;
  s.drive.amplitude_m = 0;  // the cavity held at z = 0
  const double hs = 0.5 * s.box.side_m;
  System sys(s);
  auto& g = sys.grains();
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> vel(-0.5, 0.5);
  for (int k = 0; k < g.size(); ++k) {
    const int layer = k / 25, a = (k % 25) / 5, b = k % 5;
    g.x(k, 0) = -hs + 0.9999 * r + a * pitch;
    g.x(k, 1) = -hs + 0.9999 * r + b * pitch;
    g.x(k, 2) = 1.0001 * r + layer * 2.003 * r;
    for (int c = 0; c < 3; ++c) g.v(k, c) = vel(rng);
  }
  sys.set_motion(CavityMotion::prescribed);
  sys.refresh();
  sys.set_pair_pass(System::PairPass::touching_only);
  int formed = 0, refines_seen = 0;
  double last_bound = 0;
  for (int k = 0; k < 400; ++k) {
    sys.step(true);
    sys.evaluate_forces();
    const Reference ref = reference_forces(sys);
    ASSERT_TRUE(same_bits(sys.grains().f, ref.f)) << "step " << k;
    ASSERT_TRUE(same_bits(sys.grains().tau, ref.tau)) << "step " << k;
    const auto& L = sys.near_lists();
    ASSERT_EQ(L.pair_d2.size(), L.pair_count());
    if (sys.near_bound().pair < last_bound) ++refines_seen;  // the bound starts again from 0 at a refine
    last_bound = sys.near_bound().pair;
    for (std::size_t q = 0; q < L.pair_count(); ++q) {  // contacts that did not exist at the refine
      const Eigen::Vector3d d = row3(sys.grains().x, L.pair_i[q]) - row3(sys.grains().x, L.pair_j[q]);
      formed += d.squaredNorm() < 4 * r * r && !(L.pair_d2[q] < 4 * r * r) ? 1 : 0;
    }
  }
  EXPECT_GT(formed, 100) << "no contact formed between refines: the test checks nothing";
  EXPECT_GT(refines_seen, 5);
  std::cout << "contacts formed between refines, summed over the steps: " << formed << "; refines " << refines_seen << "\n";
}

// step_leaving_kick defers the grains' second half kick into the next step's first sweep of
// the arrays (MODEL.md §4: the two half kicks with the same forces, in their order). Whatever
// reads the grains in between, and a copy taken while the kick is pending (a twin), must see
// exactly what complete steps give: both velocity estimates, bit for bit.
TEST(ForcePasses, StepsLeavingTheirKickEqualCompleteStepsBitForBit) {
  for (const VelocityEstimate est : {VelocityEstimate::predicted, VelocityEstimate::half_step}) {
    System whole = dense_system(11);
    Scene s = whole.scene();
    s.time.velocity_estimate = est;
    System a(s), b(s);
    a.grains() = whole.grains();
    a.set_motion(CavityMotion::prescribed);
    a.refresh();
    b = a;
    std::unique_ptr<System> copy;
    for (int k = 1; k <= 300; ++k) {
      a.step(true);
      b.step_leaving_kick(true);
      if (k == 150) copy = std::make_unique<System>(b);  // copied with its kick pending
      if (copy && k > 150) copy->step_leaving_kick(true);
      if (k % 37 == 0) {  // a read in between completes the kick; the next step then has none pending
        EXPECT_TRUE(same_bits(a.grains().v, b.grains().v)) << "step " << k;
        EXPECT_EQ(a.kinetic_energy_grains(), b.kinetic_energy_grains()) << "step " << k;
      }
    }
    for (const System* c : {&b, copy.get()}) {
      const auto &ga = a.grains(), &gc = c->grains();
      EXPECT_TRUE(same_bits(ga.x, gc.x) && same_bits(ga.v, gc.v) && same_bits(ga.w, gc.w));
      EXPECT_TRUE(same_bits(ga.f, gc.f) && same_bits(ga.tau, gc.tau));
      EXPECT_EQ(a.energy().dissipated, c->energy().dissipated);
      EXPECT_EQ(a.device_energy(), c->device_energy());
    }
    EXPECT_GT(a.forces().max_overlap_m, 0) << "the packing must stay in contact";
  }
}

// The neighbour lists' displacement bounds (eq. 8) grow each step from the half-step velocities
// (MODEL.md §4: v + h f/m - h g e_z): the surfaces' by dt times the largest grain speed relative to
// the cavity's z' at the step's start, plus dt times the change of the prescribed z' in the step;
// the pairs' by dt sqrt(max (v_x^2 + v_y^2) + ((max v_z - min v_z) / 2)^2), the largest speed
// relative to the grains' mid vertical velocity. The first sweep finds them on the way (folded
// into the vertical sweep where the CPU has AVX-512F). Checked exactly against the extents taken
// here from the state before the step, in a dense packing with random velocities, a quarter period
// into the drive (the cavity at its fastest), over the steps that rebuild no list.
TEST(ForcePasses, DisplacementBoundsGrowByTheHalfStepSpeeds) {
  System sys = dense_system(5);
  sys.set_clock(0.25 / sys.scene().drive.frequency_Hz, 0);
  sys.refresh();
  ASSERT_GT(std::abs(sys.cavity().zdot), 0.05);
  const double dt = sys.dt(), h = 0.5 * dt, g = sys.scene().gravity_m_per_s2;
  const double kv = h * (1.0 / sys.material().mass_kg);
  int checked = 0;
  for (int k = 0; k < 40; ++k) {
    const GrainState before = sys.grains();
    const double zdot0 = sys.cavity().zdot;
    double m = 0, mh = 0, hi = -1e300, lo = 1e300;
    for (int i = 0; i < before.size(); ++i) {
      double vh[3];
      for (int c = 0; c < 3; ++c) vh[c] = before.v(i, c) + (kv * before.f(i, c) - (c == 2 ? h * g : 0.0));
      const double h2 = vh[0] * vh[0] + vh[1] * vh[1], rz = vh[2] - zdot0;
      m = std::max(m, h2 + rz * rz);
      mh = std::max(mh, h2);
      hi = std::max(hi, vh[2]);
      lo = std::min(lo, vh[2]);
    }
    const DisplacementBound bound0 = sys.displacement_bound();
    const int rebuilds0 = sys.rebuild_count();
    sys.step(true);
    if (sys.rebuild_count() != rebuilds0) continue;  // the bounds start again from 0
    const double half_range = 0.5 * (hi - lo);
    EXPECT_EQ(sys.displacement_bound().surface, bound0.surface + (dt * std::sqrt(m) + std::abs(sys.cavity().zdot - zdot0) * dt)) << "step " << k;
    EXPECT_EQ(sys.displacement_bound().pair, bound0.pair + dt * std::sqrt(mh + half_range * half_range)) << "step " << k;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

#if defined(__x86_64__) && defined(__GNUC__)
// The rows are taken wherever the CPU can run them (a build that silently fell back to the
// scalar blocks would pass the test above and lose the speed).
TEST(ForcePasses, BlockRowsAreUsedWhereTheCpuHasAvx512) {
  EXPECT_EQ(System::block_rows_supported(), __builtin_cpu_supports("avx512f") != 0);
}
#endif

}  // namespace
}  // namespace gds
