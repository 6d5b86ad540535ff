#include "engine/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

namespace gds {

NeighborBuilder::NeighborBuilder(const CavityGeometry& geo, double radius, double skin)
    : geo_(geo), radius_(radius), skin_(skin) {
  const double cutoff = 2.0 * radius + skin;
  const double side = 2.0 * geo.half_side_m;
  nx_ = std::max(1, static_cast<int>(std::floor(side / cutoff)));
  cell_ = std::max(cutoff, side / nx_);
  z_lo_ = -radius;
  const double span = geo.ceiling_m + 2.0 * radius;
  nz_ = std::max(1, static_cast<int>(std::floor(span / cutoff)));
  cell_z_ = std::max(cutoff, span / nz_);
  cell_start_.resize(static_cast<std::size_t>(nx_) * nx_ * nz_ + 1);
}

void NeighborBuilder::build(const SoA3& x, double z_cav, NeighborLists& out) {
  const int n = static_cast<int>(x.rows());
  const double hs = geo_.half_side_m;
  auto clampi = [](int v, int hi) { return std::clamp(v, 0, hi - 1); };
  auto cell_coords = [&](int i, int& cx, int& cy, int& cz) {
    cx = clampi(static_cast<int>(std::floor((x(i, 0) + hs) / cell_)), nx_);
    cy = clampi(static_cast<int>(std::floor((x(i, 1) + hs) / cell_)), nx_);
    const double zr = x(i, 2) - z_cav - z_lo_;
    cz = clampi(static_cast<int>(std::floor(zr / cell_z_)), nz_);
  };
  // Counting sort of the grains into cells (stable: ascending grain index within a cell).
  cell_of_.resize(n);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (int i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_coords(i, cx, cy, cz);
    cell_of_[i] = (cz * nx_ + cy) * nx_ + cx;
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_items_.resize(n);
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < n; ++i) cell_items_[fill[cell_of_[i]]++] = i;
  }

  const double cut = 2.0 * radius_ + skin_, cut2 = cut * cut;
  out.pair_i.clear();
  out.pair_j.clear();
  std::vector<int> partners;
  for (int i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_coords(i, cx, cy, cz);
    partners.clear();
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= nz_) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= nx_) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = cx + dx;
          if (xx < 0 || xx >= nx_) continue;
          const int c = (z * nx_ + y) * nx_ + xx;
          for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
            const int j = cell_items_[k];
            if (j <= i) continue;
            const double ddx = x(i, 0) - x(j, 0), ddy = x(i, 1) - x(j, 1), ddz = x(i, 2) - x(j, 2);
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut2) partners.push_back(j);
          }
        }
      }
    }
    std::sort(partners.begin(), partners.end());
    out.pair_j.insert(out.pair_j.end(), partners.begin(), partners.end());
    out.pair_i.resize(out.pair_j.size(), i);
  }

  // Walls, cone and obstacles: a grain is listed when its centre is within r + skin of them.
  for (auto& w : out.wall) w.clear();
  out.cone.clear();
  out.obstacle.clear();
  for (int i = 0; i < n; ++i) classify_walls(x, z_cav, i, radius_ + skin_, out);
  for (int i = 0; i < n; ++i) classify_obstacles(x, z_cav, i, radius_ + skin_, out);
}

// A grain is listed for a surface when a sphere of radius `reach` at its centre overlaps it.
void NeighborBuilder::classify_walls(const SoA3& x, double z_cav, int i, double reach, NeighborLists& out) const {
  const double zr = x(i, 2) - z_cav;
  const auto planes = box_planes(geo_);
  for (int w = 0; w < kWallCount; ++w)
    if (planes[w].overlap(x(i, 0), x(i, 1), zr, reach) > 0) out.wall[w].push_back(i);
  if (geo_.has_cone) {
    const ConeSurface cone{geo_.cone};
    Eigen::Vector3d n;
    if (cone.may_reach(zr, reach) && cone.overlap(x(i, 0), x(i, 1), zr, reach, n) > 0) out.cone.push_back(i);
  }
}

void NeighborBuilder::classify_obstacles(const SoA3& x, double z_cav, int i, double reach, NeighborLists& out) const {
  for (std::size_t k = 0; k < geo_.obstacles.size(); ++k)
    if (SphereSurface{geo_.obstacles[k]}.overlap(x(i, 0), x(i, 1), x(i, 2) - z_cav, reach) > 0)
      out.obstacle.emplace_back(i, static_cast<int>(k));
}

void NeighborBuilder::refine(const SoA3& x, double z_cav, const NeighborLists& outer, double inner_skin, NeighborLists& near) const {
  const double cut = 2.0 * radius_ + inner_skin, cut2 = cut * cut, reach = radius_ + inner_skin;
  near.pair_i.clear();
  near.pair_j.clear();
  for (std::size_t q = 0; q < outer.pair_i.size(); ++q) {
    const int i = outer.pair_i[q], j = outer.pair_j[q];
    const double dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1), dz = x(i, 2) - x(j, 2);
    if (dx * dx + dy * dy + dz * dz < cut2) {
      near.pair_i.push_back(i);
      near.pair_j.push_back(j);
    }
  }
  for (auto& w : near.wall) w.clear();
  near.cone.clear();
  near.obstacle.clear();
  // candidates: the grains of the outer wall and cone lists (a grain far from every wall is in none)
  std::vector<int>& seen = scratch_;
  seen.clear();
  for (const auto& w : outer.wall) seen.insert(seen.end(), w.begin(), w.end());
  seen.insert(seen.end(), outer.cone.begin(), outer.cone.end());
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  for (const int i : seen) classify_walls(x, z_cav, i, reach, near);
  for (const auto& [i, k] : outer.obstacle)
    if (SphereSurface{geo_.obstacles[k]}.overlap(x(i, 0), x(i, 1), x(i, 2) - z_cav, reach) > 0) near.obstacle.emplace_back(i, k);
}

}  // namespace gds
