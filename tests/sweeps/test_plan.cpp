// Plan expansion: grid product, ranges, explicit points, replicate seeds, stable ids, bad plans.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"
#include "sweeps/plan.hpp"
#include "sweeps/store.hpp"
#include "tiny.hpp"

using namespace gds;
using namespace gds::sweep;

namespace {

std::set<std::string> ids(const Plan& p) {
  std::set<std::string> out;
  for (const auto& r : p.runs) out.insert(r.id);
  return out;
}


}  // namespace

TEST(Plan, GridIsTheProductLastAxisFastest) {
  const Plan p = parse_plan(tiny::plan());
  ASSERT_EQ(p.runs.size(), 8u);
  ASSERT_EQ(p.axes.size(), 3u);
  EXPECT_EQ(p.axes[0].key, "geometry");
  EXPECT_EQ(p.axes[1].key, "U_r");
  EXPECT_EQ(p.axes[2].key, "f");
  EXPECT_EQ(ids(p).size(), 8u);
  // last axis fastest
  EXPECT_EQ(p.runs[0].geometry, "flat");
  EXPECT_DOUBLE_EQ(p.runs[0].scene.drive.frequency_Hz, 12.0);
  EXPECT_DOUBLE_EQ(p.runs[1].scene.drive.frequency_Hz, 15.0);
  EXPECT_DOUBLE_EQ(p.runs[2].scene.drive.amplitude_m, 1.5 * 0.003);
  EXPECT_EQ(p.runs[4].geometry, "obstacles");
  EXPECT_EQ(p.runs[4].scene.obstacles.layout, ObstacleLayout::layered);
  // [set] applies to every run, including the geometry scenes
  for (const auto& r : p.runs) {
    EXPECT_EQ(r.scene.particles.count, 20);
    EXPECT_TRUE(r.valid) << r.invalid_reason;
    EXPECT_EQ(r.id, run_id(r.scene));
    EXPECT_EQ(r.id.size(), 16u);
    EXPECT_GT(r.cost, 0);
  }
}

TEST(Plan, LinearLogAndReplicateRanges) {
  const Plan p = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet +
                            "[axes]\nU_r = { lin = [0.5, 1.5], n = 3 }\nf = { log = [10.0, 40.0], n = 3 }\nseed = { replicates = 2, first = 7 }\n");
  ASSERT_EQ(p.runs.size(), 18u);
  std::set<double> U, f;
  std::set<std::uint64_t> seeds;
  for (const auto& r : p.runs) {
    U.insert(r.scene.drive.amplitude_m / 0.003);
    f.insert(r.scene.drive.frequency_Hz);
    seeds.insert(r.scene.seed);
  }
  ASSERT_EQ(U.size(), 3u);
  EXPECT_NEAR(*std::next(U.begin()), 1.0, 1e-12);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(*f.begin(), 10.0);   // ends exact
  EXPECT_EQ(*f.rbegin(), 40.0);
  EXPECT_NEAR(*std::next(f.begin()), 20.0, 1e-12);
  EXPECT_EQ(seeds, (std::set<std::uint64_t>{7, 8}));
}

TEST(Plan, IntegerLinearRangeGivesIntegers) {
  const Plan p = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet + "[axes]\n\"particles.count\" = { lin = [10, 30], n = 3 }\n");
  ASSERT_EQ(p.runs.size(), 3u);
  EXPECT_EQ(p.runs[1].scene.particles.count, 20);
}

TEST(Plan, DottedAndQuotedKeysAndAliasesAgree) {
  const Plan a = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet + "[axes]\ndrive.amplitude_r = [0.5]\ncontact.mu = [0.1, 0.5]\n");
  const Plan b = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet + "[axes]\nU_r = [0.5]\n\"contact.mu\" = [0.1, 0.5]\n");
  EXPECT_EQ(ids(a), ids(b));
}

TEST(Plan, ExplicitPointsAndDuplicates) {
  const std::string points = R"(
[[points]]
geometry = "obstacles"
U_r = 3.0
f = 15.0

[[points]]
U_r = 0.5
f = 12.0
)";
  const Plan p = parse_plan(tiny::plan("", points));
  // the second point is the grid's first run: merged
  EXPECT_EQ(p.runs.size(), 9u);
  EXPECT_EQ(p.duplicates, 1u);
  EXPECT_EQ(p.runs.back().geometry, "obstacles");
  EXPECT_DOUBLE_EQ(p.runs.back().scene.drive.amplitude_m, 3.0 * 0.003);
  EXPECT_EQ(p.runs.back().scene.particles.count, 20);  // [set] applies to points too
}

TEST(Plan, IdsAreStableAcrossAxisOrderAndPlans) {
  const Plan a = parse_plan(tiny::plan());
  const Plan b = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet + "\n[axes]\nf = [15.0, 12.0]\nU_r = [1.5, 0.5]\ngeometry = [\"obstacles\", \"flat\"]\n");
  EXPECT_EQ(ids(a), ids(b));
  // the same point given as an explicit point has the same id
  const Plan c = parse_plan(std::string("base = \"flat\"\n") + tiny::kSet + "\n[[points]]\ngeometry = \"obstacles\"\nU_r = 1.5\nf = 12.0\n");
  ASSERT_EQ(c.runs.size(), 1u);
  EXPECT_TRUE(ids(a).count(c.runs[0].id));
  // and a change of any scene key changes the id
  const Plan d = parse_plan(tiny::plan("\"contact.mu\" = [0.31]\n"));
  for (const auto& id : ids(d)) EXPECT_FALSE(ids(a).count(id));
}

