#pragma once
// Grain frames for ParaView (record.particles, engine/README.md): VTK XML PolyData files in a
// folder beside the run file, the way LIGGGHTS, MercuryDPM and Yade users load them.
//   grains_NNNNNN.vtp  one vertex per grain: points `position` (m), point data `radius` (m),
//                      `velocity` (m/s), `speed` (m/s), `angular_velocity` (rad/s), `id`;
//                      field data `TimeValue` (s), `step`, `cavity_z` (m), `cavity_zdot` (m/s)
//   walls_NNNNNN.vtp   the cavity's surfaces at that moment: box walls, cone, obstacles as
//                      polygons, cell data `surface` (0 floor, 1 ceiling, 2 side wall, 3 cone,
//                      4 obstacle)
//   grains.pvd, walls.pvd  the two series with their simulation times
// Everything is in the lab frame, z up (the engine's frame): the cavity's surfaces are written
// with each frame, moved up by the primary mass's z, so both series play together in ParaView.
// Arrays are base64 binary (format="binary", header_type UInt64, little endian, Float64): exact
// doubles, a third of the size of ASCII.
// Every file is written whole to a temporary and renamed (engine/output/atomic_file.hpp), the .pvd files
// after the frames they list: a reader never sees a half-written file nor a .pvd naming a frame
// that is not there. The frame list is part of the checkpoint, so a resumed run continues the
// series from the checkpoint (frames written after it by the interrupted session are rewritten,
// with the same content, never duplicated).
#include <chrono>
#include <string>
#include <vector>

#include "engine/scene/scene.hpp"
#include "engine/system/system.hpp"

namespace gds {

struct ParticleFrame {
  long long step = 0;  // driven step
  double t = 0;        // drive time (s)
};

// Which driven steps get a frame (record.particles*).
class ParticleSchedule {
 public:
  ParticleSchedule(const Scene& scene, double dt);
  bool due(long long step) const;

 private:
  ParticleFrames mode_;
  long long every_ = 1, spp_ = 0, first_ = 0;
  std::vector<long long> offsets_;  // phase mode, dt aligned: steps into each period, sorted
  double per_T_ = 0, phase_frac_ = 0, phase_frames_ = 0;  // phase mode, dt not aligned: frames per step, phase / 2 pi, in frames
};

// The VTK text of one grains frame, and of the cavity's surfaces with the floor at height z.
std::string grains_vtp(const System& sys);
std::string walls_vtp(const CavityGeometry& geo, double z, double t);
// A .pvd collection of `files` at `frames`' times.
std::string pvd_text(const std::vector<ParticleFrame>& frames, const std::string& prefix);
// The file of frame k: prefix_NNNNNN.vtp.
std::string frame_file_name(const std::string& prefix, std::size_t k);

class ParticleWriter {
 public:
  ParticleWriter(const Scene& scene, double dt, std::string dir);

  // A fresh run: creates the folder and removes the series files of an earlier run in it.
  void start();
  // A resumed run: the frames up to its checkpoint stand; later ones are removed (the run writes
  // them again) and the .pvd files list exactly the frames kept.
  void resume(std::vector<ParticleFrame> frames);
  // After each driven step (and at t = 0): a frame if this step is due.
  void after_step(const System& sys);
  // Rewrites the .pvd files (at checkpoints and at the end).
  void flush();

  const std::vector<ParticleFrame>& frames() const { return frames_; }
  const std::string& dir() const { return dir_; }

 private:
  void remove_series_from(std::size_t first_frame) const;

  ParticleSchedule schedule_;
  std::string dir_;
  std::vector<ParticleFrame> frames_;
  std::size_t listed_ = 0;  // frames in the .pvd files on disk
  std::chrono::steady_clock::time_point last_flush_{};
};

}  // namespace gds
