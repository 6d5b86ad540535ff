// `gdsweep run SCENE -o OUT.h5`: one run, from a preset or scene file to an HDF5 result;
// `gdsweep scene SCENE`: print the resolved scene.
#include <fcntl.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>

#include "analysis/answer.hpp"
#include "engine/output/atomic_file.hpp"
#include "engine/run/checkpoint.hpp"
#include "engine/common/input_error.hpp"
#include "engine/system/placement.hpp"
#include "engine/run/run.hpp"
#include "engine/output/run_output.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "engine/scene/scene_io.hpp"
#include "sweeps/cli/commands.hpp"
#include "sweeps/sweep.hpp"

namespace gds::cli {

void add_override_option(CLI::App& cmd, Overrides& o) {
  cmd.add_option("--set", o.items, "Override a scene key, KEY=VALUE in TOML syntax (repeatable), e.g. --set drive.amplitude_r=1.0");
}

int report_input_error(const std::exception& e) {
  std::cerr << "gdsweep: error: " << e.what() << "\n";
  return kExitBadInput;
}

// CLI11's NonNegativeNumber prints its bounds with std::to_string (DBL_MAX has 309 digits), and
// an unsigned option takes "-3" as 2^64 - 3: the rule in words, checked on the text.
CLI::Validator number_at_least(double lo, bool integer, const std::string& rule) {
  return CLI::Validator(
      [lo, integer, rule](std::string& s) -> std::string {
        double v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        const bool ok = r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v) && v >= lo && (!integer || v == std::floor(v));
        return ok ? std::string() : s + ": " + rule;
      },
      "");
}

namespace {

Scene resolve(const std::string& scene_arg, const Overrides& o) {
  Scene s = load_scene(scene_arg);
  for (const auto& item : o.items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--set", "\"" + item + "\"", "must have the form KEY=VALUE");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    toml::table t;
    try {
      t = toml::parse("v = " + value);
    } catch (const toml::parse_error&) {
      // a bare word is taken as a string (e.g. --set cone.orientation=funnel)
      t = toml::table{{"v", value}};
    }
    apply_scene_override(s, key, *t.get("v"));
  }
  validate_scene(s);
  return s;
}

// The folder of `path` exists, is a folder and takes a new file (access(2) says yes to root
// everywhere, even on /proc: a probe file is created and removed instead). `path` itself is
// then free to be written as path.tmp.<pid>.
void check_folder_of(const std::string& option, const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string shown = "\"" + path + "\"";
  std::error_code ec;  // (the throwing overloads fail on, e.g., a folder we may not search)
  if (!fs::exists(dir, ec)) throw InputError(option, shown, "the folder " + dir.string() + " does not exist");
  if (!fs::is_directory(dir, ec)) throw InputError(option, shown, dir.string() + " is not a folder");
  const std::string probe = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) throw InputError(option, shown, "the folder " + dir.string() + " is not writable (" + std::strerror(errno) + ")");
  ::close(fd);
  ::unlink(probe.c_str());
}

// Refuse bad output paths before any work is done: a long run must not end on an output it
// cannot write.
void check_output(const std::string& option, const std::string& out, bool force) {
  namespace fs = std::filesystem;
  const std::string shown = "\"" + out + "\"";
  std::error_code ec;
  if (fs::is_directory(out, ec)) throw InputError(option, shown, "is a folder");
  if (fs::exists(out, ec) && !force) throw InputError(option, shown, "exists; pass --force to overwrite it");
  check_folder_of(option, out);
}

// Refuse a checkpoint path whose folder is missing or not writable before the run starts, not at
// its first checkpoint, 30 s of work later.
void check_checkpoint_path(const std::string& base) {
  std::error_code ec;
  const Checkpointer ck(base);
  for (const int k : {0, 1})
    if (std::filesystem::is_directory(ck.path(k), ec)) throw InputError("--checkpoint", "\"" + base + "\"", ck.path(k) + " is a folder");
  check_folder_of("--checkpoint", base);
}

// The grain frames' folder of a run file (record.particles): OUT.vtk beside OUT.h5.
std::string particles_dir_of(const std::string& out) {
  const std::filesystem::path p(out);
  return (p.extension() == ".h5" ? std::filesystem::path(p).replace_extension(".vtk") : std::filesystem::path(out + ".vtk")).string();
}