// The run id is taken from the identity text, where the skins (which change no result) stand at
// the defaults every stored sweep was run with: the presets keep the ids they had when the id was
// the hash of the full text (FNV-1a of `gdsweep scene PRESET` before the skins were marked), and
// no skin changes them; any other key does.
TEST(Plan, SkinsAreNotPartOfTheRunId) {
  const std::pair<const char*, const char*> before[] = {{"flat", "dad6d15ff6c7445c"}, {"cone", "0cad56b2d4a6544f"}, {"obstacles", "fcaf1789e8489d2b"}};
  for (const auto& [preset, id] : before) {
    Scene s = preset_scene(preset);
    const double r = s.particles.radius_m;
    s.neighbor.skin_m = 0.3 * r;
    s.neighbor.inner_skin_m = 0.03 * r;
    EXPECT_EQ(run_id(s), id) << preset;
    EXPECT_EQ(run_id(preset_scene(preset)), id) << preset << " at the default skins";
    s.neighbor.skin_m = 1.7 * r;
    s.neighbor.inner_skin_m = 0.4 * r;
    EXPECT_EQ(run_id(s), id) << preset;
    s.contact.mu += 0.01;
    EXPECT_NE(run_id(s), id) << preset;
  }
}

TEST(Plan, NoAxesIsTheBaseAlone) {
  const Plan p = parse_plan(std::string("base = \"cone\"\n") + tiny::kSet);
  ASSERT_EQ(p.runs.size(), 1u);
  EXPECT_TRUE(p.runs[0].scene.cone.enabled);
  EXPECT_EQ(p.runs[0].id, hex64(p.base_hash));
}

TEST(Plan, BadPlansNameTheKey) {
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = []\n")), "axes.contact.mu");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.muu\" = [0.1]\n")), "axes.contact.muu");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"drive.amplitud_r\" = [0.1]\n")), "axes.drive.amplitud_r");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = { lin = [0.1, 0.2] }\n")), "axes.contact.mu.n");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = { lin = [0.1, 0.2], n = 0 }\n")), "axes.contact.mu.n");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = { log = [0.0, 0.2], n = 3 }\n")), "axes.contact.mu.log");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = [-1.0]\n")), "axes.contact.mu");
  EXPECT_EQ(tiny::plan_error_key(tiny::plan("\"contact.mu\" = [\"high\"]\n")), "axes.contact.mu");
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"flat\"\naxis = 3\n")), "axis");
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"nosuchpreset\"\n")), "base");
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"flat\"\n[set]\n\"particles.cout\" = 3\n")), "set.particles.cout");
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"flat\"\n[[points]]\n\"contact.nu\" = 3\n")), "points[0].contact.nu");
  EXPECT_EQ(tiny::plan_error_key(std::string("base = \"flat\"\n[axes]\ngeometry = [\"flat\", 3]\n")), "axes.geometry");
  // the unknown-key message suggests the right key
  try {
    parse_plan(tiny::plan("\"contact.muu\" = [0.1]\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean contact.mu"), std::string::npos) << e.what();
  }
}

TEST(Plan, InvalidPointsAreMarkedNotFatal) {
  // transient longer than the duration: this point breaks a rule; the rest of the plan is fine
  const Plan p = parse_plan(tiny::plan("\"time.transient\" = [0.05, 0.5]\n"));
  ASSERT_EQ(p.runs.size(), 16u);
  std::size_t invalid = 0;
  for (const auto& r : p.runs)
    if (!r.valid) {
      ++invalid;
      EXPECT_NE(r.invalid_reason.find("time.transient"), std::string::npos);
    }
  EXPECT_EQ(invalid, 8u);
}

TEST(Plan, ManifestColumnsResolveAliasesAndUnits) {
  const Plan p = parse_plan(tiny::plan("\"contact.mu\" = [0.2]\n\"cone.orientation\" = [\"funnel\"]\n"));
  const Manifest m = make_manifest(p);
  EXPECT_EQ(m.numeric_columns, (std::vector<std::string>{"U", "U_r", "f", "seed", "contact.mu"}));
  EXPECT_EQ(m.text_columns, (std::vector<std::string>{"geometry", "cone.orientation"}));
  ASSERT_EQ(m.runs.size(), 8u);
  EXPECT_DOUBLE_EQ(m.runs[2].numbers[0], 1.5 * 0.003);
  EXPECT_DOUBLE_EQ(m.runs[2].numbers[1], 1.5);
  EXPECT_EQ(m.runs[2].texts[1], "funnel");
}

TEST(Plan, SceneDifferencesNameTheKeys) {
  Scene a = preset_scene("flat"), b = a;
  b.time.duration_s = 0.5;
  const auto d = scene_differences(a, b);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].rfind("time.duration", 0), 0u) << d[0];
}
