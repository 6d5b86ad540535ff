#include "engine/run/checkpoint.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "engine/output/atomic_file.hpp"
#include "engine/output/h5.hpp"
#include "engine/common/hash.hpp"
#include "engine/output/particle_frames.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system_state.hpp"
#include "engine/twins/twins.hpp"
#include "gdsweep/version.hpp"

namespace gds {

std::uint64_t scene_hash(const Scene& scene) { return fnv1a(scene_to_toml(scene)); }

namespace {

void write_sums(const h5::Group& g, const std::string& name, const FourierSums& s) {
  g.write(name, std::vector<double>{s.sum, s.sum_xe.real(), s.sum_xe.imag(), s.sum_e.real(), s.sum_e.imag(), static_cast<double>(s.n)});
}
FourierSums read_sums(const h5::Group& g, const std::string& name) {
  const auto v = g.read_doubles(name);
  if (v.size() != 6) throw h5::Error(name + ": expected 6 values");
  FourierSums s;
  s.sum = v[0];
  s.sum_xe = {v[1], v[2]};
  s.sum_e = {v[3], v[4]};
  s.n = static_cast<long long>(v[5]);
  return s;
}

void write_file(const std::string& path, const System& sys, const Recorder& rec, const SettledState& settled, const RunLoopState& loop,
                const TwinRuns* twins, const std::vector<ParticleFrame>* frames) {
  const h5::File f(path, h5::File::Mode::in_memory);
  const auto root = f.root();
  root.attr("format", std::string("gdsweep-checkpoint"));
  root.attr("format_version", static_cast<std::int64_t>(kCheckpointFormatVersion));
  root.attr("code_version", std::string(build::kVersion) + " " + build::kGitCommit);
  root.attr("scene_hash", static_cast<std::int64_t>(scene_hash(sys.scene())));
  write_system_state(root, sys);

  const auto r = root.create_group("recorder");
  const Recorder::State st = rec.state();
  write_sums(r, "F", st.F);
  write_sums(r, "G", st.G);
  std::vector<double> hist;
  for (const auto& h : st.history) { hist.push_back(h[0]); hist.push_back(h[1]); }
  r.write("history", hist);
  r.attr("converged", static_cast<std::int64_t>(st.converged ? 1 : 0));
  if (rec.keeps_period_sums()) {  // stop.when = "answer" only: every other checkpoint keeps its layout
    write_sums(r, "Fp", st.Fp);
    write_sums(r, "Gp", st.Gp);
    std::vector<double> ps;
    for (const auto& q : st.period_sums) ps.insert(ps.end(), q.begin(), q.end());
    r.write("period_sums", ps);
  }
  r.write("t", rec.time());
  for (int k = 0; k < kSignalCount; ++k) r.write(std::string("signal_") + signal_name(static_cast<Signal>(k)), rec.all_signals()[k]);
  std::vector<double> strobe;
  for (const auto& sm : rec.strobe()) {
    strobe.insert(strobe.end(), {static_cast<double>(sm.period), sm.t, sm.z, sm.zdot, sm.measured ? 1.0 : 0.0});
  }
  r.write("strobe", strobe);

  const auto se = root.create_group("settled");
  se.attr("key", static_cast<std::int64_t>(settled.key));
  se.attr("settle_time_s", settled.settle_time_s);
  se.attr("settle_steps", static_cast<std::int64_t>(settled.settle_steps));
  se.attr("final_ke_per_grain_J", settled.final_ke_per_grain_J);
  write_rows(se, "x_rel", settled.x_rel);
  write_rows(se, "v", settled.v);
  write_rows(se, "w", settled.w);

  const auto lp = root.create_group("loop");
  lp.attr("wall_time_s", loop.wall_time_s);
  lp.attr("settle_wall_time_s", loop.settle_wall_time_s);
  lp.attr("max_overlap_m", loop.max_overlap_m);
  lp.attr("settled_reused", static_cast<std::int64_t>(loop.settled_reused ? 1 : 0));
  if (twins) twins->write(root.create_group("twins"));
  if (frames) {
    const auto pf = root.create_group("particle_frames");
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    for (const auto& fr : *frames) {
      steps.push_back(fr.step);
      times.push_back(fr.t);
    }
    pf.write("step", steps);
    pf.write("t", times);
  }
  root.attr("complete", static_cast<std::int64_t>(1));  // written last: a file without it is partial
  f.save();
}

long long peek_step(const std::string& path, std::uint64_t hash) {
  h5::File f(path, h5::File::Mode::read);
  const auto root = f.root();
  if (!root.has_attr("format") || root.attr_string("format") != "gdsweep-checkpoint") throw h5::Error("not a gdsweep checkpoint");
  if (root.attr_int("format_version") != kCheckpointFormatVersion) throw h5::Error("checkpoint format version differs");
  if (!root.has_attr("complete")) throw h5::Error("incomplete checkpoint");
  if (static_cast<std::uint64_t>(root.attr_int("scene_hash")) != hash) throw h5::Error("checkpoint of another scene");
  return root.attr_int("step");
}

void read_file(const std::string& path, System& sys, Recorder& rec, SettledState& settled, RunLoopState& loop, TwinRuns* twins,
               std::vector<ParticleFrame>* frames) {
  h5::File f(path, h5::File::Mode::read);
  const auto root = f.root();
  read_system_state(root, sys);

  const auto r = root.open_group("recorder");
  Recorder::State st;
  st.F = read_sums(r, "F");
  st.G = read_sums(r, "G");
  const auto hist = r.read_doubles("history");
  for (std::size_t k = 0; k + 1 < hist.size(); k += 2) st.history.push_back({hist[k], hist[k + 1]});
  st.converged = r.attr_int("converged") != 0;
  if (rec.keeps_period_sums()) {
    st.Fp = read_sums(r, "Fp");
    st.Gp = read_sums(r, "Gp");
    const auto ps = r.read_doubles("period_sums");
    if (ps.size() % 4 != 0 || ps.size() / 4 != st.history.size()) throw h5::Error("recorder: period_sums has the wrong size");
    for (std::size_t k = 0; k < ps.size(); k += 4) st.period_sums.push_back({ps[k], ps[k + 1], ps[k + 2], ps[k + 3]});
  }
  std::array<std::vector<double>, kSignalCount> data;
  for (int k = 0; k < kSignalCount; ++k) data[k] = r.read_doubles(std::string("signal_") + signal_name(static_cast<Signal>(k)));
  std::vector<StrobeSample> strobe;
  const auto sv = r.read_doubles("strobe");
  for (std::size_t k = 0; k + 4 < sv.size(); k += 5)
    strobe.push_back({static_cast<long long>(sv[k]), sv[k + 1], sv[k + 2], sv[k + 3], sv[k + 4] != 0.0});
  rec.restore(st, r.read_doubles("t"), std::move(data), std::move(strobe));

  const auto se = root.open_group("settled");
  settled.key = static_cast<std::uint64_t>(se.attr_int("key"));
  settled.settle_time_s = se.attr_double("settle_time_s");
  settled.settle_steps = se.attr_int("settle_steps");
  settled.final_ke_per_grain_J = se.attr_double("final_ke_per_grain_J");
  read_rows(se, "x_rel", settled.x_rel);
  read_rows(se, "v", settled.v);
  read_rows(se, "w", settled.w);

  const auto lp = root.open_group("loop");
  loop.wall_time_s = lp.attr_double("wall_time_s");
  loop.settle_wall_time_s = lp.attr_double("settle_wall_time_s");
  loop.max_overlap_m = lp.attr_double("max_overlap_m");
  loop.settled_reused = lp.attr_int("settled_reused") != 0;
  if (twins) twins->read(root.open_group("twins"));
  if (frames) {
    const auto pf = root.open_group("particle_frames");
    const auto steps = pf.read_ints("step");
    const auto times = pf.read_doubles("t");
    if (steps.size() != times.size()) throw h5::Error("particle_frames: step and t differ in length");
    frames->clear();
    for (std::size_t k = 0; k < steps.size(); ++k) frames->push_back({static_cast<long long>(steps[k]), times[k]});
  }
}

}  // namespace

void Checkpointer::write(const System& sys, const Recorder& rec, const SettledState& settled, const RunLoopState& loop, const TwinRuns* twins,
                         const std::vector<ParticleFrame>* frames) {
  // (a failed write leaves both files as they were: the other one stays the newest good copy)
  replace_file(path(next_), [&](const std::string& tmp) { write_file(tmp, sys, rec, settled, loop, twins, frames); });
  next_ = 1 - next_;
}

std::optional<CheckpointData> Checkpointer::restore(System& sys, Recorder& rec, SettledState& settled, RunLoopState& loop, TwinRuns* twins,
                                                    std::vector<ParticleFrame>* frames) {
  const std::uint64_t hash = scene_hash(sys.scene());
  long long best_step = -1;
  int best = -1;
  for (int k = 0; k < 2; ++k) {
    if (!std::filesystem::exists(path(k))) continue;
    try {
      const long long st = peek_step(path(k), hash);
      if (st > best_step) { best_step = st; best = k; }
    } catch (const std::exception& e) {
      std::cerr << "gdsweep: note: ignoring checkpoint " << path(k) << ": " << e.what() << "\n";
    }
  }
  // Newest first; fall back to the other file if the newest cannot be read in full.
  for (int attempt = 0; attempt < 2 && best >= 0; ++attempt) {
    const int k = attempt == 0 ? best : 1 - best;
    if (attempt == 1 && !std::filesystem::exists(path(k))) break;
    try {
      if (attempt == 1) peek_step(path(k), hash);
      read_file(path(k), sys, rec, settled, loop, twins, frames);
      next_ = 1 - k;  // never overwrite the file we resumed from first
      return CheckpointData{hash, sys.step_index(), path(k)};
    } catch (const std::exception& e) {
      std::cerr << "gdsweep: note: cannot resume from " << path(k) << ": " << e.what() << "\n";
    }
  }
  return std::nullopt;
}

void Checkpointer::remove() const {
  for (int k = 0; k < 2; ++k) std::remove(path(k).c_str());
}

bool Checkpointer::any_exists() const {
  std::error_code ec;
  return enabled() && (std::filesystem::exists(path(0), ec) || std::filesystem::exists(path(1), ec));
}

}  // namespace gds
