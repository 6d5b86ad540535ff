// The outer Verlet list (engine/lists/neighbor_list.cpp) must hold exactly the grain pairs closer than
// 2r + skin, in (i, j) order: the force loops add in that order (bit-identical results), and a
// missing pair would be a missed contact. Checked against the all-pairs search on random
// positions: a gas filling the cavity, a dense heap, grains beyond the grid (clamped into the
// edge cells), several cavity heights, and a skin as wide as the cell. Then, as a System steps,
// the near lists (whose skin follows the grains' speed) must hold every touching pair and every
// grain touching a wall, at every step, slow or fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "engine/surfaces/geometry.hpp"
#include "engine/lists/neighbor_list.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/scene/scene.hpp"
#include "engine/surfaces/surfaces.hpp"
#include "engine/system/system.hpp"
#include "same_run.hpp"

namespace gds {
namespace {

std::vector<std::pair<int, int>> all_pairs_within(const SoA3& x, double cut) {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < x.rows(); ++i)
    for (int j = i + 1; j < x.rows(); ++j) {
      const double dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1), dz = x(i, 2) - x(j, 2);
      if (dx * dx + dy * dy + dz * dz < cut * cut) out.emplace_back(i, j);
    }
  return out;
}

TEST(NeighborList, OuterPairsAreExactlyThoseWithinReachInIJOrder) {
  const Scene scene = preset_scene("flat");
  const CavityGeometry geo = build_geometry(scene);
  const double r = scene.particles.radius_m, hs = geo.half_side_m, H = geo.ceiling_m;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int cases = 0;
  std::size_t pairs_seen = 0;
  for (const double skin : {0.3 * r, 1.0 * r, 3.0 * r})
    for (const double z_cav : {0.0, 0.013, -0.02})
      for (const double fill : {1.0, 0.25}) {  // the whole cavity, or a heap on the floor
        for (const double beyond : {0.0, 0.2}) {  // a share of the grains up to 3r outside the grid
          SoA3 x(250, 3);
          for (int i = 0; i < x.rows(); ++i) {
            const double spread = u(rng) < beyond ? 3.0 * r : 0.0;
            x(i, 0) = -hs - spread + (2 * hs + 2 * spread) * u(rng);
            x(i, 1) = -hs - spread + (2 * hs + 2 * spread) * u(rng);
            x(i, 2) = z_cav - spread + (fill * H + 2 * spread) * u(rng);
          }
          NeighborBuilder b(geo, r, skin);
          NeighborLists lists;
          b.build(x, z_cav, lists);
          const auto want = all_pairs_within(x, 2 * r + skin);
          ASSERT_EQ(lists.pair_i.size(), lists.pair_j.size());
          std::vector<std::pair<int, int>> got;
          for (std::size_t q = 0; q < lists.pair_i.size(); ++q) got.emplace_back(lists.pair_i[q], lists.pair_j[q]);
          EXPECT_EQ(got, want) << "skin " << skin / r << " r, cavity at " << z_cav << " m, fill " << fill << ", beyond " << beyond;
          pairs_seen += want.size();
          ++cases;
        }
      }
  EXPECT_EQ(cases, 36);
  EXPECT_GT(pairs_seen, 10000u);  // the cases are not empty
}

