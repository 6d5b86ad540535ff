// Grain frames (record.particles, engine/output/particle_frames.hpp): the keys and their errors, the
// schedule, results untouched by the output, and a series that an interruption and a resume from
// an older checkpoint leave without gaps or duplicates.
#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>

#include "engine/run/checkpoint.hpp"
#include "engine/common/input_error.hpp"
#include "engine/output/particle_frames.hpp"
#include "engine/run/run.hpp"
#include "engine/scene/scene_io.hpp"
#include "same_run.hpp"

namespace gds {
namespace {

namespace fs = std::filesystem;

struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("gdsweep_frames_" + std::to_string(::getpid()));
  Tmp() { fs::create_directories(dir); }
  ~Tmp() { fs::remove_all(dir); }
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The message of the InputError that parsing `text` throws ("" if none).
std::string parse_error(const std::string& text) {
  try {
    parse_scene_toml(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

Scene small_scene() {
  Scene s = preset_scene("cone");  // walls and cone in the surface file
  s.particles.count = 40;
  s.drive.amplitude_m = 1.0 * 0.003;
  s.time.dt_s = 5e-7;
  s.time.duration_s = 0.3;
  s.time.transient_s = 0.1;
  return s;
}

TEST(ParticleFrames, BadValuesNameKeyValueAndRule) {
  const std::string mode = parse_error("[record]\nparticles = \"sometimes\"\n");
  EXPECT_NE(mode.find("record.particles"), std::string::npos) << mode;
  EXPECT_NE(mode.find("sometimes"), std::string::npos) << mode;
  EXPECT_NE(mode.find("off, steps, phase"), std::string::npos) << mode;
  const std::string every = parse_error("[record]\nparticles = \"steps\"\nparticles_every = 0\n");
  EXPECT_NE(every.find("record.particles_every"), std::string::npos) << every;
  EXPECT_NE(every.find(">= 1"), std::string::npos) << every;
  const std::string phase = parse_error("[record]\nparticles = \"phase\"\nparticles_phase = 7.0\n");
  EXPECT_NE(phase.find("record.particles_phase"), std::string::npos) << phase;
  EXPECT_NE(phase.find("[0, 2 pi)"), std::string::npos) << phase;
  const std::string many = parse_error("[record]\nparticles = \"phase\"\nparticles_per_period = 100000\n");
  EXPECT_NE(many.find("record.particles_per_period"), std::string::npos) << many;
  EXPECT_NE(many.find("steps per drive period"), std::string::npos) << many;
  const std::string late = parse_error("[record]\nparticles = \"steps\"\nparticles_start = 5.0\n");
  EXPECT_NE(late.find("record.particles_start"), std::string::npos) << late;
  const std::string typo = parse_error("[record]\nparticle = \"steps\"\n");
  EXPECT_NE(typo.find("did you mean record.particles"), std::string::npos) << typo;
}

TEST(ParticleFrames, OutputOnlyKeysKeepTheRunIdentity) {
  const Scene off = preset_scene("flat");
  Scene on = off;
  on.record.particles.mode = ParticleFrames::phase;
  on.record.particles.per_period = 8;
  // the run id, plan base hash and settle key are taken of the identity text: unchanged
  EXPECT_EQ(scene_identity_text(on), scene_identity_text(off));
  // off: the resolved text (and every stored checkpoint hash) is what it was before the keys
  EXPECT_EQ(scene_to_toml(off).find("particles ="), std::string::npos);
  // on: written, so a checkpoint of one frame setting never resumes a run of another
  EXPECT_NE(scene_to_toml(on).find("particles = 'phase'"), std::string::npos);
  EXPECT_NE(scene_hash(on), scene_hash(off));
  // and the resolved text reads back to the same scene
  EXPECT_EQ(scene_to_toml(parse_scene_toml(scene_to_toml(on))), scene_to_toml(on));
}

TEST(ParticleFrames, ScheduleEveryStepsAndPerPeriodAtAPhase) {
  Scene s = preset_scene("flat");
  s.record.particles.mode = ParticleFrames::steps;
  s.record.particles.every_steps = 250;
  s.record.particles.start_s = 0.00999;  // step 9991 of 0.999995e-6 s (dt snapped to the period)
  const double dt = 1.0 / (15.0 * steps_per_period(s));
  const ParticleSchedule steps(s, dt);
  int n = 0;
  for (long long k = 0; k < 20000; ++k) n += steps.due(k);
  EXPECT_EQ(n, 40);  // 10000..19750
  EXPECT_FALSE(steps.due(9750));
  EXPECT_TRUE(steps.due(10000));

  s.record.particles = {};
  s.record.particles.mode = ParticleFrames::phase;
  s.record.particles.per_period = 4;
  s.record.particles.phase_rad = std::numbers::pi / 2;  // a quarter period in
  const long long spp = steps_per_period(s);
  const ParticleSchedule phase(s, 1.0 / (15.0 * spp));
  std::vector<long long> due;
  for (long long k = 0; k < 3 * spp; ++k)
    if (phase.due(k)) due.push_back(k);
  ASSERT_EQ(due.size(), 12u);
  EXPECT_EQ(due[0], 0);  // j = 3: phase pi/2 + 3 pi/2 = 0 (mod 2 pi)
  EXPECT_EQ(due[1], std::llround(0.25 * spp));
  EXPECT_EQ(due[4], spp);

  // dt not aligned to the period: the first step at or after each frame time, 4 per period
  s.time.align_dt_to_period = false;
  s.time.dt_s = 1.3e-6;
  const ParticleSchedule loose(s, s.time.dt_s);
  int m = 0;
  const auto steps_10T = static_cast<long long>(10.0 / 15.0 / s.time.dt_s);
  for (long long k = 0; k < steps_10T; ++k) m += loose.due(k);
  EXPECT_EQ(m, 40);
}

TEST(ParticleFrames, ResultsAreBitIdenticalWithFramesOnOrOff) {
  const Scene off = small_scene();
  Scene on = off;
  on.record.particles.mode = ParticleFrames::steps;
  on.record.particles.every_steps = 2000;
  Tmp tmp;
  RunOptions o;
  o.particles_dir = (tmp.dir / "run.vtk").string();
  const RunResult a = run_scene(off);
  const RunResult b = run_scene(on, o);
  ASSERT_EQ(a.status, RunStatus::completed);
  test::expect_same_run(a, b);
  EXPECT_EQ(a.settled.x_rel.matrix(), b.settled.x_rel.matrix());
  const long long expected = b.provenance.steps / 2000 + 1;  // t = 0 included
  EXPECT_EQ(b.particle_frames, expected);
  EXPECT_TRUE(a.particles_dir.empty());
  // the .pvd files list every frame, and every file they name is there
  const std::string pvd = read_text(fs::path(o.particles_dir) / "grains.pvd");
  std::size_t listed = 0;
  for (std::size_t p = pvd.find("file=\""); p != std::string::npos; p = pvd.find("file=\"", p + 1)) ++listed;
  EXPECT_EQ(listed, static_cast<std::size_t>(expected));
  EXPECT_TRUE(fs::exists(fs::path(o.particles_dir) / frame_file_name("grains", static_cast<std::size_t>(expected - 1))));
  EXPECT_TRUE(fs::exists(fs::path(o.particles_dir) / frame_file_name("walls", static_cast<std::size_t>(expected - 1))));
  EXPECT_FALSE(fs::exists(fs::path(o.particles_dir) / frame_file_name("grains", static_cast<std::size_t>(expected))));
}

// The series after an interruption, and a resume from the older of the two checkpoints (as after
// a kill just after a checkpoint, with frames written since), equals the uninterrupted run's
// file for file, byte for byte.
TEST(ParticleFrames, ResumedSeriesHasNoGapsNorDuplicates) {
  Scene s = small_scene();
  s.record.particles.mode = ParticleFrames::phase;
  s.record.particles.per_period = 3;
  s.record.particles.phase_rad = 1.0;
  Tmp tmp;
  RunOptions ref_opt;
  ref_opt.particles_dir = (tmp.dir / "ref.vtk").string();
  const RunResult reference = run_scene(s, ref_opt);
  ASSERT_EQ(reference.status, RunStatus::completed);
  const ParticleSchedule schedule(s, reference.provenance.dt_s);
  long long due = 0;
  for (long long k = 0; k <= reference.provenance.steps; ++k) due += schedule.due(k);
  EXPECT_EQ(reference.particle_frames, due);
  EXPECT_GE(due, 3 * 4) << "0.3 s at 15 Hz: 4.5 periods, 3 frames in each whole one";

  RunOptions o;
  o.particles_dir = (tmp.dir / "run.vtk").string();
  o.checkpoint_path = (tmp.dir / "run").string();
  o.checkpoint_every_periods = 1;
  o.stop_requested = [polls = std::make_shared<int>(0)] { return ++*polls == 40; };  // step 163840: period 1, after a frame
  const RunResult first = run_scene(s, o);
  ASSERT_EQ(first.status, RunStatus::interrupted);
  const fs::path a = o.checkpoint_path + ".a", b = o.checkpoint_path + ".b";
  ASSERT_TRUE(fs::exists(a) && fs::exists(b));
  fs::remove(fs::last_write_time(a) > fs::last_write_time(b) ? a : b);  // the interruption's checkpoint
  const long long frames_before = first.particle_frames;

  o.stop_requested = nullptr;
  const RunResult resumed = run_scene(s, o);
  ASSERT_EQ(resumed.status, RunStatus::completed);
  EXPECT_GT(resumed.provenance.resumed_from_step, 0);
  EXPECT_LT(resumed.provenance.resumed_from_step, first.provenance.steps) << "resumed from the older checkpoint";
  EXPECT_GT(frames_before, 0);
  test::expect_same_run(reference, resumed);
  EXPECT_EQ(resumed.particle_frames, reference.particle_frames);
  std::vector<std::string> names_ref, names_run;
  for (const auto& e : fs::directory_iterator(ref_opt.particles_dir)) names_ref.push_back(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(o.particles_dir)) names_run.push_back(e.path().filename().string());
  std::sort(names_ref.begin(), names_ref.end());
  std::sort(names_run.begin(), names_run.end());
  EXPECT_EQ(names_ref, names_run);
  for (const auto& n : names_ref)
    EXPECT_EQ(read_text(fs::path(ref_opt.particles_dir) / n), read_text(fs::path(o.particles_dir) / n)) << n;
}

TEST(ParticleFrames, FreshRunClearsAnEarlierSeriesOnly) {
  Tmp tmp;
  const fs::path dir = tmp.dir / "old.vtk";
  fs::create_directories(dir);
  for (const char* n : {"grains_000099.vtp", "walls_000099.vtp", "grains_000001.vtp.tmp.123", "notes.txt", "grains_final.vtp"})
    std::ofstream(dir / n) << "x";
  Scene s = small_scene();
  s.time.duration_s = 0.15;
  s.time.transient_s = 0.05;
  s.record.particles.mode = ParticleFrames::steps;
  s.record.particles.every_steps = 110000;
  RunOptions o;
  o.particles_dir = dir.string();
  const RunResult r = run_scene(s, o);
  EXPECT_EQ(r.particle_frames, 3);  // steps 0, 110000, 220000 of 299999
  EXPECT_FALSE(fs::exists(dir / "grains_000099.vtp"));
  EXPECT_FALSE(fs::exists(dir / "walls_000099.vtp"));
  EXPECT_FALSE(fs::exists(dir / "grains_000001.vtp.tmp.123"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt")) << "a file of the user's is not touched";
  EXPECT_TRUE(fs::exists(dir / "grains_final.vtp"));
  EXPECT_TRUE(fs::exists(dir / "grains_000002.vtp"));
}

}  // namespace
}  // namespace gds
