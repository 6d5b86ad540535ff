#include "engine/surfaces/geometry.hpp"

#include <cmath>
#include <numbers>

namespace gds {

namespace {

ProfileSegment make_segment(Eigen::Vector2d a, Eigen::Vector2d b, Eigen::Vector2d toward_free) {
  ProfileSegment s{a, b, {}, b - a, (b - a).squaredNorm()};
  const Eigen::Vector2d t = (b - a).normalized();
  Eigen::Vector2d n(-t.y(), t.x());
  if (n.dot(toward_free) < 0) n = -n;
  s.normal = n;
  return s;
}

ConeProfile make_cone(const ConeConfig& c, double half_side) {
  ConeProfile p;
  const double R = 0.5 * c.diameter_m, h = c.height_m;
  const double cone_volume = std::numbers::pi / 3.0 * R * R * h;
  if (c.orientation == ConeOrientation::apex_up) {
    // Solid below the line from the base rim (R, 0) to the apex (0, h).
    p.segments.push_back(make_segment({R, 0.0}, {0.0, h}, {h, R}));
    p.rho_max = R;
    p.solid_volume_m3 = cone_volume;
  } else {
    // Funnel: the floor is filled up to height h except an inverted cone with its apex at the
    // floor centre and its mouth (radius R) at height h; outside the mouth a flat plateau at h
    // reaches the box corners.
    const double corner = std::sqrt(2.0) * half_side;
    p.segments.push_back(make_segment({0.0, 0.0}, {R, h}, {-h, R}));
    p.segments.push_back(make_segment({R, h}, {corner, h}, {0.0, 1.0}));
    p.rho_max = corner;
    p.solid_volume_m3 = 4.0 * half_side * half_side * h - cone_volume;
  }
  p.z_top = h;
  return p;
}

}  // namespace

std::vector<Obstacle> layered_obstacles(const ObstacleConfig& cfg, double half_side, double height) {
  std::vector<Obstacle> out;
  const double c = half_side - cfg.corner_offset_m;
  for (int k = 1; k <= cfg.layers; ++k) {
    const double z = k * height / (cfg.layers + 1);
    // Odd layers on the (+,+)/(-,-) diagonal, even layers on (+,-)/(-,+).
    const double sy = (k % 2 == 1) ? 1.0 : -1.0;
    out.push_back({{c, sy * c, z}, cfg.radius_m});
    out.push_back({{-c, -sy * c, z}, cfg.radius_m});
  }
  return out;
}

CavityGeometry build_geometry(const Scene& s) {
  CavityGeometry g;
  g.half_side_m = 0.5 * s.box.side_m;
  g.ceiling_m = s.box.height_m;
  g.has_cone = s.cone.enabled;
  if (g.has_cone) {
    g.cone = make_cone(s.cone, g.half_side_m);
    if (s.cone.raise_ceiling) g.ceiling_m += g.cone.solid_volume_m3 / (s.box.side_m * s.box.side_m);
  }
  switch (s.obstacles.layout) {
    case ObstacleLayout::none: break;
    // Layer heights follow the box height before any raise (§2.3: z_k = k 36.5r / 5).
    case ObstacleLayout::layered: g.obstacles = layered_obstacles(s.obstacles, g.half_side_m, s.box.height_m); break;
    case ObstacleLayout::list:  // one radius for all listed obstacles (obstacles.radius)
      g.obstacles = s.obstacles.list;
      for (auto& o : g.obstacles) o.radius_m = s.obstacles.radius_m;
      break;
  }
  return g;
}

double CavityGeometry::free_volume_m3() const {
  double v = 4.0 * half_side_m * half_side_m * ceiling_m;
  if (has_cone) v -= cone.solid_volume_m3;
  for (const auto& o : obstacles) v -= 4.0 / 3.0 * std::numbers::pi * o.radius_m * o.radius_m * o.radius_m;
  return v;
}

}  // namespace gds
