#pragma once
// Neighbour search in the cavity frame, on two levels. A cell grid bins the grains into outer
// Verlet lists (contact distance + skin) of grain pairs, and each surface kind (engine/
// surfaces.hpp) lists the grains near it; all rebuilt when a grain may have crossed the skin
// (MODEL.md eq. 8: a pair's distance changes with its grains' motion relative to each other, a grain's distance to a
// surface with its motion relative to the cavity).
// Near lists (contact distance + a thin inner skin) are refined from the outer ones whenever
// grains may have moved far enough to reach the inner skin; the System picks that skin from the
// grains' speeds (about 20 steps between refines, at most neighbor.inner_skin), so that in a slow
// bed the near lists hold little more than the actual contacts. Lists are built in
// a fixed order from positions alone: the same positions give the same lists (determinism and
// resume both rely on it).
#include <array>
#include <utility>
#include <vector>

#include "engine/surfaces/geometry.hpp"
#include "engine/system/particles.hpp"
#include "engine/surfaces/surfaces.hpp"

namespace gds {

struct NeighborLists {
  std::vector<int> pair_i, pair_j;  // candidate grain pairs, i < j, sorted by (i, j)
  std::vector<double> pair_d2;      // near lists only: each pair's |x_i - x_j|^2 at the refine
  SurfaceLists surfaces;            // each surface kind's grains within reach (list_of<Kind>)

  std::size_t pair_count() const { return pair_j.size(); }
};

class NeighborBuilder {
 public:
  NeighborBuilder(const CavityGeometry& geometry, double radius_m, double skin_m);
  // Builds the lists from grain positions x (lab frame) and the cavity's height z_cavity.
  void build(const SoA3& x, double z_cavity, NeighborLists& out);
  // The near lists: the entries of `outer` within the thin `inner_skin`. The force loops run
  // over them; they are refreshed far more often than the outer lists are rebuilt, and each
  // refresh is one pass over the outer lists (no cell search). The pairs and the surfaces are
  // refined apart (their skins and schedules differ: DisplacementBound).
  // position_rows: the grains' positions as pack_position_rows writes them (engine/lists/pair_filter.hpp).
  void refine_pairs(const double* position_rows, const NeighborLists& outer, double inner_skin, NeighborLists& near) const;
  void refine_surfaces(const SoA3& x, double z_cavity, const NeighborLists& outer, double inner_skin, NeighborLists& near) const;

 private:
  void sort_into_cells(const SoA3& x, double z_cavity);  // cell_start_, cell_items_, sorted_
  void scan_adjacent_cells();                            // found_: the pairs within reach
  void order_pairs(int n, NeighborLists& out);           // found_ as out's pair_i, pair_j
  CavityGeometry geo_;  // a copy: the builder must stay valid when its owner moves
  double radius_, skin_, cell_, cell_z_;
  int nx_, nz_;
  double z_lo_;
  std::vector<int> cell_start_, cell_items_, cell_of_;
  std::vector<int> scratch_;  // build: the first pair of each grain
  std::vector<std::pair<int, int>> found_;  // pairs within reach, before their (i, j) sort
  std::array<std::vector<double>, 3> sorted_;  // positions in cell order (build)
};

}  // namespace gds
