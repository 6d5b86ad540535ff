#pragma once
// Checkpoints of a running run: everything that evolves (LAMMPS's lesson: what is not in the
// restart file diverges), so that a resumed run repeats the same additions in the same order and
// ends bit-identical to an uninterrupted one. Two alternating files (PATH.a, PATH.b), each
// written to a temporary file and renamed: a kill during a write never destroys the only copy.
#include <optional>
#include <string>

#include "engine/output/h5.hpp"
#include "engine/system/placement.hpp"
#include "engine/run/recorder.hpp"
#include "engine/system/system.hpp"

namespace gds {

inline constexpr int kCheckpointFormatVersion = 1;

// What the run loop keeps besides System and Recorder.
struct RunLoopState {
  double wall_time_s = 0;       // driven-phase wall time spent before this checkpoint
  double settle_wall_time_s = 0;
  double max_overlap_m = 0;
  bool settled_reused = false;
};

struct CheckpointData {
  std::uint64_t scene_hash = 0;
  long long step = 0;
  std::string file;  // the file it was read from
};

std::uint64_t scene_hash(const Scene& scene);

class TwinRuns;
struct ParticleFrame;

class Checkpointer {
 public:
  explicit Checkpointer(std::string base_path) : base_(std::move(base_path)) {}
  bool enabled() const { return !base_.empty(); }

  // Writes the next of the two alternating files (with the twin runs' state and the grain frames
  // written so far, when given).
  void write(const System& sys, const Recorder& rec, const SettledState& settled, const RunLoopState& loop, const TwinRuns* twins = nullptr,
             const std::vector<ParticleFrame>* frames = nullptr);
  // Restores the newest valid checkpoint of this scene into sys/rec; returns nothing if there is
  // none (a missing, truncated, corrupt or foreign file is skipped, with a note on stderr).
  // With `twins`, their state must be in the file too (group /twins); with `frames`, the grain
  // frames' list (group /particle_frames).
  std::optional<CheckpointData> restore(System& sys, Recorder& rec, SettledState& settled, RunLoopState& loop, TwinRuns* twins = nullptr,
                                        std::vector<ParticleFrame>* frames = nullptr);
  // Deletes both files (after the result is stored).
  void remove() const;
  // Whether either file exists (a checkpoint to resume from, or to keep after an error).
  bool any_exists() const;

  std::string path(int k) const { return base_ + (k == 0 ? ".a" : ".b"); }

 private:
  std::string base_;
  int next_ = 0;
};

}  // namespace gds
