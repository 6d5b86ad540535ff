#pragma once
// The cavity's surfaces (MODEL.md §2): the six box walls, the cone and the spherical obstacles,
// all fixed to the primary mass. Each kind has one formula for the one question everything asks
// of a surface: how far does a sphere of a given radius, centred at p (cavity frame), overlap it,
// and along which unit normal (from the surface toward the centre)? An overlap > 0 means they
// touch. The neighbour lists ask it with radius r + skin, the forces and the elastic energy with
// r, placement and validation with r plus a margin.
//
// The seam: each kind is one type (BoxWalls, ConeWall, Obstacles below) holding its list of
// grains within reach and what every loop needs of it; `Surfaces` enumerates the kinds, and the
// list build and refine (engine/lists/neighbor_list.cpp), the contact collection (System::
// collect_cavity_contacts), the checkpoint's lists, placement, the escape watchdog and the
// particle output's polygons loop over it at compile time (no virtual call). A new kind of
// surface is a type here, its functions in engine/surfaces/surfaces.cpp, one entry in `Surfaces`, and its
// resolved shape in CavityGeometry (plus its stiffness in contact_parameters, engine/
// contact_law.cpp, when its curvature enters R*).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "engine/contact/contact_law.hpp"
#include "engine/surfaces/geometry.hpp"

