// Scene files: presets, overrides, round trip, and bad input named by key, value and rule.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "engine/common/input_error.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "scene_errors.hpp"

namespace gds {
namespace {

TEST(SceneIo, ResolvedSceneRoundTrips) {
  for (const auto& name : preset_names()) {
    const Scene a = preset_scene(name);
    const std::string text = scene_to_toml(a);
    const Scene b = parse_scene_toml("preset = \"" + name + "\"\n" + text.substr(text.find('\n') + 1));
    EXPECT_EQ(scene_to_toml(b), text) << name;
  }
}

TEST(SceneIo, LengthsInUnitsOfTheRadius) {
  const Scene s = parse_scene_toml("[drive]\namplitude_r = 1.5\n[box]\nside_r = 14\n[particles]\nradius = 0.002\n");
  EXPECT_DOUBLE_EQ(s.drive.amplitude_m, 1.5 * 0.002);
  EXPECT_DOUBLE_EQ(s.box.side_m, 14 * 0.002);
}

TEST(SceneIo, ExplicitObstaclesAndFunnel) {
  const Scene s = parse_scene_toml(
      "preset = \"flat\"\n[obstacles]\nradius_r = 0.5\npositions_r = [[0, 0, 10], [2, 2, 20]]\n"
      "[cone]\nenabled = true\norientation = \"funnel\"\nheight_r = 6\n");
  EXPECT_EQ(s.obstacles.layout, ObstacleLayout::list);
  ASSERT_EQ(s.obstacles.list.size(), 2u);
  EXPECT_DOUBLE_EQ(s.obstacles.list[1].centre_m[2], 0.06);
  EXPECT_EQ(s.cone.orientation, ConeOrientation::funnel);
}

// (the key named may be a longer one under `key`)
void expect_error(const std::string& toml, const std::string& key, const std::string& rule_part) {
  test::expect_scene_error(toml, key, rule_part, true);
}

TEST(SceneIo, BadInputNamesKeyValueAndRule) {
  expect_error("[contact]\nmuu = 0.3\n", "contact.muu", "did you mean contact.mu?");
  expect_error("[contcat]\nmu = 0.3\n", "contcat", "unknown key");
  expect_error("[contact]\nmu = \"high\"\n", "contact.mu", "must be a number");
  expect_error("[contact]\nmu = nan\n", "contact.mu", "must be finite");
  expect_error("[time]\ndt = inf\n", "time.dt", "must be finite");
  expect_error("[time]\ndt = -1e-7\n", "time.dt", "must be > 0");
  expect_error("[time]\ndt = 0\n", "time.dt", "must be > 0");
  expect_error("[particles]\ncount = 2.5\n", "particles.count", "must be an integer");
  expect_error("[particles]\ncount = 5000\n", "particles.count", "at most 50 %");
  expect_error("[particles]\npoisson_ratio = 0.7\n", "particles.poisson_ratio", "(-1, 0.5)");
  expect_error("[time]\ndt = 1e-5\n", "time.dt", "stability bound");
  expect_error("[time]\ntransient = 9\n", "time.transient", "shorter than time.duration");
  expect_error("[obstacles]\npositions = [[0.1, 0, 0.05]]\n", "obstacles.positions[0]", "inside the cavity");
  expect_error("[obstacles]\npositions = [[0, 0, 0.05], [0, 0, 0.0501]]\n", "obstacles.positions[1]", "overlaps obstacle 0");
  expect_error("[cone]\nenabled = true\nraise_ceiling = false\nheight_r = 36\n", "cone.height", "below the ceiling");
  expect_error("[cone]\nenabled = true\ndiameter_r = 20\n", "cone.diameter", "must not exceed the box side");
  expect_error("[cone]\norientation = \"sideways\"\n", "cone.orientation", "apex_up, funnel");
  expect_error("preset = \"round\"\n", "preset", "valid presets: flat, cone, obstacles");
  expect_error("[record]\nsignals = [\"z\", \"speed\"]\n", "record.signals", "unknown signal");
  expect_error("[drive\nfrequency = 15\n", "scene:1:", "malformed TOML");
}

// time.periods / time.transient_periods count drive periods whatever f (a frequency axis keeps
// the number of measured periods); they are checked like the seconds they replace.
TEST(SceneIo, DurationInDrivePeriods) {
  Scene s = parse_scene_toml("[time]\nperiods = 30\ntransient_periods = 3\n[drive]\nfrequency = 12\n");
  EXPECT_DOUBLE_EQ(driven_time_s(s), 2.5);
  EXPECT_DOUBLE_EQ(transient_time_s(s), 0.25);
  apply_scene_override(s, "drive.frequency", toml::value<double>(15.0));
  EXPECT_DOUBLE_EQ(driven_time_s(s), 2.0);
  expect_error("[time]\nperiods = 30\ntransient_periods = 30\n", "time.transient_periods", "shorter than the driven time");
  expect_error("[time]\nperiods = -4\n", "time.periods", ">= 0");
  expect_error("[time]\nperiods = 2.5\n", "time.periods", "must be an integer");
}

// The recorder measures exactly periods - transient_periods whole periods, and a run counted in
// periods is bit-identical to the same run given in seconds (empty cavity: fast).
TEST(SceneIo, RunCountedInPeriodsEqualsRunInSeconds) {
  Scene a = parse_scene_toml("[particles]\ncount = 0\n[time]\nperiods = 8\ntransient_periods = 3\n");
  Scene b = a;
  b.time.periods = b.time.transient_periods = 0;
  b.time.duration_s = 8.0 / b.drive.frequency_Hz;
  b.time.transient_s = 3.0 / b.drive.frequency_Hz;
  const RunResult ra = run_scene(a), rb = run_scene(b);
  EXPECT_EQ(ra.fundamentals.periods, 5);
  EXPECT_EQ(ra.fundamentals.A_F, rb.fundamentals.A_F);
  EXPECT_EQ(ra.fundamentals.phi_G, rb.fundamentals.phi_G);
  EXPECT_EQ(ra.t.size(), rb.t.size());
}

// The paper's protocol stays one key away; keys given with it override it in any order.
TEST(SceneIo, TimeProtocols) {
  const Scene fast = parse_scene_toml("");
  EXPECT_DOUBLE_EQ(fast.time.dt_s, 1e-6);
  EXPECT_EQ(fast.time.velocity_estimate, VelocityEstimate::predicted);
  const Scene paper = parse_scene_toml("[time]\nduration = 2.0\nprotocol = \"paper\"\n");
  EXPECT_DOUBLE_EQ(paper.time.dt_s, 8.75e-8);
  EXPECT_EQ(paper.time.velocity_estimate, VelocityEstimate::half_step);
  EXPECT_DOUBLE_EQ(paper.time.duration_s, 2.0);
  expect_error("[time]\nprotocol = \"slow\"\n", "time.protocol", "fast, paper");
}

TEST(SceneIo, OverrideByDottedKey) {
  Scene s = preset_scene("flat");
  auto t = toml::parse("v = 0.5");
  apply_scene_override(s, "drive.amplitude_r", *t.get("v"));
  EXPECT_DOUBLE_EQ(s.drive.amplitude_m, 0.0015);
  EXPECT_THROW(apply_scene_override(s, "drive.amplitud", *t.get("v")), InputError);
}

}  // namespace
}  // namespace gds
