// The surface kinds' loops (engine/surfaces/surfaces.hpp): the lists, the contacts, the checkpoint's copy.
#include "engine/surfaces/surfaces.hpp"

#include <algorithm>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include "engine/output/h5.hpp"
#include "engine/system/simd.hpp"

namespace gds {

namespace {

std::vector<std::int64_t> ints(const std::vector<int>& v) { return {v.begin(), v.end()}; }
std::vector<int> grains_back(const std::vector<std::int64_t>& v, int n, const char* what) {
  std::vector<int> out(v.begin(), v.end());
  if (std::any_of(out.begin(), out.end(), [n](int i) { return i < 0 || i >= n; })) throw h5::Error(std::string("corrupt ") + what + " lists");
  return out;
}

// The grains of `candidates` (ascending) within reach of plane pl, compacted without branches.
template <class Candidates>
void plane_select(const PlaneSurface& pl, const GrainPositions& p, double reach, std::size_t count, const Candidates& candidates,
                  std::vector<int>& list) {
  list.resize(count);
  std::size_t m = 0;
  for (std::size_t q = 0; q < count; ++q) {
    const int i = candidates(q);
    list[m] = i;
    m += pl.overlap(p.x[i], p.y[i], p.z[i] - p.z_cav, reach) > 0 ? 1 : 0;
  }
  list.resize(m);
}

bool cone_reaches(const ConeSurface& cone, const GrainPositions& p, int i, double reach) {
  const double zr = p.z[i] - p.z_cav;
  Eigen::Vector3d nrm;
  return cone.may_reach(zr, reach) && cone.overlap(p.x[i], p.y[i], zr, reach, nrm) > 0;
}

bool obstacle_reaches(const Obstacle& o, const GrainPositions& p, int i, double reach) {
  return SphereSurface{o}.overlap(p.x[i], p.y[i], p.z[i] - p.z_cav, reach) > 0;
}

// cone_overlaps (engine/surfaces/surfaces.hpp) for the profiles of one and of two segments (apex up; funnel).
GDS_SIMD_CLONES
void cone_overlaps_1(std::size_t n, const ProfileSegment* s, double radius, const double* x, const double* y, const double* z,
                     const double* rho, double* A, double* Nx, double* Ny, double* Nz) {
  cone_overlaps<1>(n, s, radius, x, y, z, rho, A, Nx, Ny, Nz);
}
GDS_SIMD_CLONES
void cone_overlaps_2(std::size_t n, const ProfileSegment* s, double radius, const double* x, const double* y, const double* z,
                     const double* rho, double* A, double* Nx, double* Ny, double* Nz) {
  cone_overlaps<2>(n, s, radius, x, y, z, rho, A, Nx, Ny, Nz);
}

}  // namespace

// ---- BoxWalls --------------------------------------------------------------------------------

void BoxWalls::build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out) {
  const auto planes = box_planes(geo);
  for (int w = 0; w < kWallCount; ++w)
    plane_select(planes[w], p, reach, static_cast<std::size_t>(p.n), [](std::size_t q) { return static_cast<int>(q); }, out[w]);
}

void BoxWalls::refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near) {
  const auto planes = box_planes(geo);
  for (int w = 0; w < kWallCount; ++w) {
    const std::vector<int>& o = outer[w];
    plane_select(planes[w], p, reach, o.size(), [&o](std::size_t q) { return o[q]; }, near[w]);
  }
}

// A plane wall reads one coordinate and has one normal and stiffness: its candidates write the
// grain and the overlap only, and its contacts take the constants afterwards (a third of the
// stores; the same overlaps, x - 0.0 being x).
void BoxWalls::collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                       ContactSink& sink, std::size_t* segment_end, SurfaceScratch&) {
  const auto planes = box_planes(geo);
  int* __restrict idx = sink.idx;
  double* __restrict A = sink.A;
  std::size_t m = sink.m;
  for (int wall = 0; wall < kWallCount; ++wall) {
    const PlaneSurface& pl = planes[wall];
    const double* __restrict coord = pl.axis == 0 ? p.x : (pl.axis == 1 ? p.y : p.z);
    const double shift = pl.axis == 2 ? p.z_cav : 0.0;
    const std::size_t first = m;
    for (const int i : l[wall]) {
      const double a = pl.overlap_at(coord[i] - shift, r);
      idx[m] = i;
      A[m] = a;
      m += !(a <= 0) ? 1 : 0;
    }
    double u[3] = {0.0, 0.0, 0.0};
    u[pl.axis] = pl.sign;
    std::fill(sink.nx + first, sink.nx + m, u[0]);
    std::fill(sink.ny + first, sink.ny + m, u[1]);
    std::fill(sink.nz + first, sink.nz + m, u[2]);
    std::fill(sink.K + first, sink.K + m, c.k_wall);
    segment_end[wall] = m;
  }
  sink.m = m;
}

