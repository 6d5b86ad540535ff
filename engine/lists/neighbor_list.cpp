#include "engine/lists/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

#include "engine/lists/pair_filter.hpp"

namespace gds {

namespace {
// (dz, dy, dx) of the 13 neighbours after a cell in (z, y, x) order: with the cell itself, every
// pair of adjacent cells is visited once.
constexpr int kForwardCells[13][3] = {{0, 0, 1},  {0, 1, -1}, {0, 1, 0},  {0, 1, 1},  {1, -1, -1}, {1, -1, 0}, {1, -1, 1},
                                      {1, 0, -1}, {1, 0, 0},  {1, 0, 1},  {1, 1, -1}, {1, 1, 0},   {1, 1, 1}};
}  // namespace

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

// Counting sort of the grains into cells (stable: ascending grain index within a cell), and
// their positions in cell order, so that the distance loops read contiguous memory.
void NeighborBuilder::sort_into_cells(const SoA3& x, double z_cav) {
  const int n = static_cast<int>(x.rows());
  const double hs = geo_.half_side_m;
  auto clampi = [](int v, int hi) { return std::clamp(v, 0, hi - 1); };
  cell_of_.resize(n);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (int i = 0; i < n; ++i) {
    const int cx = clampi(static_cast<int>(std::floor((x(i, 0) + hs) / cell_)), nx_);
    const int cy = clampi(static_cast<int>(std::floor((x(i, 1) + hs) / cell_)), nx_);
    const int cz = clampi(static_cast<int>(std::floor((x(i, 2) - z_cav - z_lo_) / cell_z_)), nz_);
    cell_of_[i] = (cz * nx_ + cy) * nx_ + cx;
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_items_.resize(n);
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < n; ++i) cell_items_[fill[cell_of_[i]]++] = i;
  }
  for (int c = 0; c < 3; ++c) {
    sorted_[c].resize(n);
    for (int k = 0; k < n; ++k) sorted_[c][k] = x(cell_items_[k], c);
  }
}

// Each pair of adjacent cells once (a cell with itself and its 13 forward neighbours), into
// found_: the same pairs the 27-cell search around every grain gives, for half the cell visits.
// Adjacency is symmetric, and so is the distance test (x_i - x_j = -(x_j - x_i)).
void NeighborBuilder::scan_adjacent_cells() {
  const double cut = 2.0 * radius_ + skin_, cut2 = cut * cut;
  const double *px = sorted_[0].data(), *py = sorted_[1].data(), *pz = sorted_[2].data();
  const int* id = cell_items_.data();
  // grains p of one cell against the grains [q0, q1) of an adjacent one (or the rest of its own),
  // compacted without branches: every candidate is written, the count advances when it is within reach
  std::size_t found = 0;
  auto scan = [&](int p, int q0, int q1) {
    if (found_.size() < found + static_cast<std::size_t>(q1 - q0)) found_.resize(2 * (found + static_cast<std::size_t>(q1 - q0)));
    const double xp = px[p], yp = py[p], zp = pz[p];
    std::pair<int, int>* buf = found_.data();
    for (int q = q0; q < q1; ++q) {
      const double ddx = xp - px[q], ddy = yp - py[q], ddz = zp - pz[q];
      buf[found] = {std::min(id[p], id[q]), std::max(id[p], id[q])};
      found += (ddx * ddx + ddy * ddy + ddz * ddz < cut2) ? 1 : 0;
    }
  };
  for (int cz = 0; cz < nz_; ++cz)
    for (int cy = 0; cy < nx_; ++cy)
      for (int cx = 0; cx < nx_; ++cx) {
        const int c = (cz * nx_ + cy) * nx_ + cx;
        const int b0 = cell_start_[c], b1 = cell_start_[c + 1];
        if (b0 == b1) continue;
        for (int p = b0; p < b1; ++p) scan(p, p + 1, b1);
        for (const auto& o : kForwardCells) {
          const int z = cz + o[0], y = cy + o[1], xx = cx + o[2];
          if (z >= nz_ || y < 0 || y >= nx_ || xx < 0 || xx >= nx_) continue;
          const int d = (z * nx_ + y) * nx_ + xx;
          for (int p = b0; p < b1; ++p) scan(p, cell_start_[d], cell_start_[d + 1]);
        }
      }
  found_.resize(found);
}

// found_ into the lists' (i, j) order: a counting sort by i, then each i's partners ascending.
void NeighborBuilder::order_pairs(int n, NeighborLists& out) {
  std::vector<int>& first = scratch_;
  first.assign(static_cast<std::size_t>(n) + 1, 0);
  for (const auto& pr : found_) ++first[pr.first + 1];
  for (int i = 0; i < n; ++i) first[i + 1] += first[i];
  out.pair_i.resize(found_.size());
  out.pair_j.resize(found_.size());
  for (const auto& pr : found_) out.pair_j[first[pr.first]++] = pr.second;  // first[i] ends at i's end
  for (int i = n; i > 0; --i) first[i] = first[i - 1];
  first[0] = 0;
  for (int i = 0; i < n; ++i) {
    std::fill(out.pair_i.begin() + first[i], out.pair_i.begin() + first[i + 1], i);
    std::sort(out.pair_j.begin() + first[i], out.pair_j.begin() + first[i + 1]);
  }
}

void NeighborBuilder::build(const SoA3& x, double z_cav, NeighborLists& out) {
  const int n = static_cast<int>(x.rows());
  sort_into_cells(x, z_cav);
  scan_adjacent_cells();
  order_pairs(n, out);
  // Each surface kind: a grain is listed when its centre is within r + skin of it.
  const GrainPositions p{x.col(0).data(), x.col(1).data(), x.col(2).data(), n, z_cav};
  Surfaces::for_each([&](auto kind) {
    using Kind = decltype(kind);
    Kind::build(geo_, p, radius_ + skin_, list_of<Kind>(out.surfaces));
  });
}

void NeighborBuilder::refine_pairs(const double* position_rows, const NeighborLists& outer, double inner_skin, NeighborLists& near) const {
  const double cut = 2.0 * radius_ + inner_skin, cut2 = cut * cut;
  const std::size_t np = outer.pair_i.size();
  near.pair_i.resize(np + kPairFilterSlack);
  near.pair_j.resize(np + kPairFilterSlack);
  near.pair_d2.resize(np + kPairFilterSlack);
  const std::size_t kept =
      pairs_closer_than(np, outer.pair_i.data(), outer.pair_j.data(), position_rows, cut2, near.pair_i.data(),
                        near.pair_j.data(), near.pair_d2.data());
  near.pair_i.resize(kept);
  near.pair_j.resize(kept);
  near.pair_d2.resize(kept);
}

void NeighborBuilder::refine_surfaces(const SoA3& x, double z_cav, const NeighborLists& outer, double inner_skin, NeighborLists& near) const {
  // A grain that touches a surface now was within reach of it at the last build (it has moved less
  // than the outer skin relative to the cavity since), so each near list is refined from the same
  // surface's outer list, in its (ascending) order.
  const GrainPositions p{x.col(0).data(), x.col(1).data(), x.col(2).data(), static_cast<int>(x.rows()), z_cav};
  Surfaces::for_each([&](auto kind) {
    using Kind = decltype(kind);
    Kind::refine(geo_, p, radius_ + inner_skin, list_of<Kind>(outer.surfaces), list_of<Kind>(near.surfaces));
  });
}

}  // namespace gds
