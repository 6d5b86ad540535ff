// Whole sweeps on tiny scenes: determinism across thread counts, failed runs recorded, the store
// readable, resume (run granularity), changed plans, conflicting base, maps with dimension scales.
#include <gtest/gtest.h>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "engine/output/h5.hpp"
#include "engine/common/input_error.hpp"
#include "sweeps/maps.hpp"
#include "sweeps/progress.hpp"
#include "sweeps/scheduler.hpp"
#include "sweeps/store.hpp"
#include "sweeps/sweep.hpp"
#include "tiny.hpp"

using namespace gds;
using namespace gds::sweep;
namespace fs = std::filesystem;

namespace {

std::vector<double> column(const std::string& store, const std::string& name) {
  h5::File f(store, h5::File::Mode::read);
  return f.root().open_group("summary").read_doubles(name);
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

class Sweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    reference_dir = tiny::fresh_dir("reference");
    const auto rep = run_sweep(parse_plan(tiny::plan()), tiny::quiet(reference_dir, 1));
    ASSERT_TRUE(rep.complete);
    ASSERT_EQ(rep.ran, 8u);
    reference_digest = store_digest(Paths{reference_dir}.store());
  }
  // A copy of the reference folder, a fresh folder `name`.
  static std::string copy_of_reference(const std::string& name) {
    const std::string dir = tiny::fresh_dir(name);
    fs::copy(reference_dir, dir, fs::copy_options::recursive);
    return dir;
  }
  // The reference plan with the first `from` in its text replaced by `to`.
  static Plan reference_plan_with(const std::string& from, const std::string& to) {
    std::string text = tiny::plan();
    text.replace(text.find(from), from.size(), to);
    return parse_plan(text);
  }
  static std::string reference_dir, reference_digest;
};
std::string Sweep::reference_dir, Sweep::reference_digest;

}  // namespace

// Seed replicates (issue 12): a cell whose seeds agree shows their verdict; one whose seeds
// disagree is "mixed" and says how many of its seeds were chaotic ("chaotic in 2 of 3 seeds").
// Where the answer stands (issue 34): each cell weighs by its extent, half the gap to each
// neighbour along U/r and f (U/r 0.5, 1, 2: 0.25, 0.75, 0.5; f 10, 20: 5, 5; total 15), the
// fractions by hand from that; eta where not chaotic counts the periodic and quasi-periodic
// cells only (not the chaotic 0.09, not the undetermined, not the unanalysed), area-weighted.
TEST(Maps, WhereTheAnswerStandsWeighsCellsByTheirExtent) {
  Map mp;
  mp.name = mp.geometry = "flat";
  mp.U_r = {0.5, 1.0, 2.0};
  mp.U = {0.0015, 0.003, 0.006};
  mp.f = {10.0, 20.0};
  // [iU][if]: (0.5, 10) periodic 1, (0.5, 20) chaotic, (1, 10) periodic k, (1, 20) not analysed,
  // (2, 10) undetermined, (2, 20) periodic 1
  mp.verdict = {0, 3, 1, NAN, 4, 0};
  std::size_t eta_col = 0;
  while (std::string(kRunColumns[eta_col].name) != "eta") ++eta_col;
  mp.quantities.push_back({eta_col, {0.02, 0.09, 0.05, 0.08, 0.07, 0.03}, {}});
  const AnswerSummary a = where_the_answer_stands(mp);
  ASSERT_EQ(a.fraction.size(), std::size(kVerdictCodes));
  EXPECT_DOUBLE_EQ(a.fraction[0], (1.25 + 2.5) / 15);
  EXPECT_DOUBLE_EQ(a.fraction[1], 3.75 / 15);
  EXPECT_DOUBLE_EQ(a.fraction[2], 0.0);
  EXPECT_DOUBLE_EQ(a.fraction[3], 1.25 / 15);
  EXPECT_DOUBLE_EQ(a.fraction[4], 2.5 / 15);
  EXPECT_DOUBLE_EQ(a.not_analysed, 3.75 / 15);
  EXPECT_EQ(a.not_chaotic_cells, 3u);
  EXPECT_DOUBLE_EQ(a.eta_max, 0.05);
  EXPECT_DOUBLE_EQ(a.eta_max_U_r, 1.0);
  EXPECT_DOUBLE_EQ(a.eta_max_f, 10.0);
  EXPECT_NEAR(a.eta_mean, (1.25 * 0.02 + 3.75 * 0.05 + 2.5 * 0.03) / 7.5, 1e-15);
  const std::string line = answer_line(mp, a);
  EXPECT_NE(line.find("periodic (period 1) 25 %"), std::string::npos) << line;
  EXPECT_NE(line.find("not analysed 25 %"), std::string::npos) << line;
  EXPECT_NE(line.find("max 0.05 at U = 1r, f = 10 Hz"), std::string::npos) << line;
  // one frequency: the cells weigh by their U/r extent alone
  mp.f = {15.0};
  mp.verdict = {3, 0, 0};
  mp.quantities[0].mean = {0.1, 0.02, 0.04};
  const AnswerSummary b = where_the_answer_stands(mp);
  EXPECT_DOUBLE_EQ(b.fraction[3], 0.25 / 1.5);
  EXPECT_DOUBLE_EQ(b.fraction[0], 1.25 / 1.5);
  EXPECT_DOUBLE_EQ(b.eta_max, 0.04);
}