// A packing in the flat box with gravity, the cavity held, and random velocities of the given
// scale. dense: a 5 x 5 lattice per layer pressed to overlaps of ~5e-4 r against the side walls
// (a bed whose contacts open and close slowly); else a gas at random places.
System packing(double speed, bool dense, std::uint64_t seed) {
  Scene s = preset_scene("flat");
  s.particles.count = 150;
  const double r = s.particles.radius_m, pitch = 1.9995 * r;
  if (dense) s.box.side_m = 4 * pitch + 2 * 0.9999 * r;
  System sys(s);
  const CavityGeometry& geo = sys.geometry();
  const double hs = geo.half_side_m;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), v(-speed, speed), jitter(-2e-4 * r, 2e-4 * r);
  auto& g = sys.grains();
  for (int k = 0; k < g.size(); ++k) {
    if (dense) {
      const int layer = k / 25, a = (k % 25) / 5, b = k % 5;
      g.x(k, 0) = -hs + 0.9999 * r + a * pitch + jitter(rng);
      g.x(k, 1) = -hs + 0.9999 * r + b * pitch + jitter(rng);
      g.x(k, 2) = 0.9999 * r + layer * pitch + jitter(rng);
    } else {
      for (bool placed = false; !placed;) {
        g.x(k, 0) = -(hs - r) + 2 * (hs - r) * u(rng);
        g.x(k, 1) = -(hs - r) + 2 * (hs - r) * u(rng);
        g.x(k, 2) = r + (geo.ceiling_m - 2 * r) * u(rng);
        placed = true;
        for (int j = 0; j < k && placed; ++j) placed = (row3(g.x, k) - row3(g.x, j)).squaredNorm() > 4 * r * r * 1.0001;
      }
    }
    for (int c = 0; c < 3; ++c) g.v(k, c) = v(rng);
  }
  sys.set_motion(CavityMotion::held);
  sys.refresh();
  return sys;
}

// Steps sys and checks at every step that the near lists hold every touching pair and every grain
// touching a wall; returns the contacts checked, the narrowest near skin, and the steps whose pair
// skin was narrower than their surface skin.
struct Checked {
  long long contacts = 0;
  double narrowest = 1e300;
  int pair_skin_narrower = 0;
};
Checked check_near_lists_hold_every_contact(System& sys, int steps, const std::string& label) {
  const double r = sys.material().radius_m;
  const auto planes = box_planes(sys.geometry());
  Checked out;
  for (int step = 0; step < steps; ++step) {
    sys.step(false);
    out.pair_skin_narrower += sys.near_pair_skin() < sys.near_surface_skin() ? 1 : 0;
    out.narrowest = std::min({out.narrowest, sys.near_pair_skin(), sys.near_surface_skin()});
    const auto& g = sys.grains();
    const auto& L = sys.near_lists();
    std::vector<std::pair<int, int>> listed;
    for (std::size_t q = 0; q < L.pair_i.size(); ++q) listed.emplace_back(L.pair_i[q], L.pair_j[q]);
    for (const auto& pr : all_pairs_within(g.x, 2 * r)) {
      ++out.contacts;
      if (!std::binary_search(listed.begin(), listed.end(), pr)) {
        ADD_FAILURE() << "pair " << pr.first << "-" << pr.second << " touches at step " << step << " (" << label << ") but is not in the near list";
        return out;
      }
    }
    for (int w = 0; w < kWallCount; ++w)
      for (int i = 0; i < g.size(); ++i)
        if (planes[w].overlap(g.x(i, 0), g.x(i, 1), g.x(i, 2) - sys.cavity().z, r) > 0) {
          ++out.contacts;
          if (!std::binary_search(list_of<BoxWalls>(L.surfaces)[w].begin(), list_of<BoxWalls>(L.surfaces)[w].end(), i)) {
            ADD_FAILURE() << "grain " << i << " touches wall " << w << " at step " << step << " (" << label << ") but is not in its near list";
            return out;
          }
        }
  }
  return out;
}

TEST(NeighborList, NearListsHoldEveryContactAtEveryStepSlowOrFast) {
  for (const double speed : {0.002, 0.05, 2.0}) {
    System sys = packing(speed, speed < 1.0, 11);
    const Checked c = check_near_lists_hold_every_contact(sys, 3000, "speed " + std::to_string(speed) + " m/s");
    const long long contacts = c.contacts;
    const double narrowest = c.narrowest;
    EXPECT_GT(contacts, 100) << "speed " << speed << ": the grains must collide for the check to mean anything";
    // the slow gas must have used a narrower near skin than the widest one (the adaptive path)
    if (speed < 0.01) {
      EXPECT_LT(narrowest, 0.5 * sys.scene().neighbor.inner_skin_m);
    }
  }
}