namespace gds {

namespace h5 { class Group; }

enum Wall : int { kFloor = 0, kCeiling, kWallXMinus, kWallXPlus, kWallYMinus, kWallYPlus, kWallCount };

// A plane wall of the box, normal along +-axis: the free side is where sign (p[axis] - pos) > 0.
struct PlaneSurface {
  int axis;
  double sign;
  double pos;
  double overlap(double x, double y, double zr, double radius) const { return overlap_at(axis == 0 ? x : (axis == 1 ? y : zr), radius); }
  double overlap_at(double coord, double radius) const { return radius - sign * (coord - pos); }  // coord: along axis
};

// The six walls in the order of enum Wall: floor z = 0, ceiling, x = -+half side, y = -+half side.
inline std::array<PlaneSurface, kWallCount> box_planes(const CavityGeometry& g) {
  const double hs = g.half_side_m;
  return {{{2, +1.0, 0.0}, {2, -1.0, g.ceiling_m}, {0, +1.0, -hs}, {0, -1.0, hs}, {1, +1.0, -hs}, {1, -1.0, hs}}};
}

// The cone, an axisymmetric profile; locally a plane (R = infinity in R*) at the closest point.
struct ConeSurface {
  const ConeProfile& profile;
  // Cheap reject before the profile search: no cone material above z_top.
  bool may_reach(double zr, double radius) const { return zr < profile.z_top + radius; }
  double overlap(double x, double y, double zr, double radius, Eigen::Vector3d& n) const {
    const double rho = std::hypot(x, y);
    Eigen::Vector2d dir;
    const double a = radius - cone_distance(profile, rho, zr, dir);
    normal_from(x, y, rho, dir.x(), dir.y(), n.x(), n.y(), n.z());
    return a;
  }
  // The normal in the cavity frame from its (rho, z) direction: e_rho dir_rho + e_z dir_z.
  static void normal_from(double x, double y, double rho, double dir_rho, double dir_z, double& nx, double& ny, double& nz) {
    const double ex = rho > 0 ? x / rho : 1.0, ey = rho > 0 ? y / rho : 0.0;  // on the axis: any e_rho
    nx = dir_rho * ex;
    ny = dir_rho * ey;
    nz = dir_z;
  }
};

// overlap() for n points at once, of a profile of kSegments segments (s): the points' x, y, z
// (cavity frame) and rho = hypot(x, y) in columns (hypot, a library call, is left to the caller's
// loop), out the overlap A and the normal N. The same operations point by point, without a
// branch, so that the loop vectorises.
template <int kSegments>
inline void cone_overlaps(std::size_t n, const ProfileSegment* s, double radius, const double* __restrict x, const double* __restrict y,
                          const double* __restrict z, const double* __restrict rho, double* __restrict A, double* __restrict Nx,
                          double* __restrict Ny, double* __restrict Nz) {
  for (std::size_t q = 0; q < n; ++q) {
    double best = std::numeric_limits<double>::infinity(), dir_rho = 0.0, dir_z = 0.0;
    for (int k = 0; k < kSegments; ++k) closer_segment(s[k], rho[q], z[q], best, dir_rho, dir_z);
    A[q] = radius - best;
    ConeSurface::normal_from(x[q], y[q], rho[q], dir_rho, dir_z, Nx[q], Ny[q], Nz[q]);
  }
}

// A fixed spherical obstacle of its own radius.
struct SphereSurface {
  const Obstacle& o;
  double overlap(double x, double y, double zr, double radius, Eigen::Vector3d& n) const {
    const Eigen::Vector3d d(x - o.centre_m[0], y - o.centre_m[1], zr - o.centre_m[2]);
    const double dist = std::sqrt(d.squaredNorm());
    n = d / dist;
    return (radius + o.radius_m) - dist;
  }
  double overlap(double x, double y, double zr, double radius) const {
    Eigen::Vector3d n;
    return overlap(x, y, zr, radius, n);
  }
};

// ---- The kinds' interface to the loops over them -------------------------------------------

// The grains' positions (lab frame) as the loops read them, and the cavity floor's height z_cav.
struct GrainPositions {
  const double *x, *y, *z;
  int n;
  double z_cav;
};

// Where a kind's collect() appends its touching contacts: grain, overlap A, normal, stiffness K;
// m the count so far.
struct ContactSink {
  int* idx;
  double *A, *nx, *ny, *nz, *K;
  std::size_t m;
  // each(keep) calls keep(grain, a, n_x, n_y, n_z, k) per candidate. Branch-free compaction: every
  // candidate is written, m advances when it touches (!(a <= 0), so that a NaN position reaches
  // the forces and the watchdogs). Through restrict-qualified locals: GCC honours restrict on
  // parameters and locals, not on members, and without it reloads the geometry after every store
  // (the obstacles' collect measured 1.2x slower through the members).
  template <class Each>
  void append(Each&& each) {
    int* __restrict I = idx;
    double *__restrict a_ = A, *__restrict ux_ = nx, *__restrict uy_ = ny, *__restrict uz_ = nz, *__restrict k_ = K;
    std::size_t q = m;
    each([&](int i, double a, double ux, double uy, double uz, double k) {
      I[q] = i; a_[q] = a; ux_[q] = ux; uy_[q] = uy; uz_[q] = uz; k_[q] = k;
      q += !(a <= 0) ? 1 : 0;
    });
    m = q;
  }
};
// Columns a kind may use while collecting (the cone's candidates: x, y, z, rho, A, normal (3)).
using SurfaceScratch = std::array<std::vector<double>, 8>;

// The surfaces as polygons for the particle output (engine/output/particle_frames.hpp: walls_*.vtp),
// each polygon tagged with its surface code, the cell data `surface` a viewer colours by.
enum SurfaceCode : std::int32_t { kSurfFloor = 0, kSurfCeiling = 1, kSurfSide = 2, kSurfCone = 3, kSurfObstacle = 4 };
struct SurfaceMesh {
  std::vector<double> xyz;
  std::vector<std::int32_t> connectivity, offsets;  // (Int32: half the size of Int64, and far from full)
  std::vector<std::int32_t> surface;
  std::int32_t point(double x, double y, double z) {
    xyz.insert(xyz.end(), {x, y, z});
    return static_cast<std::int32_t>(xyz.size() / 3 - 1);
  }
  void poly(std::initializer_list<std::int32_t> ids, std::int32_t code) {
    connectivity.insert(connectivity.end(), ids);
    offsets.push_back(static_cast<std::int32_t>(connectivity.size()));
    surface.push_back(code);
  }
};

// A kind is a type with (all static):
//   List                             its grains within reach (a layout of its own: the order of
//                                    its contacts, and so of the force sums, follows it)
//   kSegments                        how many F_part / dissipation sums its contacts form
//   build(geo, p, reach, out)        every grain within `reach` of it (the outer lists)
//   refine(geo, p, reach, outer, near)  the entries of `outer` within `reach` (the near lists)
//   candidates(list)                 the list's entries (the contact buffers' size)
//   collect(geo, p, r, contact, list, sink, segment_end, scratch)  its contacts at radius r,
//                                    writing kSegments ends
//   write(group, list), read(group, n_grains, geo)  the checkpoint's copy (h5::Error if corrupt)
//   placement_free(geo, x, y, z, radius)  no overlap with a sphere placed there (cavity frame)
//   contains(geo, x, y, z)           a grain's centre is inside the cavity as far as this kind
//                                    bounds it (the escape watchdog, engine/system/stability.hpp)
//   polygons(geo, z0, mesh)          its polygons, the cavity floor at height z0 (lab frame)

// The six plane walls of the box.
struct BoxWalls {
  using List = std::array<std::vector<int>, kWallCount>;
  static constexpr int kSegments = kWallCount;
  static void build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out);
  static void refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near);
  static std::size_t candidates(const List& l) {
    std::size_t n = 0;
    for (const auto& w : l) n += w.size();
    return n;
  }
  static void collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                      ContactSink& sink, std::size_t* segment_end, SurfaceScratch& scratch);
  static void write(const h5::Group& g, const List& l);
  static List read(const h5::Group& g, int n, const CavityGeometry& geo);
  static void polygons(const CavityGeometry& geo, double z0, SurfaceMesh& m);
  // the placement lattice's extent keeps the walls clear (engine/system/placement.cpp)
  static bool placement_free(const CavityGeometry&, double, double, double, double) { return true; }
  static bool contains(const CavityGeometry& geo, double x, double y, double zr) {
    return !(std::abs(x) > geo.half_side_m || std::abs(y) > geo.half_side_m || zr < 0 || zr > geo.ceiling_m);
  }
};