void BoxWalls::write(const h5::Group& g, const List& l) {
  for (int w = 0; w < kWallCount; ++w) g.write("wall" + std::to_string(w), ints(l[w]));
}

BoxWalls::List BoxWalls::read(const h5::Group& g, int n, const CavityGeometry&) {
  List l;
  for (int w = 0; w < kWallCount; ++w) l[w] = grains_back(g.read_ints("wall" + std::to_string(w)), n, "wall");
  return l;
}

void BoxWalls::polygons(const CavityGeometry& g, double z0, SurfaceMesh& m) {
  const double h = g.half_side_m, H = g.ceiling_m;
  std::int32_t c[8];
  for (int k = 0; k < 8; ++k) c[k] = m.point((k & 1) ? h : -h, (k & 2) ? h : -h, z0 + ((k & 4) ? H : 0.0));
  m.poly({c[0], c[2], c[3], c[1]}, kSurfFloor);  // normals into the cavity
  m.poly({c[4], c[5], c[7], c[6]}, kSurfCeiling);
  m.poly({c[0], c[1], c[5], c[4]}, kSurfSide);
  m.poly({c[2], c[6], c[7], c[3]}, kSurfSide);
  m.poly({c[0], c[4], c[6], c[2]}, kSurfSide);
  m.poly({c[1], c[3], c[7], c[5]}, kSurfSide);
}

// ---- ConeWall --------------------------------------------------------------------------------

void ConeWall::build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out) {
  out.clear();
  if (!geo.has_cone) return;
  const ConeSurface cone{geo.cone};
  for (int i = 0; i < p.n; ++i)
    if (cone_reaches(cone, p, i, reach)) out.push_back(i);
}

void ConeWall::refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near) {
  near.clear();
  if (!geo.has_cone) return;
  const ConeSurface cone{geo.cone};
  for (const int i : outer)
    if (cone_reaches(cone, p, i, reach)) near.push_back(i);
}

// The cone in three loops: the candidates' coordinates and rho (hypot), the overlaps and normals
// of them all (cone_overlaps, vectorised, where one at a time took ~13 % of a cone cell at 10 Hz,
// most of it in the branches of the profile search), then the touching ones kept.
void ConeWall::collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                       ContactSink& sink, std::size_t* segment_end, SurfaceScratch& P) {
  const std::size_t nc = l.size();
  if (nc > 0) {
    if (P[0].size() < nc)  // x, y, z, rho, A, n_x, n_y, n_z
      for (auto& col : P) col.resize(nc);
    for (std::size_t q = 0; q < nc; ++q) {
      const int i = l[q];
      P[0][q] = p.x[i];
      P[1][q] = p.y[i];
      P[2][q] = p.z[i] - p.z_cav;
      P[3][q] = std::hypot(P[0][q], P[1][q]);
    }
    // make_cone (engine/surfaces/geometry.cpp) builds these two profiles only
    const auto& segs = geo.cone.segments;
    if (segs.size() != 1 && segs.size() != 2) throw std::logic_error("cone profile of " + std::to_string(segs.size()) + " segments");
    (segs.size() == 1 ? cone_overlaps_1 : cone_overlaps_2)(nc, segs.data(), r, P[0].data(), P[1].data(), P[2].data(), P[3].data(),
                                                           P[4].data(), P[5].data(), P[6].data(), P[7].data());
    sink.append([&](auto keep) {
      for (std::size_t q = 0; q < nc; ++q) keep(l[q], P[4][q], P[5][q], P[6][q], P[7][q], c.k_wall);
    });
  }
  segment_end[0] = sink.m;
}

void ConeWall::write(const h5::Group& g, const List& l) { g.write("cone", ints(l)); }

ConeWall::List ConeWall::read(const h5::Group& g, int n, const CavityGeometry&) { return grains_back(g.read_ints("cone"), n, "cone"); }

