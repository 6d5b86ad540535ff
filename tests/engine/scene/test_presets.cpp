// MODEL.md §2: the three cavities, and a driven run that keeps every grain inside.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>
#include <numbers>
#include <string>

#include "engine/surfaces/geometry.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/surfaces/surfaces.hpp"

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

// The cone's distance as geometry says it, in Eigen's vector form: the closest point of each
// profile segment (the projection onto ab clamped to the segment), the signed distance along the
// normal on the interior, the distance to the end point at an end; the closest segment wins. The
// force loop's branch-free batch (cone_overlaps, the one a step uses) must give these numbers bit
// for bit, or the digests of every cone run change.
double readable_cone_overlap(const ConeProfile& cone, double x, double y, double z, double radius, Eigen::Vector3d& n) {
  const double rho = std::hypot(x, y);
  const Eigen::Vector2d p(rho, z);
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d dir(0, 0);
  for (const auto& s : cone.segments) {
    const Eigen::Vector2d ab = s.b - s.a;
    const double t = std::clamp((p - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d d = p - (s.a + t * ab);
    const bool interior = t > 0.0 && t < 1.0;
    const double dist = interior ? d.dot(s.normal) : d.norm();
    if (dist < best) {
      best = dist;
      dir = interior || dist == 0.0 ? s.normal : Eigen::Vector2d(d / dist);
    }
  }
  const double ex = rho > 0 ? x / rho : 1.0, ey = rho > 0 ? y / rho : 0.0;
  n = Eigen::Vector3d(dir.x() * ex, dir.x() * ey, dir.y());
  return radius - best;
}

TEST(Presets, ConeOverlapsInBatchAreTheClosestPointsBitForBit) {
  for (const char* orientation : {"apex_up", "funnel"}) {
    Scene s = preset_scene("cone");
    s.cone.orientation = std::string(orientation) == "funnel" ? ConeOrientation::funnel : ConeOrientation::apex_up;
    const CavityGeometry g = build_geometry(s);
    const std::size_t segments = g.cone.segments.size();
    ASSERT_EQ(segments, std::string(orientation) == "funnel" ? 2u : 1u);
    // random points over the box up to the cone's top, plus the axis, the end points and the
    // points straight above and beside them (t exactly 0 or 1)
    std::vector<double> x, y, z;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> side(-g.half_side_m, g.half_side_m), up(-0.5 * r, g.cone.z_top + 2 * r);
    for (int k = 0; k < 4000; ++k) {
      x.push_back(side(rng));
      y.push_back(side(rng));
      z.push_back(up(rng));
    }
    for (const auto& seg : g.cone.segments)
      for (const Eigen::Vector2d& e : {seg.a, seg.b})
        for (const double dz : {0.0, 0.5 * r, -0.5 * r})
          for (const double drho : {0.0, 0.5 * r}) {
            x.push_back(e.x() + drho);
            y.push_back(0.0);
            z.push_back(e.y() + dz);
          }
    x.push_back(0.0); y.push_back(0.0); z.push_back(g.cone.z_top + r);  // on the axis
    const std::size_t n = x.size();
    std::vector<double> rho(n), A(n), nx(n), ny(n), nz(n);
    for (std::size_t q = 0; q < n; ++q) rho[q] = std::hypot(x[q], y[q]);
    if (segments == 1) cone_overlaps<1>(n, g.cone.segments.data(), r, x.data(), y.data(), z.data(), rho.data(), A.data(), nx.data(), ny.data(), nz.data());
    else cone_overlaps<2>(n, g.cone.segments.data(), r, x.data(), y.data(), z.data(), rho.data(), A.data(), nx.data(), ny.data(), nz.data());
    int touching = 0;
    for (std::size_t q = 0; q < n; ++q) {
      Eigen::Vector3d want;
      const double a = readable_cone_overlap(g.cone, x[q], y[q], z[q], r, want);
      ASSERT_EQ(A[q], a) << orientation << " point " << q;
      ASSERT_EQ(nx[q], want.x()) << orientation << " point " << q;
      ASSERT_EQ(ny[q], want.y()) << orientation << " point " << q;
      ASSERT_EQ(nz[q], want.z()) << orientation << " point " << q;
      Eigen::Vector3d one;  // and the one-at-a-time form (placement, the lists, validation)
      ASSERT_EQ(ConeSurface{g.cone}.overlap(x[q], y[q], z[q], r, one), a);
      ASSERT_EQ(one, want);
      touching += a > 0;
    }
    EXPECT_GT(touching, 100) << orientation;  // the points do reach the surface
  }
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

// Every number MODEL.md gives as the paper's default, in every preset, as a literal of the page:
// §1 table (M, K, C, g, the drive f = 15 Hz in the spring-mass mode), §2 (steel walls, the three
// cavities), §3 table (N, r, density, E, nu, mu, gamma_n, gamma_t).
TEST(Presets, EveryValueOfModelMd) {
  for (const char* name : {"flat", "cone", "obstacles"}) {
    SCOPED_TRACE(name);
    const Scene s = preset_scene(name);
    EXPECT_EQ(s.primary.mass_kg, 2.37);              // §1: M = 2.37 kg
    EXPECT_EQ(s.primary.stiffness_N_per_m, 21500.0); // §1: K = 21500 N/m
    EXPECT_EQ(s.primary.damping_N_s_per_m, 7.6);     // §1: C = 7.6 N s/m
    EXPECT_EQ(s.gravity_m_per_s2, 9.8);              // §1: g = 9.8 m/s^2
    EXPECT_EQ(s.drive.mode, DriveMode::spring_mass); // §1: platform u = U cos(wt), eq. (1)
    EXPECT_EQ(s.drive.frequency_Hz, 15.0);           // §1: f = 15 Hz
    EXPECT_GE(s.drive.amplitude_m, 0.05 * 0.003);    // §1: U swept from about 0.05r ...
    EXPECT_LE(s.drive.amplitude_m, 2.0 * 0.003);     //     ... to 2r
    EXPECT_EQ(s.particles.count, 250);                // §3: 250 particles
    EXPECT_EQ(s.particles.radius_m, 0.003);           // §3: r = 3 mm
    EXPECT_EQ(s.particles.density_kg_per_m3, 8030.0); // §3: 8030 kg/m^3
    EXPECT_EQ(s.particles.youngs_modulus_Pa, 2.03e11);// §3: E = 2.03e11 N/m^2
    EXPECT_EQ(s.particles.poisson_ratio, 0.28);       // §3: nu = 0.28
    EXPECT_EQ(s.walls.youngs_modulus_Pa, 2.03e11);    // §2: all walls steel, same E ...
    EXPECT_EQ(s.walls.poisson_ratio, 0.28);           //     ... and nu as the grains
    EXPECT_EQ(s.contact.mu, 0.3);                     // §3: mu = 0.3
    EXPECT_EQ(s.contact.gamma_n, 3.660e3);            // §3: gamma_n = 3.660e3 kg s^-1 m^-1/2
    EXPECT_EQ(s.contact.gamma_t, 1.098e4);            // §3: gamma_t = 1.098e4 kg s^-1 m^-1/2
    // §3: particle mass 9.0817e-4 kg, m_p = 0.22704 kg (from the rounded figures of the page)
    const double m = 8030.0 * 4.0 / 3.0 * std::numbers::pi * 0.003 * 0.003 * 0.003;
    EXPECT_NEAR(m, 9.0817e-4, 0.00005e-4);
    EXPECT_NEAR(250 * m, 0.22704, 0.000005);
    // §1: f0 = sqrt(K/M)/(2 pi) = 15.16 Hz
    EXPECT_NEAR(std::sqrt(s.primary.stiffness_N_per_m / s.primary.mass_kg) / (2 * std::numbers::pi), 15.16, 0.005);
    // §2: every cavity is the 12.25r x 12.25r box of height 36.5r, floor at 0
    const CavityGeometry g = build_geometry(s);
    EXPECT_NEAR(s.box.side_m, 12.25 * 0.003, 1e-15);
    EXPECT_NEAR(s.box.height_m, 36.5 * 0.003, 1e-15);
    EXPECT_NEAR(2 * g.half_side_m, 12.25 * 0.003, 1e-15);
    const std::string n = name;
    EXPECT_EQ(g.has_cone, n == "cone");
    EXPECT_EQ(g.obstacles.size(), n == "obstacles" ? 8u : 0u);
    if (n == "flat" || n == "obstacles") {
      EXPECT_NEAR(g.ceiling_m, 36.5 * 0.003, 1e-15);
    }
    if (n == "cone") {
      // §2.2: cone height 12.25r, base diameter 12.25r, apex up, ceiling at 39.707r
      EXPECT_EQ(s.cone.height_m, 12.25 * 0.003);
      EXPECT_EQ(s.cone.diameter_m, 12.25 * 0.003);
      EXPECT_EQ(s.cone.orientation, ConeOrientation::apex_up);
      EXPECT_NEAR(g.ceiling_m, 39.707 * 0.003, 0.0005 * 0.003);
      EXPECT_NEAR(g.cone.solid_volume_m3, 481.26 * 0.003 * 0.003 * 0.003, 0.005 * 0.003 * 0.003 * 0.003);
    }
    if (n == "obstacles") {
      // §2.3: radius 0.25r, z_k = k 36.5r/5 (k = 1..4, two per layer), centres 2r from both nearest walls
      for (int q = 0; q < 8; ++q) {
        const auto& o = g.obstacles[q];
        const int k = q / 2 + 1;
        EXPECT_NEAR(o.radius_m, 0.25 * 0.003, 1e-18);
        EXPECT_NEAR(o.centre_m[2], k * 36.5 * 0.003 / 5, 1e-15);
        EXPECT_NEAR(6.125 * 0.003 - std::abs(o.centre_m[0]), 2 * 0.003, 1e-15);
        EXPECT_NEAR(6.125 * 0.003 - std::abs(o.centre_m[1]), 2 * 0.003, 1e-15);
      }
    }
  }
}

}  // namespace
}  // namespace gds
