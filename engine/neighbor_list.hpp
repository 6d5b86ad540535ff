#pragma once
// Neighbour search in the cavity frame: a cell grid bins the grains, and Verlet lists (cut-off
// contact distance + skin) hold the grain pairs and the grains near each wall, the cone and each
// obstacle. The lists are rebuilt when grains may have moved half the skin relative to the
// cavity, so every contact that can form before the next rebuild is in them. Lists are built in
// a fixed order from positions alone: the same positions give the same lists (determinism and
// resume both rely on it).
#include <array>
#include <utility>
#include <vector>

#include "engine/geometry.hpp"
#include "engine/particles.hpp"

namespace gds {

enum Wall : int { kFloor = 0, kCeiling, kWallXMinus, kWallXPlus, kWallYMinus, kWallYPlus, kWallCount };

struct NeighborLists {
  std::vector<int> pair_i, pair_j;  // candidate grain pairs, i < j, sorted by (i, j)
  std::array<std::vector<int>, kWallCount> wall;  // grains within reach of each plane wall
  std::vector<int> cone;                          // grains within reach of the cone surface
  std::vector<std::pair<int, int>> obstacle;      // (grain, obstacle) within reach

  std::size_t pair_count() const { return pair_j.size(); }
};

class NeighborBuilder {
 public:
  NeighborBuilder(const CavityGeometry& geometry, double radius_m, double skin_m);
  // Builds the lists from grain positions x (lab frame) and the cavity's height z_cavity.
  void build(const SoA3& x, double z_cavity, NeighborLists& out);

 private:
  CavityGeometry geo_;  // a copy: the builder must stay valid when its owner moves
  double radius_, skin_, cell_, cell_z_;
  int nx_, nz_;
  double z_lo_;
  std::vector<int> cell_start_, cell_items_, cell_of_;
};

}  // namespace gds