void ConeWall::polygons(const CavityGeometry& g, double z0, SurfaceMesh& m) {
  const double h = g.half_side_m;
  if (g.has_cone) {
    // each profile segment turned about the axis; the funnel's plateau reaches the corners, its
    // outer ring is pressed onto the walls (the square it fills)
    constexpr int kAz = 48;
    for (const auto& s : g.cone.segments) {
      std::int32_t a[kAz], b[kAz];
      for (int i = 0; i < kAz; ++i) {
        const double th = 2.0 * std::numbers::pi * i / kAz, ct = std::cos(th), st = std::sin(th);
        auto put = [&](const Eigen::Vector2d& p) {
          return m.point(std::clamp(p.x() * ct, -h, h), std::clamp(p.x() * st, -h, h), z0 + p.y());
        };
        a[i] = put(s.a);
        b[i] = put(s.b);
      }
      for (int i = 0; i < kAz; ++i) m.poly({a[i], a[(i + 1) % kAz], b[(i + 1) % kAz], b[i]}, kSurfCone);
    }
  }
}

// ---- Obstacles -------------------------------------------------------------------------------

void Obstacles::build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out) {
  out.clear();
  for (int i = 0; i < p.n; ++i)
    for (std::size_t k = 0; k < geo.obstacles.size(); ++k)
      if (obstacle_reaches(geo.obstacles[k], p, i, reach)) out.emplace_back(i, static_cast<int>(k));
}

void Obstacles::refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near) {
  near.clear();
  for (const auto& [i, k] : outer)
    if (obstacle_reaches(geo.obstacles[k], p, i, reach)) near.emplace_back(i, k);
}

void Obstacles::collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                        ContactSink& sink, std::size_t* segment_end, SurfaceScratch&) {
  sink.append([&](auto keep) {
    for (const auto& [i, o] : l) {
      Eigen::Vector3d n;
      const double a = SphereSurface{geo.obstacles[o]}.overlap(p.x[i], p.y[i], p.z[i] - p.z_cav, r, n);
      keep(i, a, n.x(), n.y(), n.z(), c.k_obstacle[o]);
    }
  });
  segment_end[0] = sink.m;
}

void Obstacles::write(const h5::Group& g, const List& l) {
  std::vector<std::int64_t> ob;
  for (const auto& [i, o] : l) {
    ob.push_back(i);
    ob.push_back(o);
  }
  g.write("obstacle", ob);
}

Obstacles::List Obstacles::read(const h5::Group& g, int n, const CavityGeometry& geo) {
  const int n_obstacles = static_cast<int>(geo.obstacles.size());
  const auto ob = g.read_ints("obstacle");
  List l;
  for (std::size_t k = 0; k + 1 < ob.size(); k += 2) l.emplace_back(static_cast<int>(ob[k]), static_cast<int>(ob[k + 1]));
  for (const auto& [i, o] : l)
    if (i < 0 || i >= n || o < 0 || o >= n_obstacles) throw h5::Error("corrupt obstacle lists");
  return l;
}

void Obstacles::polygons(const CavityGeometry& g, double z0, SurfaceMesh& m) {
  constexpr int kLat = 6, kLon = 10;  // an obstacle is small (0.25r in the presets): a coarse sphere
  for (const auto& o : g.obstacles) {
    const double R = o.radius_m, cx = o.centre_m[0], cy = o.centre_m[1], cz = z0 + o.centre_m[2];
    const std::int32_t south = m.point(cx, cy, cz - R), first = south + 1;
    for (int i = 1; i < kLat; ++i) {
      const double ph = std::numbers::pi * i / kLat;
      for (int j = 0; j < kLon; ++j) {
        const double th = 2.0 * std::numbers::pi * j / kLon;
        m.point(cx + R * std::sin(ph) * std::cos(th), cy + R * std::sin(ph) * std::sin(th), cz - R * std::cos(ph));
      }
    }
    const std::int32_t north = m.point(cx, cy, cz + R);
    auto ring = [&](int i, int j) { return first + (i - 1) * kLon + (j % kLon); };
    for (int j = 0; j < kLon; ++j) m.poly({south, ring(1, j + 1), ring(1, j)}, kSurfObstacle);
    for (int i = 1; i + 1 < kLat; ++i)
      for (int j = 0; j < kLon; ++j) m.poly({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)}, kSurfObstacle);
    for (int j = 0; j < kLon; ++j) m.poly({ring(kLat - 1, j), ring(kLat - 1, j + 1), north}, kSurfObstacle);
  }
}

}  // namespace gds