// The cone (none when the scene has none).
struct ConeWall {
  using List = std::vector<int>;
  static constexpr int kSegments = 1;
  static void build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out);
  static void refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near);
  static std::size_t candidates(const List& l) { return l.size(); }
  static void collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                      ContactSink& sink, std::size_t* segment_end, SurfaceScratch& scratch);
  static void write(const h5::Group& g, const List& l);
  static List read(const h5::Group& g, int n, const CavityGeometry& geo);
  static void polygons(const CavityGeometry& geo, double z0, SurfaceMesh& m);
  static bool placement_free(const CavityGeometry& geo, double x, double y, double z, double radius) {
    Eigen::Vector3d normal;
    return !geo.has_cone || ConeSurface{geo.cone}.overlap(x, y, z, radius, normal) < 0;
  }
  // not checked: a centre inside the cone means an overlap > r, which the overlap watchdog flags
  static bool contains(const CavityGeometry&, double, double, double) { return true; }
};

// The fixed spherical obstacles: (grain, obstacle) entries, grain-major.
struct Obstacles {
  using List = std::vector<std::pair<int, int>>;
  static constexpr int kSegments = 1;  // one sum over all obstacles
  static void build(const CavityGeometry& geo, const GrainPositions& p, double reach, List& out);
  static void refine(const CavityGeometry& geo, const GrainPositions& p, double reach, const List& outer, List& near);
  static std::size_t candidates(const List& l) { return l.size(); }
  static void collect(const CavityGeometry& geo, const GrainPositions& p, double r, const ContactParameters& c, const List& l,
                      ContactSink& sink, std::size_t* segment_end, SurfaceScratch& scratch);
  static void write(const h5::Group& g, const List& l);
  static List read(const h5::Group& g, int n, const CavityGeometry& geo);
  static void polygons(const CavityGeometry& geo, double z0, SurfaceMesh& m);
  static bool placement_free(const CavityGeometry& geo, double x, double y, double z, double radius) {
    bool free = true;
    for (const auto& o : geo.obstacles) free = free && SphereSurface{o}.overlap(x, y, z, radius) < 0;
    return free;
  }
  // not checked, as for the cone
  static bool contains(const CavityGeometry&, double, double, double) { return true; }
};

// ---- The registry ----------------------------------------------------------------------------

// One kind's list, a type of its own even where two kinds' List types coincide.
template <class Kind>
struct KindList {
  typename Kind::List list;
};

template <class... Kinds>
struct SurfaceRegistry {
  using Lists = std::tuple<KindList<Kinds>...>;
  static constexpr int kSegments = (Kinds::kSegments + ...);
  // f(Kind{}) for each kind, in the registry's order: the order of the contacts, and of the
  // F_part and dissipation sums (changing it changes the last bits of every result).
  template <class F>
  static void for_each(F&& f) {
    (f(Kinds{}), ...);
  }
};

// The cavity's surface kinds: the walls, the cone, the obstacles.
using Surfaces = SurfaceRegistry<BoxWalls, ConeWall, Obstacles>;
using SurfaceLists = Surfaces::Lists;

template <class Kind>
typename Kind::List& list_of(SurfaceLists& l) { return std::get<KindList<Kind>>(l).list; }
template <class Kind>
const typename Kind::List& list_of(const SurfaceLists& l) { return std::get<KindList<Kind>>(l).list; }

// A sphere of `radius` at (x, y, z) (cavity frame) clear of every surface, for placement.
inline bool placement_free(const CavityGeometry& geo, double x, double y, double z, double radius) {
  bool free = true;
  Surfaces::for_each([&](auto kind) { free = free && decltype(kind)::placement_free(geo, x, y, z, radius); });
  return free;
}
// A grain's centre (cavity frame) inside the cavity, for the escape watchdog.
inline bool cavity_contains(const CavityGeometry& geo, double x, double y, double zr) {
  bool in = true;
  Surfaces::for_each([&](auto kind) { in = in && decltype(kind)::contains(geo, x, y, zr); });
  return in;
}

}  // namespace gds