// Eq. (8): a bed that moves as one body does not age the pair lists, only the surface lists. The
// dense packing's layers set 2.003r apart, its velocities spread by 0.2 m/s, and the whole bed
// sent down at 1.5 m/s from 0.3r above the floor of the cavity driven at its preset motion: the
// layers close their gaps at up to the spread's speed, the bottom layer lands at the bed's. The
// pair skin follows the spread (narrower than the surface skin, which follows the speed relative
// to the cavity) in flight, and no contact is missed, between the grains or on the floor. (Leaving out the
// factor 2 on the pairs, or halving the vertical range in the pair bound, or aging the surface
// lists by the pair bound, fails this test.)
TEST(NeighborList, NearListsHoldEveryContactInABedMovingAsOneBody) {
  System sys = packing(0.2, true, 13);
  sys.set_motion(CavityMotion::prescribed);  // the cavity starts at z = u(0), at rest
  const double r = sys.material().radius_m;
  auto& g = sys.grains();
  for (int k = 0; k < g.size(); ++k) {
    g.x(k, 2) = sys.u(0.0) + 1.3 * r + (k / 25) * 2.003 * r;  // packing's layers of 25
    g.v(k, 2) -= 1.5;
  }
  sys.refresh();  // (builds the lists with the cavity at u(0): System::refresh prescribes it first)
  const Checked flight = check_near_lists_hold_every_contact(sys, 400, "a bed moving as one body, in flight");
  // (both start at the widest skin; the pairs' first refine comes about 110 steps in, the
  // surfaces' about 20; with the surfaces' bound on the pairs it would never be narrower)
  EXPECT_GT(flight.pair_skin_narrower, 250) << "the pair skin must follow the spread of the velocities, not the bed's motion";
  const Checked landing = check_near_lists_hold_every_contact(sys, 2600, "a bed moving as one body, landing");
  EXPECT_GT(flight.contacts, 1000);
  EXPECT_GT(landing.contacts, 10000);
}

// The law that lets the skins out of a run's identity (scene_identity_text): which pairs a list
// holds beyond the touching ones changes no force, so whole runs under different skins give the
// same results bit for bit, while they rebuild their lists at different steps. A fluidised bed
// (many rebuilds) and a barely lifted one (the adaptive near skin narrows), in the cone cavity
// (grain pairs, walls and the cone surface all go through the lists); 60 grains to keep it short.
TEST(NeighborList, SkinsChangeNoResult) {
  for (const double U_r : {1.5, 0.1}) {
    Scene s = preset_scene("cone");
    s.particles.count = 60;
    s.drive.amplitude_m = U_r * s.particles.radius_m;
    s.time.duration_s = 0.2;
    s.time.transient_s = 2.0 / 30.0;
    s.record.signals = {Signal::z, Signal::F, Signal::Gamma};
    s.record.sample_rate_Hz = 2000.0;
    validate_scene(s);
    const RunResult ref = run_scene(s);
    ASSERT_EQ(ref.status, RunStatus::completed);
    const double r = s.particles.radius_m;
    for (const auto& [skin_r, inner_r] : {std::pair{0.3, 0.03}, std::pair{1.5, 0.3}, std::pair{0.05, 0.01}}) {
      Scene o = s;
      o.neighbor.skin_m = skin_r * r;
      o.neighbor.inner_skin_m = inner_r * r;
      validate_scene(o);
      RunOptions opt;
      opt.settled = ref.settled;  // the settle key does not see the skins either
      const RunResult b = run_scene(o, opt);
      SCOPED_TRACE("U = " + std::to_string(U_r) + "r, skin " + std::to_string(skin_r) + "r, inner skin " + std::to_string(inner_r) + "r");
      ASSERT_EQ(b.status, RunStatus::completed);
      test::expect_same_run(ref, b, /*same_lists=*/false);
      EXPECT_NE(b.provenance.rebuilds, ref.provenance.rebuilds);  // the lists did differ
      EXPECT_EQ(scene_identity_text(o), scene_identity_text(s));
      EXPECT_NE(scene_to_toml(o), scene_to_toml(s));  // the full text (checkpoint hash) does see them
    }
  }
}

}  // namespace
}  // namespace gds