TEST(Maps, ReplicateSeedsGiveTheCommonVerdictOrAMixedCellWithItsChaoticCount) {
  const Plan plan = parse_plan(std::string("name = \"rep\"\nbase = \"flat\"\n") + tiny::kSet +
                               "\n[axes]\ngeometry = [\"flat\"]\nU_r = [0.5, 1.0]\nf = [15.0]\nseed = { replicates = 3 }\n");
  const Manifest man = make_manifest(plan);
  ASSERT_EQ(man.runs.size(), 6u);
  const int iU = man.column("U_r");
  std::map<std::string, RunRow> rows;
  int low = 0, high = 0;
  for (const auto& r : man.runs) {
    RunRow row;
    row.status = "completed";
    row.numbers[run_column("eta")] = 0.1;
    const bool high_U = r.numbers[static_cast<std::size_t>(iU)] > 0.75;
    // U = 0.5r: periodic 1 in all three seeds; U = 1r: chaotic, periodic 1, chaotic
    row.texts[run_column("chaos_verdict")] = high_U ? (high++ == 1 ? "periodic" : "chaotic") : (++low, "periodic");
    row.numbers[run_column("chaos_period")] = row.texts[run_column("chaos_verdict")] == "periodic" ? 1 : 0;
    rows[r.id] = row;
  }
  const auto maps = build_maps(man, rows);
  ASSERT_EQ(maps.size(), 1u);
  const Map& mp = maps[0];
  ASSERT_EQ(mp.U_r.size(), 2u);
  EXPECT_EQ(mp.at(mp.verdict, 0, 0), 0.0);  // periodic 1 everywhere
  EXPECT_EQ(mp.analysed[0], 3);
  EXPECT_EQ(mp.chaotic[0], 0);
  EXPECT_EQ(mp.at(mp.verdict, 1, 0), kVerdictMixed);
  EXPECT_EQ(mp.analysed[1], 3);
  EXPECT_EQ(mp.chaotic[1], 2);
  EXPECT_EQ(mp.at(mp.period, 0, 0), 1.0);  // the seeds' common k: the cell's label in the plots
  EXPECT_TRUE(std::isnan(mp.at(mp.period, 1, 0)));  // not all periodic: no k
  const auto files = write_maps_csv(tiny::fresh_dir("mixed_csv"), maps);
  std::ifstream in(files.at(0));
  std::string header, line0, line1;
  std::getline(in, header);
  std::getline(in, line0);
  std::getline(in, line1);
  EXPECT_NE(header.find("chaos_verdict_code,analysed_runs,chaotic_runs"), std::string::npos) << header;
  EXPECT_NE(line1.find(",5,3,2"), std::string::npos) << line1;
}

TEST(Scheduler, LongestFirstAndEveryTaskOnce) {
  EXPECT_EQ(longest_first({1, 5, 3, 5}), (std::vector<std::size_t>{1, 3, 2, 0}));
  std::vector<int> seen(50, 0);
  std::vector<std::size_t> order(50);
  for (std::size_t i = 0; i < 50; ++i) order[i] = i;
  std::thread::id writer;
  bool one_writer = true;
  run_parallel(
      order, 2,
      [](std::size_t i) {
        Outcome o;
        o.index = i;
        return o;
      },
      [&](Outcome&& o) {
        if (writer == std::thread::id()) writer = std::this_thread::get_id();
        one_writer &= writer == std::this_thread::get_id();
        ++seen[o.index];
      });
  for (int s : seen) EXPECT_EQ(s, 1);
  EXPECT_TRUE(one_writer);
}

