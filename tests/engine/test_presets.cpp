// MODEL.md §2: the three cavities, and a driven run that keeps every grain inside.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/geometry.hpp"
#include "engine/run.hpp"
#include "engine/scene_io.hpp"

namespace gds {
namespace {

constexpr double r = 0.003;

TEST(Presets, FlatBoxVolume) {
  const CavityGeometry g = build_geometry(preset_scene("flat"));
  EXPECT_NEAR(2 * g.half_side_m, 12.25 * r, 1e-15);
  EXPECT_NEAR(g.ceiling_m, 36.5 * r, 1e-15);
  EXPECT_NEAR(g.free_volume_m3() / (r * r * r), 12.25 * 12.25 * 36.5, 1e-9);
  EXPECT_TRUE(g.obstacles.empty());
  EXPECT_FALSE(g.has_cone);
}

// §2.2: the cone takes pi/3 (6.125r)^2 (12.25r) = 481.26 r^3; the ceiling rises to 39.707r so
// the free volume equals the flat box's.
TEST(Presets, ConeRaisedCeilingKeepsFreeVolume) {
  const CavityGeometry g = build_geometry(preset_scene("cone"));
  EXPECT_NEAR(g.cone.solid_volume_m3 / (r * r * r), 481.26, 0.01);
  EXPECT_NEAR(g.ceiling_m / r, 39.707, 0.0005);
  EXPECT_NEAR(g.free_volume_m3(), build_geometry(preset_scene("flat")).free_volume_m3(), 1e-15);
  // the apex is on the axis at 12.25r, the base rim on the floor at radius 6.125r
  Eigen::Vector2d dir;
  EXPECT_NEAR(cone_distance(g.cone, 0.0, 12.25 * r + 0.5 * r, dir), 0.5 * r, 1e-15);
  EXPECT_NEAR(dir.y(), 1.0, 1e-15);
  // a point at height h/2 outside the surface: distance along the surface normal
  const double h = 12.25 * r, R = 6.125 * r, rho = R / 2 + 1e-3;
  const double expected = (rho - R / 2) * h / std::hypot(h, R);
  EXPECT_NEAR(cone_distance(g.cone, rho, h / 2, dir), expected, 1e-15);
}

// §2.3: 8 obstacles of radius 0.25r in 4 layers at z_k = k 36.5r/5, 2r from both nearest
// walls, on alternating diagonals.
TEST(Presets, ObstaclePositions) {
  const CavityGeometry g = build_geometry(preset_scene("obstacles"));
  ASSERT_EQ(g.obstacles.size(), 8u);
  const double c = 6.125 * r - 2 * r;
  for (int k = 1; k <= 4; ++k) {
    const auto& a = g.obstacles[2 * (k - 1)];
    const auto& b = g.obstacles[2 * (k - 1) + 1];
    EXPECT_NEAR(a.centre_m[2], k * 36.5 * r / 5, 1e-15);
    EXPECT_NEAR(b.centre_m[2], k * 36.5 * r / 5, 1e-15);
    EXPECT_NEAR(a.radius_m, 0.25 * r, 1e-18);
    EXPECT_NEAR(std::abs(a.centre_m[0]), c, 1e-15);
    EXPECT_NEAR(std::abs(a.centre_m[1]), c, 1e-15);
    EXPECT_NEAR(a.centre_m[0], -b.centre_m[0], 1e-15);  // opposite corners
    EXPECT_NEAR(a.centre_m[1], -b.centre_m[1], 1e-15);
    // the diagonal alternates: sign of x*y flips from layer to layer
    EXPECT_EQ(a.centre_m[0] * a.centre_m[1] > 0, k % 2 == 1);
  }
}

// A driven run of each preset (250 grains, U = 0.75r, 15 Hz; short, coarse dt): every grain
// stays inside the cavity at every step (checked each step), the run is stable, and the
// same seed gives bit-identical results.
class DrivenPreset : public ::testing::TestWithParam<const char*> {};

TEST_P(DrivenPreset, GrainsStayInsideAndRunIsDeterministic) {
  Scene s = preset_scene(GetParam());
  s.time.dt_s = 5e-7;
  s.time.duration_s = 0.2;
  s.time.transient_s = 0.1;
  s.checks.check_interval_steps = 1;
  s.record.signals = {Signal::z};
  validate_scene(s);
  const RunResult a = run_scene(s);
  ASSERT_EQ(a.status, RunStatus::completed) << a.failure.reason;
  EXPECT_GT(a.fundamentals.A_G_over_g, 1.0) << "the grains must be driven off the floor";
  EXPECT_LT(a.provenance.max_overlap_m, 0.02 * r);
  RunOptions o;
  o.settled = a.settled;
  const RunResult b = run_scene(s, o);
  EXPECT_EQ(a.fundamentals.eta, b.fundamentals.eta);
  EXPECT_EQ(a.fundamentals.mass_ratio, b.fundamentals.mass_ratio);
  EXPECT_EQ(a.signals[static_cast<int>(Signal::z)], b.signals[static_cast<int>(Signal::z)]);
}

INSTANTIATE_TEST_SUITE_P(AllPresets, DrivenPreset, ::testing::Values("flat", "cone", "obstacles"));

}  // namespace
}  // namespace gds
