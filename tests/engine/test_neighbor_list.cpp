// The outer Verlet list (engine/neighbor_list.cpp) must hold exactly the grain pairs closer than
// 2r + skin, in (i, j) order: the force loops add in that order (bit-identical results), and a
// missing pair would be a missed contact. Checked against the all-pairs search on random
// positions: a gas filling the cavity, a dense heap, grains beyond the grid (clamped into the
// edge cells), several cavity heights, and a skin as wide as the cell.
#include <gtest/gtest.h>

#include <random>
#include <utility>
#include <vector>

#include "engine/geometry.hpp"
#include "engine/neighbor_list.hpp"
#include "engine/scene.hpp"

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

}  // namespace
}  // namespace gds
