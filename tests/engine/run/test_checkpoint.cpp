// Checkpoint and resume: a run interrupted and resumed (even from a damaged checkpoint) ends
// bit-identical to an uninterrupted run (engine/run/checkpoint.hpp: everything that evolves is saved).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "engine/run/checkpoint.hpp"
#include "engine/output/h5.hpp"
#include "engine/lists/neighbor_list.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system_state.hpp"
#include "same_run.hpp"

namespace gds {
namespace {

namespace fs = std::filesystem;

Scene small_scene() {
  Scene s = preset_scene("obstacles");  // walls, obstacles: every list kind in play
  s.particles.count = 40;
  s.drive.amplitude_m = 1.0 * 0.003;
  s.time.dt_s = 5e-7;
  s.time.duration_s = 0.3;
  s.time.transient_s = 0.1;
  s.time.velocity_estimate = VelocityEstimate::predicted;
  return s;
}

struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("gdsweep_ckpt_" + std::to_string(::getpid()));
  Tmp() { fs::create_directories(dir); }
  ~Tmp() { fs::remove_all(dir); }
};

// Checkpoints every 2 periods into tmp, and a stop request part-way (polled every kStopPollSteps steps).
RunOptions checkpointed_and_stopped_part_way(const Tmp& tmp) {
  RunOptions o;
  o.checkpoint_path = (tmp.dir / "run").string();
  o.checkpoint_every_periods = 2;
  o.stop_requested = [polls = std::make_shared<int>(0)] { return ++*polls == 60; };
  return o;
}

TEST(Checkpoint, InterruptedAndResumedRunIsBitIdentical) {
  const Scene s = small_scene();
  const RunResult reference = run_scene(s);
  ASSERT_EQ(reference.status, RunStatus::completed);

  Tmp tmp;
  RunOptions o = checkpointed_and_stopped_part_way(tmp);
  const RunResult first = run_scene(s, o);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  EXPECT_LT(first.provenance.steps, reference.provenance.steps);
  EXPECT_TRUE(fs::exists(o.checkpoint_path + ".a") || fs::exists(o.checkpoint_path + ".b"));

  o.stop_requested = nullptr;
  const RunResult resumed = run_scene(s, o);
  EXPECT_EQ(resumed.provenance.resumed_from_step, first.provenance.steps) << "resumed from the interruption's checkpoint";
  test::expect_same_run(reference, resumed);
}

TEST(Checkpoint, DamagedNewestCheckpointFallsBackAndStaysIdentical) {
  const Scene s = small_scene();
  const RunResult reference = run_scene(s);
  Tmp tmp;
  RunOptions o;
  o.checkpoint_path = (tmp.dir / "run").string();
  o.checkpoint_every_periods = 1;
  int polls = 0;
  o.stop_requested = [&] { return ++polls == 80; };
  ASSERT_EQ(run_scene(s, o).status, RunStatus::interrupted);
  // truncate the newer of the two files, as a kill during a write (without rename) never would,
  // but a failing disk might
  const fs::path a = o.checkpoint_path + ".a", b = o.checkpoint_path + ".b";
  ASSERT_TRUE(fs::exists(a) && fs::exists(b));
  const fs::path newer = fs::last_write_time(a) > fs::last_write_time(b) ? a : b;
  fs::resize_file(newer, fs::file_size(newer) / 3);
  o.stop_requested = nullptr;
  const RunResult resumed = run_scene(s, o);
  EXPECT_GT(resumed.provenance.resumed_from_step, 0) << "resumed from the older, intact checkpoint";
  test::expect_same_run(reference, resumed);
}

// A checkpoint holds the neighbour lists, built with its scene's skins, so its scene hash is taken
// from the full text (skins included), not from the identity text the run id comes from. Resumed
// under other skins (a sweep may now be), it is set aside and the run starts again; the result is
// the uninterrupted run's, since the skins change no result (NeighborList.SkinsChangeNoResult).
TEST(Checkpoint, CheckpointOfOtherSkinsIsSetAsideAndTheRunStartsAgain) {
  const Scene s = small_scene();
  Tmp tmp;
  RunOptions o = checkpointed_and_stopped_part_way(tmp);
  const RunResult first = run_scene(s, o);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  ASSERT_TRUE(fs::exists(o.checkpoint_path + ".a") || fs::exists(o.checkpoint_path + ".b"));

  Scene wider = s;
  wider.neighbor.skin_m = 1.2 * s.particles.radius_m;
  o.stop_requested = nullptr;
  const RunResult again = run_scene(wider, o);
  EXPECT_EQ(again.provenance.resumed_from_step, -1) << "a checkpoint of other skins must not be resumed";
  test::expect_same_run(run_scene(s), again, /*same_lists=*/false);
}

// A state read back into a System of other skins (a continued point's predecessor from its run
// file, resumed under other skins): the lists it holds were built for the writer's skin, so the
// reader rebuilds them for its own; read with the same skin, they are taken as they are.
TEST(Checkpoint, StateOfOtherSkinsIsReadWithListsForTheReadersSkin) {
  Scene s = small_scene();
  s.neighbor.skin_m = 0.3 * s.particles.radius_m;
  RunOptions keep;
  keep.keep_final_state = true;
  const RunResult r = run_scene(s, keep);
  ASSERT_EQ(r.status, RunStatus::completed);
  ASSERT_TRUE(r.final_state);
  Tmp tmp;
  const std::string path = (tmp.dir / "state.h5").string();
  {
    const h5::File f(path, h5::File::Mode::truncate);
    write_system_state(f.root().create_group("state"), *r.final_state);
  }
  const h5::File f(path, h5::File::Mode::read);
  System same(s);
  read_system_state(f.root().open_group("state"), same);
  EXPECT_EQ(same.rebuild_count(), r.final_state->rebuild_count());
  EXPECT_EQ(same.lists().pair_j, r.final_state->lists().pair_j);

  Scene wider = s;
  wider.neighbor.skin_m = 1.2 * s.particles.radius_m;
  System other(wider);
  read_system_state(f.root().open_group("state"), other);
  EXPECT_EQ(other.rebuild_count(), r.final_state->rebuild_count() + 1);
  NeighborLists fresh;
  NeighborBuilder(other.geometry(), s.particles.radius_m, wider.neighbor.skin_m).build(other.grains().x, other.cavity().z, fresh);
  EXPECT_EQ(other.lists().pair_i, fresh.pair_i);
  EXPECT_EQ(other.lists().pair_j, fresh.pair_j);
  EXPECT_GT(fresh.pair_count(), r.final_state->lists().pair_count());  // the wider lists hold more pairs
  EXPECT_EQ(other.displacement_bound().pair, 0.0);
  EXPECT_EQ(other.displacement_bound().surface, 0.0);
}

TEST(Checkpoint, ForeignOrGarbageCheckpointIsIgnored) {
  const Scene s = small_scene();
  Tmp tmp;
  RunOptions o;
  o.checkpoint_path = (tmp.dir / "run").string();
  std::ofstream(o.checkpoint_path + ".a") << "not hdf5 at all";
  const RunResult r = run_scene(s, o);
  EXPECT_EQ(r.status, RunStatus::completed);
  EXPECT_EQ(r.provenance.resumed_from_step, -1);
  EXPECT_EQ(r.provenance.steps, std::llround(s.time.duration_s / r.provenance.dt_s));
}

}  // namespace
}  // namespace gds