// The frames' folder may hold an earlier run's frames: kept unless --force, or unless this run
// resumes from a checkpoint (the series it began); a file of that name is refused.
void check_particles_dir(const std::string& dir, bool force, bool resumable) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string shown = "\"" + dir + "\"";
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw InputError("record.particles", shown, "the frames' folder beside the output is a file");
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec) && !force && !resumable)
    throw InputError("record.particles", shown, "the frames' folder exists (an earlier run's frames); pass --force to replace them");
}

struct RunArgs {
  std::string scene, out, settled_in, settled_out, checkpoint;
  double checkpoint_every_s = 30;
  Overrides overrides;
  bool force = false, quiet = false;
};

// The scene and the run's options from the arguments, every input checked before the run
// starts (throws InputError).
void prepare_run(const RunArgs& a, Scene& scene, RunOptions& opt) {
  scene = resolve(a.scene, a.overrides);
  check_output("-o", a.out, a.force);
  if (!a.settled_out.empty()) check_output("--save-settled", a.settled_out, a.force);
  if (!a.checkpoint.empty()) check_checkpoint_path(a.checkpoint);
  if (scene.record.particles.mode != ParticleFrames::off) {
    opt.particles_dir = particles_dir_of(a.out);
    check_particles_dir(opt.particles_dir, a.force, Checkpointer(a.checkpoint).any_exists());
  }
  if (!a.settled_in.empty()) {
    opt.settled = read_settled(a.settled_in);
    if (opt.settled->key != settle_key(scene))  // (run_scene checks it too, without the file name)
      throw InputError("--settled", "\"" + a.settled_in + "\"",
                       "was made for another scene: geometry, grains, contact law, gravity, settle dt or seed differ");
  }
}

// The result and the cost of a run that ended normally, on stdout.
void print_result(const Scene& scene, const RunResult& run, const std::string& out) {
  const auto& f = run.fundamentals;
  const auto& p = run.provenance;
  std::printf("%s: eta = %.5g  m/m_p = %.5g  A_G/g = %.4g  over %lld periods (%s)\n", scene.name.c_str(), f.eta, f.mass_ratio, f.A_G_over_g,
              f.periods, status_name(run.status));
  if (scene.record.energy_balance)
    std::printf("energy balance: work of F %.4g J, dissipated %.4g J, residual %.3g J (%.2g of turnover)\n", run.energy.work_F_J,
                run.energy.dissipated_J, run.energy.residual_J, run.energy.relative_residual);
  std::printf("steps = %lld  dt = %.6g s  wall = %.3f s  settle = %.3f s%s\n", p.steps, p.dt_s, p.wall_time_s, p.settle_wall_time_s,
              p.settled_reused ? " (reused)" : "");
  std::printf("grain pairs per step: %.0f candidates, %.0f in contact; %d list rebuilds\n", p.pair_candidates_per_step, p.contacts_per_step, p.rebuilds);
  std::printf("ns_per_particle_step = %.3f\n", p.ns_per_particle_step);
  std::printf("cpu_ns_per_particle_step = %.3f\n", p.cpu_ns_per_particle_step);
  std::printf("wrote %s\n", out.c_str());
  if (!run.particles_dir.empty())
    std::printf("wrote %lld grain frames in %s (grains.pvd, walls.pvd: open them in ParaView)\n", run.particle_frames, run.particles_dir.c_str());
}

