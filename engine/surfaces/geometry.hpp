#pragma once
// The cavity in its own frame (x, y centred on the axis, floor at z = 0), resolved from a Scene:
// the box walls, the cone as an axisymmetric profile and the fixed obstacles (MODEL.md §2).
// Everything here is fixed to the primary mass and moves with it.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/scene/scene.hpp"

namespace gds {

// A straight segment of the cone's profile in the (rho, z) half-plane. The solid lies on the
// side opposite to `normal` (a unit vector in (rho, z) pointing into the free space).
struct ProfileSegment {
  Eigen::Vector2d a, b;   // end points (rho, z)
  Eigen::Vector2d normal;
  Eigen::Vector2d ab;     // b - a and its squared length, kept for cone_distance (the same numbers
  double ab2 = 0;         // as computed at each call; computing them there made a cone cell 1.5-2 % slower)
};

struct ConeProfile {
  std::vector<ProfileSegment> segments;  // 1 (apex up) or 2 (funnel: cone + rim plateau)
  double rho_max = 0;                    // profile extends to here (the funnel plateau: box corner)
  double z_top = 0;                      // no cone material above this height
  double solid_volume_m3 = 0;            // volume taken from the box
};

struct CavityGeometry {
  double half_side_m = 0;    // side walls at x, y = +-half_side
  double ceiling_m = 0;      // ceiling height (raised for the cone if asked)
  bool has_cone = false;
  ConeProfile cone;
  std::vector<Obstacle> obstacles;

  double free_volume_m3() const;  // box volume minus cone minus obstacles (analytic)
};

CavityGeometry build_geometry(const Scene& scene);

// Obstacle centres of the layered layout of §2.3 (used by build_geometry and the tests).
std::vector<Obstacle> layered_obstacles(const ObstacleConfig& cfg, double half_side_m, double height_m);

// One segment's part of cone_distance: (best, dir) becomes this segment's distance and direction
// where it is closer. On the segment's interior the distance is signed along the normal (negative
// once a centre has crossed the surface, which the overlap check then flags); at an end point it
// is the distance to that point. Written without a branch, so that a loop over many points
// vectorises (the numbers of the Eigen form, (p - a).dot(b - a) / |b - a|^2 etc., lane by lane).
inline void closer_segment(const ProfileSegment& s, double rho, double z, double& best, double& dir_rho, double& dir_z) {
  const double t = std::clamp(((rho - s.a.x()) * s.ab.x() + (z - s.a.y()) * s.ab.y()) / s.ab2, 0.0, 1.0);
  const double d_rho = rho - (s.a.x() + t * s.ab.x()), d_z = z - (s.a.y() + t * s.ab.y());
  const bool interior = t > 0.0 && t < 1.0;
  const double dist = interior ? d_rho * s.normal.x() + d_z * s.normal.y() : std::sqrt(d_rho * d_rho + d_z * d_z);
  const bool along_normal = interior || dist == 0.0;
  const bool closer = dist < best;
  best = closer ? dist : best;
  dir_rho = closer ? (along_normal ? s.normal.x() : d_rho / dist) : dir_rho;
  dir_z = closer ? (along_normal ? s.normal.y() : d_z / dist) : dir_z;
}

// Closest point of a cone profile to the point (rho, z): returns the distance and writes the
// unit direction, in (rho, z), from the surface to the point. The point is assumed to be in the
// free space (a grain's centre).
inline double cone_distance(const ConeProfile& cone, double rho, double z, Eigen::Vector2d& dir) {
  double best = std::numeric_limits<double>::infinity(), dir_rho = 0.0, dir_z = 0.0;
  for (const auto& s : cone.segments) closer_segment(s, rho, z, best, dir_rho, dir_z);
  dir = {dir_rho, dir_z};
  return best;
}

}  // namespace gds