TEST_F(Sweep, TwoThreadsGiveBitIdenticalResults) {
  const std::string dir = tiny::fresh_dir("two_threads");
  const auto rep = run_sweep(parse_plan(tiny::plan()), tiny::quiet(dir, 2));
  EXPECT_TRUE(rep.complete);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
  for (const char* c : {"eta", "mass_ratio", "A_G_over_g", "A_F", "phi_F", "A_G", "phi_G"})
    EXPECT_TRUE(same_bits(column(Paths{dir}.store(), c), column(Paths{reference_dir}.store(), c))) << c;
}

TEST_F(Sweep, StoreIsReadableWithoutOurCode) {
  const Paths p{reference_dir};
  h5::File f(p.store(), h5::File::Mode::read);
  const auto root = f.root();
  EXPECT_EQ(root.attr_string("format"), "gdsweep-sweep");
  EXPECT_EQ(root.attr_int("complete"), 1);
  const auto s = root.open_group("summary");
  const auto eta = s.read_doubles("eta");
  ASSERT_EQ(eta.size(), 8u);
  for (double e : eta) EXPECT_TRUE(std::isfinite(e));
  // per-run groups through the external links: results, scene, signals, strobe, provenance
  const auto m = read_manifest(p);
  ASSERT_TRUE(m);
  const auto run = root.open_group("runs").open_group(m->runs[3].id);
  EXPECT_EQ(run.read_scalar("results/eta"), eta[3]);
  EXPECT_TRUE(run.exists("signals"));
  EXPECT_TRUE(run.exists("strobe"));
  EXPECT_TRUE(run.exists("provenance"));
  EXPECT_EQ(run.open_group("sweep").attr_string("geometry"), m->runs[3].geometry);
  // no temporary files left
  for (const auto& e : fs::recursive_directory_iterator(reference_dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(Sweep, MapsHaveDimensionScales) {
  const Paths p{reference_dir};
  const auto names = map_names(p.store());
  EXPECT_EQ(names, (std::vector<std::string>{"flat", "obstacles"}));
  {
    const h5::File f(p.store(), h5::File::Mode::read);
    const h5::Group flat = f.root().open_group("maps/flat");
    const h5::Dataset U = flat.dataset("U"), F = flat.dataset("f"), eta = flat.dataset("eta");
    EXPECT_TRUE(U.is_scale());
    EXPECT_TRUE(F.is_scale());
    EXPECT_TRUE(eta.has_scale(U, 0));
    EXPECT_TRUE(eta.has_scale(F, 1));
  }
  h5::File hf(p.store(), h5::File::Mode::read);
  std::size_t rows = 0, cols = 0;
  const auto m = hf.root().open_group("maps/flat").read_matrix("eta", rows, cols);
  EXPECT_EQ(rows, 2u);  // U
  EXPECT_EQ(cols, 2u);  // f
  // the map cell is the run's value: U = 1.5 r (row 1), f = 15 Hz (column 1) is plan run 3
  EXPECT_EQ(m[1 * 2 + 1], column(p.store(), "eta")[3]);
  const auto man = read_manifest(p);
  const auto files = write_maps_csv(tiny::fresh_dir("csv"), build_maps(*man, load_rows(p, *man)));
  ASSERT_EQ(files.size(), 2u);
  std::ifstream in(files[0]);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("geometry,U_m,U_r,f_Hz,runs,failed,eta", 0), 0u) << header;
}

TEST_F(Sweep, ResumeSkipsFinishedRunsAndGivesTheSameStore) {
  const std::string dir = tiny::fresh_dir("resume");
  SweepOptions o = tiny::quiet(dir, 1);
  o.stop_after = 3;  // as if interrupted after three runs
  const auto first = run_sweep(parse_plan(tiny::plan()), o);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(first.ran, 3u);
  // the run in flight when the stop came is checkpointed (or finished, before checkpoints)
  EXPECT_EQ(first.ran + first.interrupted + first.skipped, 8u);
  {
    h5::File f(Paths{dir}.store(), h5::File::Mode::read);  // readable mid-sweep, pending rows listed
    EXPECT_EQ(f.root().attr_int("runs_done"), 3);
    EXPECT_EQ(f.root().attr_int("complete"), 0);
  }
  const auto second = run_sweep(parse_plan(tiny::plan()), tiny::quiet(dir, 2));
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.reused, 3u);
  EXPECT_EQ(second.ran, 5u);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
  // a third time: nothing to do
  const auto third = run_sweep(parse_plan(tiny::plan()), tiny::quiet(dir, 2));
  EXPECT_EQ(third.ran, 0u);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
}

TEST_F(Sweep, AddedPointsRunExistingOnesAreReused) {
  const std::string dir = copy_of_reference("added");
  const std::string bigger = std::string("name = \"tiny\"\nbase = \"flat\"\n") + tiny::kSet +
                             "\n[axes]\ngeometry = [\"flat\", \"obstacles\"]\nU_r = [0.5, 1.5]\nf = [12.0, 15.0, 18.0]\n";
  const auto rep = run_sweep(parse_plan(bigger), tiny::quiet(dir, 2));
  EXPECT_TRUE(rep.complete);
  EXPECT_EQ(rep.reused, 8u);
  EXPECT_EQ(rep.ran, 4u);
  const auto eta = column(Paths{dir}.store(), "eta");
  ASSERT_EQ(eta.size(), 12u);
  EXPECT_EQ(eta[0], column(Paths{reference_dir}.store(), "eta")[0]);
}

// neighbor.skin and neighbor.inner_skin change no result (NeighborList.SkinsChangeNoResult), so a
// sweep folder resumes under other skins without --force and reuses every stored run, and the
// store it leaves holds the same results.
TEST_F(Sweep, ResumeUnderOtherSkinsReusesEveryRun) {
  const std::string dir = copy_of_reference("other_skins");
  // in [set]: the base scene differs in its skins, which must not count as another base
  const Plan p = reference_plan_with("[set]\n", "[set]\n\"neighbor.skin_r\" = 1.2\n\"neighbor.inner_skin_r\" = 0.2\n");
  EXPECT_NO_THROW(prepare_dir(p, Paths{dir}, false));
  const Plan ref = parse_plan(tiny::plan());
  ASSERT_EQ(p.runs.size(), ref.runs.size());
  EXPECT_DOUBLE_EQ(p.runs[0].scene.neighbor.skin_m, 1.2 * p.runs[0].scene.particles.radius_m);
  for (std::size_t i = 0; i < p.runs.size(); ++i) EXPECT_EQ(p.runs[i].id, ref.runs[i].id);
  const auto rep = run_sweep(p, tiny::quiet(dir, 2));
  EXPECT_TRUE(rep.complete);
  EXPECT_EQ(rep.reused, ref.runs.size());
  EXPECT_EQ(rep.ran, 0u);
  EXPECT_EQ(column(Paths{dir}.store(), "eta"), column(Paths{reference_dir}.store(), "eta"));
}

TEST_F(Sweep, ConflictingBaseIsRefusedUnlessForced) {
  const std::string dir = copy_of_reference("conflict");
  const Plan p = reference_plan_with("\"time.duration\" = 0.2", "\"time.duration\" = 0.3");
  try {
    prepare_dir(p, Paths{dir}, false);
    FAIL() << "a different base scene must be refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "-o");
    EXPECT_NE(std::string(e.what()).find("time.duration 0.20000000000000001 -> 0.29999999999999999"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos);
  }
  EXPECT_NO_THROW(prepare_dir(p, Paths{dir}, true));
  EXPECT_EQ(read_manifest(Paths{dir})->base_hash, hex64(p.base_hash));
  // a folder that is not a sweep folder is refused too
  const std::string junk = tiny::fresh_dir("junk");
  fs::create_directories(junk);
  std::ofstream(junk + "/notes.txt") << "mine";
  EXPECT_THROW(prepare_dir(p, Paths{junk}, false), InputError);
}

TEST(SweepFailures, FailedRunsAreRecordedAndTheSweepGoesOn) {
  const std::string dir = tiny::fresh_dir("failures");
  const std::string plan = std::string("name = \"fail\"\nbase = \"flat\"\n") + tiny::kSet + R"(
[[points]]
U_r = 1.0

[[points]]
U_r = 1.0
"time.transient" = 0.5      # longer than the run: invalid

[[points]]
U_r = 1.0
"checks.max_overlap_fraction" = 1e-9   # any contact counts as a blow-up: unstable
)";
  const auto rep = run_sweep(parse_plan(plan), tiny::quiet(dir, 2));
  EXPECT_TRUE(rep.complete);
  EXPECT_EQ(rep.ran, 3u);
  EXPECT_EQ(rep.failed, 2u);
  const Paths p{dir};
  const auto m = read_manifest(p);
  const auto rows = load_rows(p, *m);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows.at(m->runs[0].id).status, "completed");
  EXPECT_EQ(rows.at(m->runs[1].id).status, "invalid");
  EXPECT_NE(rows.at(m->runs[1].id).reason.find("time.transient"), std::string::npos);
  EXPECT_EQ(rows.at(m->runs[2].id).status, "unstable");
  EXPECT_NE(rows.at(m->runs[2].id).reason.find("overlap"), std::string::npos) << rows.at(m->runs[2].id).reason;
  EXPECT_NE(rows.at(m->runs[2].id).reason.find("hint: try time.dt <="), std::string::npos) << rows.at(m->runs[2].id).reason;
  {
    // where it happened (step, time) and the safe-dt hint are in the run file; no fundamentals
    h5::File rf(p.run_file(m->runs[2].id), h5::File::Mode::read);
    const auto res = rf.root().open_group("results");
    EXPECT_GT(res.attr_int("failure_step"), 0);
    EXPECT_GT(res.attr_double("failure_time_s"), 0.0);
    EXPECT_FALSE(res.attr_string("hint").empty());
    EXPECT_FALSE(res.exists("eta"));
  }
  h5::File f(p.store(), h5::File::Mode::read);
  EXPECT_EQ(f.root().attr_int("runs_failed"), 2);
  // failed runs are done: a rerun does not retry them
  EXPECT_EQ(run_sweep(parse_plan(plan), tiny::quiet(dir, 2)).ran, 0u);
  // --retry-failed reruns exactly the failed ones (here they fail again: nothing was fixed), and
  // leaves the completed run's file as it was
  std::ifstream good_in(p.run_file(m->runs[0].id), std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(good_in)), std::istreambuf_iterator<char>());
  SweepOptions retry = tiny::quiet(dir, 2);
  retry.retry_failed = true;
  const auto again = run_sweep(parse_plan(plan), retry);
  EXPECT_EQ(again.reused, 1u);
  EXPECT_EQ(again.ran, 2u);
  EXPECT_EQ(again.failed, 2u);
  EXPECT_TRUE(again.complete);
  std::ifstream good_after(p.run_file(m->runs[0].id), std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(good_after)), std::istreambuf_iterator<char>()), good);
  EXPECT_EQ(load_rows(p, *m).at(m->runs[2].id).status, "unstable");
}

