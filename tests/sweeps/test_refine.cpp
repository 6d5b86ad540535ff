// Refinement as a plan mode ([refine], sweeps/refine.hpp), on a synthetic response with a known
// boundary (tests/sweeps/refine_synthetic.hpp: no DEM, SweepOptions::synthetic): the lattice is
// the uniform finest plan's (same ids), the refined sweep finds the boundary cells the uniform
// finest grid finds with a quarter of its runs or fewer, geometries are refined separately and
// seeds pooled, a stopped sweep resumes without rerunning a point, a finer plan reuses a coarser
// one's points, and bad [refine] input is refused naming key, value and rule.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "engine/common/input_error.hpp"
#include "refine_synthetic.hpp"
#include "sweeps/maps.hpp"
#include "sweeps/refine.hpp"
#include "sweeps/store.hpp"
#include "tiny.hpp"

using namespace gds::sweep;

namespace {

std::string axes_text(const std::string& geometry, const std::string& seeds, int n_u, int n_f) {
  return "[axes]\n" + geometry + "U_r = { lin = [0.5, 1.5], n = " + std::to_string(n_u) + " }\nf = { lin = [10.0, 20.0], n = " + std::to_string(n_f) +
         " }\n" + seeds;
}

std::string refined_plan(int levels, const std::string& criteria = "verdict = true\n", const std::string& geometry = "", const std::string& seeds = "") {
  return "name = \"refine\"\nbase = \"flat\"\n" + tiny::kSet + axes_text(geometry, seeds, 3, 3) + "\n[refine]\naxes = [\"U_r\", \"f\"]\nlevels = " +
         std::to_string(levels) + "\n" + criteria;
}

// The uniform plan of the finest step of refined_plan(levels).
std::string uniform_plan(int levels, const std::string& geometry = "", const std::string& seeds = "") {
  const int n = 2 * (1 << levels) + 1;
  return "name = \"refine\"\nbase = \"flat\"\n" + tiny::kSet + axes_text(geometry, seeds, n, n);
}

RefineReport refine(const Plan& plan, const std::string& dir, int threads, const synthetic::Response& resp, std::atomic<int>* calls = nullptr,
                    long long stop_after = -1) {
  SweepOptions o = tiny::quiet(dir, threads);
  o.synthetic = [resp, calls](const PlannedRun& r) {
    if (calls) ++*calls;
    return resp(r);
  };
  o.stop_after = stop_after;
  return run_refined_sweep(plan, o);
}

// (group, i, j) of a finest cell's lower corner; group: the geometry.
using CellKey = std::tuple<std::string, long long, long long>;

// The finest cells whose corners are all run and differ by the plan's criterion, from the
// per-point seed rows; `at` maps (geometry, i, j) to the rows of the point's seeds.
std::set<CellKey> boundary_cells(const RefineSettings& rf, const std::map<CellKey, std::vector<const RunRow*>>& at) {
  std::set<CellKey> out;
  for (const auto& [key, rows] : at) {
    const auto& [g, i, j] = key;
    std::vector<std::vector<const RunRow*>> corners;
    for (const auto& [di, dj] : {std::pair{0, 0}, {1, 0}, {0, 1}, {1, 1}}) {
      const auto it = at.find({g, i + di, j + dj});
      if (it == at.end()) break;
      corners.push_back(it->second);
    }
    if (corners.size() == 4 && cell_differs(rf, corners)) out.insert(key);
  }
  return out;
}

std::size_t axis_index(const Plan& p, const std::string& key) {
  for (std::size_t a = 0; a < p.axes.size(); ++a)
    if (p.axes[a].key == key) return a;
  return p.axes.size();
}

// The uniform finest grid evaluated point by point (the reference: every point "run").
struct Uniform {
  Plan plan;
  std::map<std::string, RunRow> rows;
  std::map<CellKey, std::vector<const RunRow*>> at;
  Uniform(const std::string& text, const synthetic::Response& resp) : plan(parse_plan(text)) {
    const std::size_t au = axis_index(plan, "U_r"), af = axis_index(plan, "f");
    for (const auto& r : plan.runs) rows[r.id] = resp(r);
    for (const auto& r : plan.runs) {
      const auto& lu = plan.axes[au].labels;
      const auto& lf = plan.axes[af].labels;
      const long long i = std::find(lu.begin(), lu.end(), r.coords[au].text) - lu.begin();
      const long long j = std::find(lf.begin(), lf.end(), r.coords[af].text) - lf.begin();
      at[{r.geometry, i, j}].push_back(&rows.at(r.id));
    }
  }
};

// The refined sweep in `dir` as stored: its plan, rows and points.
struct Refined {
  RefineState st;
  std::map<std::string, RunRow> rows;
  std::map<CellKey, std::vector<const RunRow*>> at;
  Refined(const Plan& plan, const std::string& dir) {
    const Paths p{dir};
    const auto m = read_manifest(p);
    rows = load_rows(p, *m);
    st = plan_refinement(plan, [&](const std::string& id) -> const RunRow* {
      const auto it = rows.find(id);
      return it == rows.end() ? nullptr : &it->second;
    });
    for (const auto& r : st.plan.runs) at[{r.geometry, r.lattice_i, r.lattice_j}].push_back(&rows.at(r.id));
  }
};

bool same_code(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

TEST(RefinePlan, LatticePointsAreThoseOfTheUniformPlansOfEachStep) {
  const Plan refined = parse_plan(refined_plan(3));
  ASSERT_TRUE(refined.refined());
  EXPECT_EQ(refined.refine.fine_n(0), 17);
  // level 0 is the plan's own grid: the ids of the uniform coarse plan
  const Plan coarse = parse_plan(uniform_plan(0));
  ASSERT_EQ(refined.runs.size(), coarse.runs.size());
  for (std::size_t k = 0; k < coarse.runs.size(); ++k) {
    EXPECT_EQ(refined.runs[k].id, coarse.runs[k].id);
    EXPECT_EQ(refined.runs[k].level, 0);
  }
  // every point of the finest lattice: the ids of the uniform finest plan, each at its level
  std::vector<LatticePoint> all;
  for (long long i = 0; i < 17; ++i)
    for (long long j = 0; j < 17; ++j) all.push_back({0, i, j});
  const Plan full = with_lattice_points(refined, all);
  const Plan fine = parse_plan(uniform_plan(3));
  std::set<std::string> a, b;
  for (const auto& r : full.runs) a.insert(r.id);
  for (const auto& r : fine.runs) b.insert(r.id);
  EXPECT_EQ(full.runs.size(), 289u);
  EXPECT_EQ(a, b);
  std::map<int, int> per_level;
  for (const auto& r : full.runs) ++per_level[r.level];
  EXPECT_EQ(per_level[0], 9);
  EXPECT_EQ(per_level[1], 25 - 9);
  EXPECT_EQ(per_level[2], 81 - 25);
  EXPECT_EQ(per_level[3], 289 - 81);
  // level 2 of a 2-level plan is level 3 of a 3-level plan's lattice: the same runs
  const Plan two = with_lattice_points(parse_plan(refined_plan(2)), {{0, 1, 1}, {0, 7, 3}});
  const Plan three = with_lattice_points(refined, {{0, 2, 2}, {0, 14, 6}});
  ASSERT_EQ(two.runs.size(), three.runs.size());
  for (std::size_t k = 0; k < two.runs.size(); ++k) EXPECT_EQ(two.runs[k].id, three.runs[k].id);
}

TEST(Refine, CellDiffersByVerdictSeedsFailuresAndTolerances) {
  RefineSettings rf;
  rf.verdict = true;
  auto row = [](const char* verdict, double k, double eta, const char* status = "completed") {
    RunRow r;
    r.status = status;
    r.texts[run_column("chaos_verdict")] = verdict;
    r.numbers[run_column("chaos_period")] = k;
    r.numbers[run_column("eta")] = eta;
    return r;
  };
  const RunRow p1 = row("periodic", 1, 0.1), p2 = row("periodic", 2, 0.1), ch = row("chaotic", NAN, 0.1), ch_hi = row("chaotic", NAN, 0.3),
               bad = row("", NAN, NAN, "unstable"), none = row("", NAN, 0.1);
  using C = std::vector<std::vector<const RunRow*>>;
  EXPECT_FALSE(cell_differs(rf, C{{&p1}, {&p1}, {&p1}, {&p1}}));
  EXPECT_TRUE(cell_differs(rf, C{{&p1}, {&p1}, {&p1}, {&ch}}));
  EXPECT_TRUE(cell_differs(rf, C{{&p1}, {&p1}, {&p2}, {&p1}}));  // period 1 -> 2: a bifurcation
  EXPECT_TRUE(cell_differs(rf, C{{&p1}, {&p1}, {&p1}, {&bad}}));  // no result at a corner
  EXPECT_FALSE(cell_differs(rf, C{{&bad}, {&bad}, {&bad}, {&bad}}));
  EXPECT_FALSE(cell_differs(rf, C{{&none}, {&none}, {&none}, {&none}}));  // not analysed anywhere
  // seeds pooled: chaotic + periodic is "mixed", unlike a corner of two chaotic seeds
  EXPECT_TRUE(cell_differs(rf, C{{&ch, &ch}, {&ch, &ch}, {&ch, &ch}, {&ch, &p1}}));
  EXPECT_FALSE(cell_differs(rf, C{{&ch, &p1}, {&p1, &ch}, {&ch, &p1}, {&p1, &ch}}));
  EXPECT_FALSE(cell_differs(rf, C{{&ch, &bad}, {&ch}, {&ch}, {&ch}}));  // a failed seed: the others decide
  // eta: the corners' seed means differ by more than the tolerance
  EXPECT_FALSE(cell_differs(rf, C{{&ch}, {&ch}, {&ch}, {&ch_hi}}));
  rf.eta = 0.25;
  EXPECT_FALSE(cell_differs(rf, C{{&ch}, {&ch}, {&ch}, {&ch_hi}}));
  rf.eta = 0.15;
  EXPECT_TRUE(cell_differs(rf, C{{&ch}, {&ch}, {&ch}, {&ch_hi}}));
  EXPECT_FALSE(cell_differs(rf, C{{&ch}, {&ch}, {&ch}, {&ch_hi, &ch, &ch}}));  // mean 0.167: 0.067 apart
}

// The boundary of the uniform finest grid, found cell for cell with a quarter of its runs or fewer.
void expect_uniform_boundary(const std::string& criteria, const std::string& name) {
  const int levels = 4;
  const synthetic::Response resp;
  const Plan plan = parse_plan(refined_plan(levels, criteria));
  const std::string dir = tiny::fresh_dir(name);
  const RefineReport rep = refine(plan, dir, 2, resp);
  EXPECT_TRUE(rep.sweep.complete);
  const Refined got(plan, dir);
  const Uniform ref(uniform_plan(levels), resp);
  ASSERT_EQ(ref.plan.runs.size(), 33u * 33u);
  std::set<std::string> uniform_ids;
  for (const auto& r : ref.plan.runs) uniform_ids.insert(r.id);
  for (const auto& r : got.st.plan.runs) EXPECT_TRUE(uniform_ids.count(r.id)) << r.id << " is not a point of the uniform finest plan";
  const auto want = boundary_cells(plan.refine, ref.at), found = boundary_cells(plan.refine, got.at);
  EXPECT_GT(want.size(), 20u);  // the curve crosses the map
  EXPECT_EQ(found, want);
  EXPECT_LE(4 * got.st.plan.runs.size(), ref.plan.runs.size()) << got.st.plan.runs.size() << " refined runs";
  std::printf("%s: %zu boundary cells; %zu refined runs for the %zu of the uniform finest grid\n", name.c_str(), want.size(), got.st.plan.runs.size(),
              ref.plan.runs.size());
  EXPECT_EQ(rep.sweep.total, got.st.plan.runs.size());
  EXPECT_EQ(rep.sweep.ran, got.st.plan.runs.size());
  EXPECT_EQ(rep.level, levels);
  const auto m = read_manifest(Paths{dir});
  EXPECT_TRUE(m->refine_final);
  EXPECT_EQ(m->refine_level, levels);
}

TEST(Refine, FindsTheVerdictBoundaryOfTheUniformFinestGridWithAQuarterOfItsRuns) {
  expect_uniform_boundary("verdict = true\n", "verdict");
}

TEST(Refine, FindsTheEtaStepOfTheUniformFinestGridWithAQuarterOfItsRuns) {
  expect_uniform_boundary("verdict = false\neta = 0.1\n", "eta");
}

TEST(Refine, GeometriesAreRefinedSeparatelyAndSeedsPooled) {
  synthetic::Response resp;
  resp.seed_shift = 0.7;  // the seeds disagree in a band 0.7 Hz wide: "mixed" there
  const std::string geo = "geometry = [\"flat\", \"obstacles\"]\n", seeds = "seed = { replicates = 2, first = 1 }\n";
  const Plan plan = parse_plan(refined_plan(3, "verdict = true\n", geo, seeds));
  const std::string dir = tiny::fresh_dir("geometries");
  EXPECT_TRUE(refine(plan, dir, 2, resp).sweep.complete);
  const Refined got(plan, dir);
  const Uniform ref(uniform_plan(3, geo, seeds), resp);
  EXPECT_EQ(boundary_cells(plan.refine, got.at), boundary_cells(plan.refine, ref.at));
  std::set<std::pair<long long, long long>> flat, obstacles;
  for (const auto& [key, rows] : got.at) {
    EXPECT_EQ(rows.size(), 2u) << "every point runs every seed";
    (std::get<0>(key) == "flat" ? flat : obstacles).insert({std::get<1>(key), std::get<2>(key)});
  }
  EXPECT_NE(flat, obstacles);  // each geometry's boundary: its own points
}

TEST(Refine, AStoppedSweepResumesWithoutRerunningAPointAndStoresTheSame) {
  const synthetic::Response resp;
  const Plan plan = parse_plan(refined_plan(3));
  std::atomic<int> whole{0}, parts{0};
  const std::string a = tiny::fresh_dir("whole"), b = tiny::fresh_dir("parts");
  const RefineReport full = refine(plan, a, 1, resp, &whole);
  ASSERT_TRUE(full.sweep.complete);
  EXPECT_EQ(whole.load(), static_cast<int>(full.sweep.total));
  // stopped after 20 runs (inside level 1 or 2), then after 10 more, then to the end on 2 threads
  const RefineReport r1 = refine(plan, b, 1, resp, &parts, 20);
  EXPECT_FALSE(r1.sweep.complete);
  EXPECT_GE(r1.sweep.ran, 20u);  // (a stop request: the runs already computed are stored too)
  EXPECT_LT(r1.sweep.ran, full.sweep.total);
  EXPECT_EQ(r1.sweep.reused, 0u);  // the runs not started are neither run nor reused
  EXPECT_FALSE(read_manifest(Paths{b})->refine_final);
  const RefineReport r2 = refine(plan, b, 1, resp, &parts, 10);
  EXPECT_FALSE(r2.sweep.complete);
  EXPECT_EQ(r2.sweep.reused, r1.sweep.ran);
  const RefineReport r3 = refine(plan, b, 2, resp, &parts);
  EXPECT_TRUE(r3.sweep.complete);
  EXPECT_EQ(parts.load(), whole.load()) << "a point was run twice";
  EXPECT_EQ(r3.sweep.total, full.sweep.total);
  EXPECT_EQ(store_digest(Paths{a}.store()), store_digest(Paths{b}.store()));
  // a rerun of a complete refinement runs nothing
  const RefineReport again = refine(plan, b, 2, resp, &parts);
  EXPECT_TRUE(again.sweep.complete);
  EXPECT_EQ(again.sweep.ran, 0u);
  EXPECT_EQ(parts.load(), whole.load());
}

TEST(Refine, AFinerPlanReusesEveryPointOfACoarserOneAndOfAUniformOne) {
  const synthetic::Response resp;
  std::atomic<int> calls{0};
  const std::string dir = tiny::fresh_dir("reuse");
  const RefineReport two = refine(parse_plan(refined_plan(2)), dir, 2, resp, &calls);
  ASSERT_TRUE(two.sweep.complete);
  const int after_two = calls.load();
  const RefineReport three = refine(parse_plan(refined_plan(3)), dir, 2, resp, &calls);
  ASSERT_TRUE(three.sweep.complete);
  EXPECT_EQ(three.sweep.reused, two.sweep.total);
  EXPECT_EQ(calls.load() - after_two, static_cast<int>(three.sweep.total - two.sweep.total));
  // the uniform grid of the finest step first: the refinement then runs nothing
  const std::string u = tiny::fresh_dir("reuse_uniform");
  SweepOptions o = tiny::quiet(u, 2);
  o.synthetic = resp;
  ASSERT_TRUE(run_sweep(parse_plan(uniform_plan(2)), o).complete);
  const RefineReport on_uniform = refine(parse_plan(refined_plan(2)), u, 2, resp, &calls);
  EXPECT_TRUE(on_uniform.sweep.complete);
  EXPECT_EQ(on_uniform.sweep.ran, 0u);
  EXPECT_EQ(on_uniform.sweep.total, two.sweep.total);
}

TEST(Refine, MapsHoldTheScatteredPointsOnTheFinestValues) {
  const synthetic::Response resp;
  const Plan plan = parse_plan(refined_plan(2));
  const std::string dir = tiny::fresh_dir("maps");
  ASSERT_TRUE(refine(plan, dir, 2, resp).sweep.complete);
  const Paths p{dir};
  const auto m = read_manifest(p);
  const auto rows = load_rows(p, *m);
  const auto maps = build_maps(*m, rows);
  ASSERT_EQ(maps.size(), 1u);  // refine_level is not an axis of the maps
  const Map& mp = maps[0];
  std::size_t run = 0, empty = 0;
  for (std::size_t c = 0; c < mp.runs.size(); ++c) {
    if (mp.runs[c] == 0) {
      ++empty;
      EXPECT_TRUE(std::isnan(mp.mean("eta")[c]));
      EXPECT_TRUE(std::isnan(mp.verdict[c]));
    }
    run += static_cast<std::size_t>(mp.runs[c]);
  }
  EXPECT_EQ(run, m->runs.size());
  EXPECT_GT(empty, 0u);  // cells of the finest values that were not run
  EXPECT_LE(mp.U_r.size(), 9u);
  EXPECT_LE(mp.f.size(), 9u);
  EXPECT_EQ(m->column("refine_level") >= 0, true);
  ASSERT_EQ(mp.regions.size(), mp.verdict.size());
  for (std::size_t c = 0; c < mp.runs.size(); ++c)
    if (mp.runs[c] > 0) EXPECT_TRUE(same_code(mp.regions[c], mp.verdict[c]));
}

// The verdict regions of a refined map are the uniform finest grid's verdicts (the synthetic
// boundary never crosses a cell that was not bisected), and so is where the answer stands.
TEST(Refine, VerdictRegionsAreThoseOfTheUniformFinestGrid) {
  const synthetic::Response resp;
  const std::string dr = tiny::fresh_dir("regions_refined"), du = tiny::fresh_dir("regions_uniform");
  ASSERT_TRUE(refine(parse_plan(refined_plan(3)), dr, 2, resp).sweep.complete);
  SweepOptions o = tiny::quiet(du, 2);
  o.synthetic = resp;
  ASSERT_TRUE(run_sweep(parse_plan(uniform_plan(3)), o).complete);
  const auto maps_of = [](const std::string& dir) {
    const Paths p{dir};
    const auto m = read_manifest(p);
    return build_maps(*m, load_rows(p, *m)).at(0);
  };
  const Map r = maps_of(dr), u = maps_of(du);
  ASSERT_EQ(u.U_r.size(), 17u);
  EXPECT_TRUE(u.regions.empty());  // not a refined sweep: no regions
  std::size_t common = 0;
  for (std::size_t a = 0; a < r.U_r.size(); ++a)
    for (std::size_t b = 0; b < r.f.size(); ++b) {
      const std::size_t ua = std::find(u.U_r.begin(), u.U_r.end(), r.U_r[a]) - u.U_r.begin(), ub = std::find(u.f.begin(), u.f.end(), r.f[b]) - u.f.begin();
      ASSERT_LT(ua, u.U_r.size());
      ASSERT_LT(ub, u.f.size());
      EXPECT_TRUE(same_code(r.at(r.regions, a, b), u.at(u.verdict, ua, ub))) << "U/r " << r.U_r[a] << ", f " << r.f[b];
      ++common;
    }
  EXPECT_GE(2 * common, u.runs.size());
  std::printf("refined map %zu x %zu (uniform %zu x %zu), %zu cells compared\n", r.U_r.size(), r.f.size(), u.U_r.size(), u.f.size(), common);
  // where the answer stands: every cell has a verdict; the chaotic area is the uniform grid's to
  // within the coarser quadrature of the values the refined map has (12 f values of 17 here), and
  // both near the exact 0.4 above the curve f = 12 Hz + 4 Hz U/r
  const AnswerSummary ar = where_the_answer_stands(r), au = where_the_answer_stands(u);
  EXPECT_EQ(ar.not_analysed, 0.0);
  std::printf("chaotic area: refined %.4f, uniform %.4f\n", ar.fraction[3], au.fraction[3]);
  EXPECT_NEAR(ar.fraction[3], au.fraction[3], 0.02);
  EXPECT_NEAR(au.fraction[3], 0.4, 0.02);
}

TEST(RefinePlan, BadInputNamesKeyValueAndRule) {
  const auto message = [](const std::string& text) -> std::string {
    try {
      parse_plan(text);
    } catch (const gds::InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::string head = "name = \"bad\"\nbase = \"flat\"\n" + tiny::kSet;
  const std::string ok_axes = axes_text("", "", 3, 3);
  struct Case {
    std::string axes, refine, key, value, rule;
  };
  const Case cases[] = {
      {ok_axes, "axes = [\"U_r\"]\nlevels = 2\n", "refine.axes", "U_r", "two axes"},
      {ok_axes, "axes = [\"U_r\", \"mu\"]\nlevels = 2\n", "refine.axes", "mu", "is not an axis of [axes]"},
      {ok_axes, "axes = [\"U_r\", \"U_r\"]\nlevels = 2\n", "refine.axes", "U_r", "two different axes"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 0\n", "refine.levels", "0", "from 1 to 12"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2.5\n", "refine.levels", "2.5", "from 1 to 12"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\n", "refine.levels", "(missing)", "finest level"},
      {ok_axes, "levels = 2\n", "refine.axes", "(missing)", "name the two axes"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2\neta = -0.1\n", "refine.eta", "-0.1", "tolerance > 0"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2\nmass_ratio = \"big\"\n", "refine.mass_ratio", "big", "tolerance > 0"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2\nverdict = false\n", "refine.verdict", "false", "needs a criterion"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2\nverdict = 1\n", "refine.verdict", "1", "true or false"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 2\ntolerance = 1\n", "refine.tolerance", "1", "unknown key"},
      {"[axes]\nU_r = [0.5, 1.0]\nf = { lin = [10.0, 20.0], n = 3 }\n", "axes = [\"U_r\", \"f\"]\nlevels = 2\n", "axes.U_r", "[ 0.5, 1.0 ]",
       "{ lin = [a, b], n = N }"},
      {"[axes]\nU_r = { lin = [0.5, 1.5], n = 2 }\nf = { lin = [10, 20], n = 3 }\n", "axes = [\"U_r\", \"f\"]\nlevels = 2\n", "axes.f.lin", "[10, 20]",
       "real ends"},
      {"[axes]\nU_r = { lin = [0.5, 1.5], n = 1 }\nf = { lin = [10.0, 20.0], n = 3 }\n", "axes = [\"U_r\", \"f\"]\nlevels = 2\n", "axes.U_r.n", "1",
       "n >= 2"},
      {"[axes]\ngeometry = [\"flat\", \"cone\"]\nf = { lin = [10.0, 20.0], n = 3 }\n", "axes = [\"geometry\", \"f\"]\nlevels = 2\n", "refine.axes",
       "geometry", "numeric axis"},
      {ok_axes, "axes = [\"U_r\", \"f\"]\nlevels = 13\n", "refine.levels", "13", "from 1 to 12"},
  };
  for (const auto& c : cases) {
    const std::string text = head + c.axes + "\n[refine]\n" + c.refine;
    const std::string msg = message(text);
    EXPECT_NE(msg.find(c.key), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.value), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.rule), std::string::npos) << msg;
  }
  EXPECT_EQ(tiny::plan_error_key(head + ok_axes + "[continuation]\naxis = \"U_r\"\n[refine]\naxes = [\"U_r\", \"f\"]\nlevels = 1\n"), "refine");
  EXPECT_EQ(tiny::plan_error_key(head + ok_axes + "[refine]\naxes = [\"U_r\", \"f\"]\nlevels = 2\n"), "(no error)");
}