int run_command(const RunArgs& a) {
  Scene scene;
  RunOptions opt;
  try {
    prepare_run(a, scene, opt);
  } catch (const InputError& e) {
    return report_input_error(e);
  }
  if (const std::string note = outside_validated_protocol(scene); !note.empty()) {  // (also with -q: it is about the results)
    std::fprintf(stderr, "gdsweep: note: this run is %s\n", note.c_str());
  }
  opt.progress = !a.quiet;
  opt.checkpoint_path = a.checkpoint;  // resumed from when rerun; removed once OUT is written
  opt.checkpoint_every_wall_s = a.checkpoint_every_s;
  // With a checkpoint, SIGINT, SIGTERM and SIGHUP stop the run at its next poll with a checkpoint
  // (exit 5, resumed by the same command); without one there is nothing to keep and the default
  // action ends the process at once.
  std::optional<sweep::SignalGuard> guard;
  if (!a.checkpoint.empty()) {
    guard.emplace();
    opt.stop_requested = [] { return sweep::stop_signalled(); };
  }
  const auto resume = [&a] {
    return Checkpointer(a.checkpoint).any_exists() ? std::string("\n  (the last good checkpoint is kept: rerun the same command to resume from it)")
                                           : std::string();
  };
  if (scene.stop.when == StopWhen::answer) opt.answer = analysis::answer_hook();  // the verdict decides the length
  RunResult run;
  try {
    run = run_scene(scene, opt);
  } catch (const InputError& e) {
    return report_input_error(e);
  } catch (const IoError& e) {  // a checkpoint could not be written
    std::cerr << "gdsweep: run stopped: " << e.what() << resume() << "\n";
    return kExitIoError;
  } catch (const std::exception& e) {
    std::cerr << "gdsweep: run failed: " << e.what() << "\n";
    return kExitRunFailed;
  }
  if (run.status == RunStatus::interrupted) {
    const int sig = sweep::stop_signal_number();
    std::cerr << "gdsweep: run interrupted" << (sig ? std::string(" by ") + ::strsignal(sig) : std::string()) << " at t = " << run.provenance.steps * run.provenance.dt_s
              << " s of driving; " << (Checkpointer(a.checkpoint).any_exists() ? "its checkpoint " + a.checkpoint + ".a/.b is kept" : std::string("no checkpoint was written"))
              << ". Resume with the same command.\n";
    return kExitInterrupted;
  }
  try {
    write_run_file(run, a.out);
    if (!a.settled_out.empty()) save_settled(run.settled, a.settled_out);
  } catch (const std::exception& e) {
    std::cerr << "gdsweep: cannot write results: " << e.what() << resume() << "\n";
    return kExitIoError;
  }
  if (!a.checkpoint.empty()) Checkpointer(a.checkpoint).remove();
  if (run.status == RunStatus::unstable) {
    std::cerr << "gdsweep: run UNSTABLE at step " << run.failure.step << " (t = " << run.failure.time_s << " s): " << run.failure.reason
              << "\n  hint: " << run.failure.hint << "\n  (stored as failed in " << a.out << ")\n";
    return kExitRunFailed;
  }
  print_result(scene, run, a.out);
  return 0;
}

}  // namespace

Action add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand("run", "Run one scene (preset name or scene file) and write its HDF5 result");
  cmd->add_option("scene", a->scene, "Preset (flat, cone, obstacles) or scene file (.toml)")->required();
  cmd->add_option("-o,--output", a->out, "Output HDF5 file")->required();
  add_override_option(*cmd, a->overrides);
  cmd->add_option("--settled", a->settled_in, "Start from this settled state (a run's .h5 or a --save-settled file) instead of settling");
  cmd->add_option("--save-settled", a->settled_out, "Also save the settled state to this file, for reuse");
  cmd->add_option("--checkpoint", a->checkpoint,
                  "Checkpoint the run to PATH.a / PATH.b; rerun the same command to resume from it (removed once OUT is written)");
  cmd->add_option("--checkpoint-every", a->checkpoint_every_s, "Seconds of wall time between checkpoints (default 30)")->check(CLI::PositiveNumber);
  cmd->add_flag("--force", a->force, "Overwrite the output file (and the --save-settled file) if it exists");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress display (notes about the results and errors are still printed)");
  return [a] { return run_command(*a); };
}

Action add_scene_command(CLI::App& app) {
  auto scene = std::make_shared<std::string>();
  auto o = std::make_shared<Overrides>();
  auto* cmd = app.add_subcommand("scene", "Print the resolved scene (all defaults filled in, SI units) as TOML");
  cmd->add_option("scene", *scene, "Preset (flat, cone, obstacles) or scene file (.toml)")->required();
  add_override_option(*cmd, *o);
  return [scene, o] {
    try {
      std::cout << scene_to_toml(resolve(*scene, *o));
      return 0;
    } catch (const InputError& e) {
      return report_input_error(e);
    }
  };
}

}  // namespace gds::cli