TEST(SweepCheckpoint, RunsInterruptedMidwayResumeFromCheckpointsToTheSameStore) {
  const std::string plan = tiny::plan("", "[checkpoint]\nevery_periods = 1\nevery_wall_s = 0\n");
  const std::string ref = tiny::fresh_dir("ckpt_reference");
  ASSERT_TRUE(run_sweep(parse_plan(plan), tiny::quiet(ref, 2)).complete);
  const std::string dir = tiny::fresh_dir("ckpt_resume");
  SweepOptions o = tiny::quiet(dir, 2);
  const auto t0 = std::chrono::steady_clock::now();
  o.stop = [t0] { return std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(150); };
  const auto first = run_sweep(parse_plan(plan), o);
  ASSERT_FALSE(first.complete);
  EXPECT_GE(first.interrupted, 1u) << "no run was stopped midway with a checkpoint";
  bool checkpoint_on_disk = false;
  for (const auto& e : fs::directory_iterator(Paths{dir}.checkpoints_dir())) checkpoint_on_disk |= e.is_regular_file();
  EXPECT_EQ(checkpoint_on_disk, first.interrupted > 0);
  const auto second = run_sweep(parse_plan(plan), tiny::quiet(dir, 1));
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(store_digest(Paths{dir}.store()), store_digest(Paths{ref}.store()));
  EXPECT_TRUE(fs::is_empty(Paths{dir}.checkpoints_dir()));  // removed once the runs are stored
}

// The sweep's ETA counts the done part of the running runs (issue 36, smaller points): before any
// run is stored it was "?" however long the runs had been going. A quarter of the work done in
// 10 s leaves 30 s; with nothing done at all the ETA is unknown.
TEST(SweepProgress, EtaCountsTheRunsUnderWay) {
  gds::sweep::ProgressTotals t;
  t.total = 4;
  t.cost_todo = 400.0;
  gds::sweep::ProgressCounts c;
  c.running = 2;
  EXPECT_NE(gds::sweep::sweep_progress_text(c, t, 10.0, false).find("ETA ?"), std::string::npos);
  c.cost_running = 100.0;  // the two running runs are a quarter of the way
  const std::string line = gds::sweep::sweep_progress_text(c, t, 10.0, false);
  EXPECT_NE(line.find("0/4 runs done"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 30s"), std::string::npos) << line;
  c.done = 1;
  c.cost_done = 100.0;  // one stored, the others a quarter each: half done in 10 s
  c.cost_running = 100.0;
  EXPECT_NE(gds::sweep::sweep_progress_text(c, t, 10.0, false).find("ETA 10s"), std::string::npos);
}
