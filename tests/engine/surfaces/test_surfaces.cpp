// The surface kinds' registry (engine/surfaces/surfaces.hpp): every kind contributes its polygons, its
// placement test and its escape test through the one loop over Surfaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "engine/scene/scene_io.hpp"
#include "engine/system/stability.hpp"
#include "engine/surfaces/surfaces.hpp"
#include "engine/system/system.hpp"

namespace gds {
namespace {

std::size_t polys_of(const SurfaceMesh& m, SurfaceCode code) { return static_cast<std::size_t>(std::count(m.surface.begin(), m.surface.end(), code)); }

SurfaceMesh mesh_of(const CavityGeometry& g) {
  SurfaceMesh m;
  Surfaces::for_each([&](auto kind) { decltype(kind)::polygons(g, 0.0, m); });
  return m;
}

// Each preset's polygons, kind by kind: the box's 6 faces, the cone's 48 sectors per profile
// segment, 6 x 10 facets per obstacle (engine/README.md, walls_NNNNNN.vtp).
TEST(Surfaces, EveryKindWritesItsPolygons) {
  const SurfaceMesh flat = mesh_of(build_geometry(preset_scene("flat")));
  EXPECT_EQ(flat.offsets.size(), 6u);
  EXPECT_EQ(polys_of(flat, kSurfFloor), 1u);
  EXPECT_EQ(polys_of(flat, kSurfCeiling), 1u);
  EXPECT_EQ(polys_of(flat, kSurfSide), 4u);
  const CavityGeometry cone_geo = build_geometry(preset_scene("cone"));
  const SurfaceMesh cone = mesh_of(cone_geo);
  ASSERT_TRUE(cone_geo.has_cone);
  EXPECT_EQ(polys_of(cone, kSurfCone), 48u * cone_geo.cone.segments.size());
  const CavityGeometry obs_geo = build_geometry(preset_scene("obstacles"));
  ASSERT_EQ(obs_geo.obstacles.size(), 8u);
  const SurfaceMesh obs = mesh_of(obs_geo);
  EXPECT_EQ(polys_of(obs, kSurfObstacle), 8u * 60u);
  EXPECT_EQ(polys_of(obs, kSurfCone), 0u);
  EXPECT_EQ(obs.offsets.size(), 6u + 480u);
}

// Placement asks every kind: a site inside the cone or an obstacle is taken, one clear of them is free.
TEST(Surfaces, PlacementAsksEveryKind) {
  const Scene s = preset_scene("cone");
  const CavityGeometry g = build_geometry(s);
  const double r = s.particles.radius_m;
  EXPECT_FALSE(placement_free(g, 0.0, 0.0, 0.5 * g.cone.z_top, r));          // in the cone
  EXPECT_TRUE(placement_free(g, 0.0, 0.0, g.cone.z_top + 2.0 * r, r));       // above its apex
  const CavityGeometry o = build_geometry(preset_scene("obstacles"));
  const auto& c = o.obstacles[0].centre_m;
  EXPECT_FALSE(placement_free(o, c[0], c[1], c[2], r));                     // on an obstacle
  EXPECT_TRUE(placement_free(o, 0.0, 0.0, c[2], r));                        // on the axis, clear
}

// The escape watchdog asks cavity_contains: a grain past any box face is reported, by index.
TEST(Surfaces, EscapeWatchdogFlagsAGrainPastEachFace) {
  Scene s = preset_scene("flat");
  s.record.energy_balance = false;
  const CavityGeometry g = build_geometry(s);
  const double hs = g.half_side_m, H = g.ceiling_m;
  const double out[6][3] = {{0, 0, -1e-6}, {0, 0, H + 1e-6}, {-hs * 1.001, 0, H / 2}, {hs * 1.001, 0, H / 2}, {0, -hs * 1.001, H / 2}, {0, hs * 1.001, H / 2}};
  for (const auto& p : out) {
    System sys(s);
    auto& x = sys.grains().x;
    for (int i = 0; i < x.rows(); ++i) x.row(i) << 0.0, 0.0, H / 2;
    x.row(7) << p[0], p[1], p[2];
    const std::string verdict = StabilityWatch(s, sys).periodic();
    EXPECT_NE(verdict.find("grain 7 left the cavity"), std::string::npos) << verdict;
  }
  System sys(s);
  auto& x = sys.grains().x;
  for (int i = 0; i < x.rows(); ++i) x.row(i) << 0.99 * hs, -0.99 * hs, 0.99 * H;
  EXPECT_EQ(StabilityWatch(s, sys).periodic(), "");
}

}  // namespace
}  // namespace gds
