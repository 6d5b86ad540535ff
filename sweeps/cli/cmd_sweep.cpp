// `gdsweep sweep PLAN -o DIR`: run a plan into a sweep folder (resumes when rerun);
// `gdsweep status DIR`: what is done, failed, pending; `gdsweep maps DIR`: maps, CSV and figures.
#include <algorithm>
#include <omp.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "engine/output/atomic_file.hpp"
#include "engine/common/input_error.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "sweeps/cli/commands.hpp"
#include "sweeps/hysteresis.hpp"
#include "sweeps/maps.hpp"
#include "sweeps/mpi.hpp"
#include "sweeps/refine.hpp"
#include "engine/run/progress.hpp"
#include "sweeps/sweep.hpp"

namespace gds::cli {

namespace {

namespace fs = std::filesystem;
using sweep::RunRow;
constexpr double kHysteresisK = 3.0;  // branches differ beyond 3 seed standard deviations
constexpr int kThreadsPerCore = 16;   // the most --threads per core a sweep accepts

struct SweepArgs {
  std::string plan, dir, progress = "auto";
  int threads = 0;
  bool dry_run = false, force = false, retry_failed = false;
  double max_walltime = 0;
};

// Says at the start when runs are shorter or coarser than the study validated.
void note_outside_validated_protocol(const sweep::Plan& plan) {
  std::size_t noted = 0;
  std::string first;
  for (const auto& r : plan.runs)
    if (r.valid)
      if (std::string n = outside_validated_protocol(r.scene); !n.empty() && noted++ == 0) first = n;
  if (noted) std::fprintf(stderr, "gdsweep: note: %zu of %zu runs are %s\n", noted, plan.runs.size(), first.c_str());
}

// A refined sweep's levels: how far it got, and how many cells each level bisected.
void print_refinement(const sweep::Plan& plan, const sweep::RefineReport& refined) {
  std::printf("refinement %s x %s: level %d of %d planned%s", plan.refine.axes[0].key.c_str(), plan.refine.axes[1].key.c_str(), refined.level,
              refined.levels, refined.final ? " (the last)" : "");
  for (std::size_t k = 0; k < refined.cells.size(); ++k)
    std::printf("%s level %zu: %zu of %zu cells bisected", k ? ";" : ":", k, refined.cells[k].refined, refined.cells[k].cells);
  std::printf("\n");
}

int sweep_command(const SweepArgs& a) {
  sweep::Plan plan;
  try {
    plan = sweep::load_plan(a.plan);
  } catch (const InputError& e) {
    return report_input_error(e);
  }
  const int threads = a.threads > 0 ? a.threads : omp_get_max_threads();
  // Far more threads than cores only costs memory (each holds a run) and can exhaust the
  // process's thread or stack limits: refused, with the rule.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (const int most = kThreadsPerCore * cores; threads > most)
    return report_input_error(InputError("--threads", std::to_string(threads),
                                         "must be at most " + std::to_string(most) + " (" + std::to_string(kThreadsPerCore) + " per core; this machine has " +
                                             std::to_string(cores) + " cores); leave --threads out to use every core"));
  sweep::MpiSession mpi;
  if (mpi.rank() == 0) note_outside_validated_protocol(plan);
  if (a.dry_run) {
    if (mpi.rank() == 0) {
      try {
        if (plan.refined()) sweep::print_refine_dry_run(plan, sweep::Paths{a.dir}, threads * mpi.ranks(), std::cout);
        else sweep::print_dry_run(plan, sweep::Paths{a.dir}, threads * mpi.ranks(), std::cout);
      } catch (const InputError& e) {
        return report_input_error(e);
      }
    }
    return 0;
  }
  sweep::SweepOptions opt;
  opt.dir = a.dir;
  opt.threads = threads;
  opt.force = a.force;
  opt.retry_failed = a.retry_failed;
  opt.max_walltime_s = a.max_walltime;
  opt.progress = a.progress;
  opt.command = "gdsweep sweep " + a.plan + " -o " + a.dir;
  mpi.configure(opt);
  sweep::SignalGuard guard;
  sweep::SweepReport rep;
  sweep::RefineReport refined;
  try {
    if (plan.refined()) {
      refined = sweep::run_refined_sweep(plan, opt);
      rep = refined.sweep;
    } else {
      rep = sweep::run_sweep(plan, opt);
    }
  } catch (const sweep::FolderBusy& e) {
    std::cerr << "gdsweep: error: " << e.what() << "\n";
    return sweep::kExitBusy;
  } catch (const InputError& e) {
    return mpi.rank() == 0 ? report_input_error(e) : kExitBadInput;
  } catch (const IoError& e) {  // full disk...: what is stored stays valid
    std::cerr << "gdsweep: sweep stopped: " << e.what()
              << "\n  stored runs, checkpoints and store.h5 are kept; once the cause is fixed, rerun the same command to resume:\n  gdsweep sweep "
              << a.plan << " -o " << a.dir << "\n";
    return kExitIoError;
  } catch (const std::exception& e) {
    std::cerr << "gdsweep: sweep failed: " << e.what() << "\n";
    return kExitIoError;
  }
  if (mpi.rank() != 0) return rep.complete ? 0 : sweep::kExitInterrupted;
  std::printf("%s: %zu runs: %zu reused, %zu run now, %zu failed%s; %s on %d thread(s)%s\n", plan.name.c_str(), rep.total, rep.reused,
              rep.ran, rep.failed, rep.complete ? "" : ", not finished", Progress::format_duration(rep.wall_s).c_str(), threads,
              mpi.ranks() > 1 ? (" x " + std::to_string(mpi.ranks()) + " ranks").c_str() : "");
  if (plan.refined()) print_refinement(plan, refined);
  std::printf("store: %s/store.h5\n", a.dir.c_str());
  if (!rep.complete) {
    const char* why = sweep::stop_signalled() ? "interrupted" : "stopped at the wall-time limit";
    std::fprintf(stderr, "gdsweep: %s; %zu run(s) checkpointed, %zu not started. Resume with the same command:\n  gdsweep sweep %s -o %s\n", why,
                 rep.interrupted, rep.skipped, a.plan.c_str(), a.dir.c_str());
    return sweep::kExitInterrupted;
  }
  std::fflush(stdout);
  sweep::print_results_guide(sweep::Paths{a.dir}, std::cout);
  return 0;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The hysteresis report of a continuation sweep: printed, and kept as maps/hysteresis.txt and .csv.
void write_hysteresis(const sweep::Paths& p, const sweep::Manifest& m, const std::map<std::string, RunRow>& rows, double k, bool print) {
  const auto pairs = sweep::hysteresis_report(p, m, rows, k);
  std::ostringstream os;
  sweep::print_hysteresis(os, m, pairs, k);
  const std::string csv = sweep::write_hysteresis_csv(p.maps_dir(), m, pairs);
  replace_file(p.maps_dir() + "/hysteresis.txt", os.str());
  if (print) std::cout << os.str();
  std::printf("hysteresis report: %s/hysteresis.txt, %s\n", p.maps_dir().c_str(), csv.c_str());
}

// A path as one argument of the plot script: "./-x" for "-x", so that no folder name is taken for
// an option.
std::string as_argument(const std::string& path) { return !path.empty() && path[0] == '-' ? "./" + path : path; }

// The figures of `gdsweep maps`: `gdsweep plot maps`, `plot hysteresis` (continuation) and
// `plot response` at each f (analysis/plots), each run with an argument vector.
void draw_map_figures(const sweep::Paths& p) {
  const auto m = sweep::read_manifest(p);
  std::set<double> freqs;
  const int level = m->column("refine_level");  // a refined sweep: the response at the coarse grid's frequencies
  if (const int c = m->column("f"); c >= 0)
    for (const auto& r : m->runs)
      if (level < 0 || r.numbers[static_cast<std::size_t>(level)] == 0) freqs.insert(r.numbers[static_cast<std::size_t>(c)]);
  const std::string dir = as_argument(p.dir), out = as_argument(p.maps_dir());
  std::vector<std::vector<std::string>> cmds = {{"maps", dir, "-o", out + "/maps"}};
  if (!m->continuation_axis.empty()) cmds.push_back({"hysteresis", dir, "-o", out + "/hysteresis"});
  for (double f : freqs) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", f);
    cmds.push_back({"response", dir, "--frequency", buf, "-o", out + "/response_f" + buf});
  }
  std::fflush(stdout);
  for (const auto& c : cmds)
    if (const int rc = run_plot(c); rc != 0) {
      std::string shown = "gdsweep plot";
      for (const auto& a : c) shown += " " + a;
      std::fprintf(stderr, "gdsweep: figures not drawn: `%s` exited with %d (it needs python3 with numpy and matplotlib; its message is above)\n",
                   shown.c_str(), rc);
      return;
    }
  std::error_code ec;
  std::vector<std::string> figs;
  for (const auto& e : fs::directory_iterator(p.maps_dir(), ec))
    if (e.path().extension() == ".png") figs.push_back(e.path().string());
  std::sort(figs.begin(), figs.end());
  std::printf("figures (PNG, and PDF beside each):\n");
  for (const auto& f : figs) std::printf("  %s\n", f.c_str());
}

int maps_command(const std::string& dir, bool plot) {
  const sweep::Paths p{dir};
  try {
    const auto m = sweep::read_manifest(p);
    if (!m) throw InputError("DIR", "\"" + dir + "\"", "is not a gdsweep sweep folder (no sweep.toml)");
    sweep::FolderLock lock(dir, "gdsweep maps " + dir);  // store.h5 is rewritten below
    sweep::remove_stale_temporaries(p);  // a killed maps' store.h5.tmp.<pid>: no writer is alive (the lock)
    const auto rows = sweep::load_rows(p, *m);
    sweep::rebuild_store(p, *m, rows, read_text(p.plan_copy()));
    lock.keep_record();
    const auto maps = sweep::build_maps(*m, rows);
    const auto files = sweep::write_maps_csv(p.maps_dir(), maps);
    std::printf("%zu map(s) written to %s (/maps, U and f as dimension scales)\n", maps.size(), p.store().c_str());
    for (const auto& f : files) std::printf("  %s\n", f.c_str());
    std::printf("where the answer stands (verdicts by area; the store's /maps/<name>/verdict_area_fraction):\n");
    for (const auto& mp : maps) std::printf("  %s\n", sweep::answer_line(mp, sweep::where_the_answer_stands(mp)).c_str());
    for (const auto& mp : maps)
      if (!mp.warning.empty()) std::printf("warning: map %s: %s\n", mp.name.c_str(), mp.warning.c_str());
    if (!m->continuation_axis.empty()) write_hysteresis(p, *m, rows, kHysteresisK, false);
    if (rows.size() < m->runs.size()) std::printf("note: %zu of %zu runs are not stored yet; their cells are NaN\n", m->runs.size() - rows.size(), m->runs.size());
  } catch (const sweep::FolderBusy& e) {
    std::cerr << "gdsweep: error: " << e.what() << "\n";
    return sweep::kExitBusy;
  } catch (const InputError& e) {
    return report_input_error(e);
  } catch (const std::exception& e) {
    std::cerr << "gdsweep: maps failed: " << e.what() << "\n";
    return kExitIoError;
  }
  if (plot) draw_map_figures(p);
  return 0;
}

// The required DIR argument of a command that reads a sweep folder.
std::shared_ptr<std::string> folder_argument(CLI::App* cmd, const char* help) {
  auto dir = std::make_shared<std::string>();
  cmd->add_option("dir", *dir, help)->required();
  return dir;
}

}  // namespace

Action add_hysteresis_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("hysteresis", "Continuation sweeps: bistable intervals, jump points and sizes of the up and down branches");
  auto dir = folder_argument(cmd, "Sweep folder of a plan with [continuation]");
  auto k = std::make_shared<double>(kHysteresisK);
  cmd->add_option("--k", *k, "Branches differ beyond k pooled seed standard deviations (default 3)")
      ->check(number_at_least(0, false, "must be a number >= 0"));
  return [dir, k] {
    const sweep::Paths p{*dir};
    try {
      const auto m = sweep::read_manifest(p);
      if (!m) throw InputError("DIR", "\"" + *dir + "\"", "is not a gdsweep sweep folder (no sweep.toml)");
      write_hysteresis(p, *m, sweep::load_rows(p, *m), *k, true);
    } catch (const InputError& e) {
      return report_input_error(e);
    } catch (const std::exception& e) {
      std::cerr << "gdsweep: hysteresis failed: " << e.what() << "\n";
      return kExitIoError;
    }
    return 0;
  };
}

Action add_sweep_command(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  auto* cmd = app.add_subcommand("sweep", "Run a sweep plan into a folder; rerun the same command to resume");
  cmd->add_option("plan", a->plan, "Plan file (.toml)")->required();
  cmd->add_option("-o,--output", a->dir, "Sweep folder (created; holds runs/, store.h5, ...)")->required();
  cmd->add_option("--threads", a->threads, "Worker threads (default: all cores)")
      ->check(number_at_least(1, true, "must be a whole number >= 1 (leave --threads out to use every core)"));
  cmd->add_flag("--dry-run", a->dry_run, "List the runs, their state, their count and the estimated cost; run nothing");
  cmd->add_option("--max-walltime", a->max_walltime, "Stop cleanly (checkpoints) after this many seconds")
      ->check(number_at_least(0, false, "must be a number of seconds >= 0 (0: no limit)"));
  cmd->add_flag("--force", a->force, "Run into a folder that holds a sweep of another base scene");
  cmd->add_flag("--retry-failed", a->retry_failed,
                "Rerun the runs stored as failed (unstable, invalid, error), e.g. after a fix of the scene or the code");
  cmd->add_option("--progress", a->progress, "Progress display: auto (bar on a terminal, lines otherwise), bar, lines, none")
      ->check(CLI::IsMember({"auto", "bar", "lines", "none"}));
  return [a] { return sweep_command(*a); };
}

Action add_status_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("status", "Show what a sweep folder holds: done, failed (with reasons), interrupted, pending");
  auto dir = folder_argument(cmd, "Sweep folder");
  auto digest = std::make_shared<bool>(false);
  cmd->add_flag("--digest", *digest, "Also print the digest of the result content (equal digests: bit-identical results)");
  auto runs = std::make_shared<bool>(false);
  cmd->add_flag("--runs", *runs, "Also list every run: geometry, U/r, f, status, eta, m/m_p, A_G/g and chaos verdict");
  return [dir, digest, runs] {
    try {
      if (*runs) {
        sweep::print_run_table(sweep::Paths{*dir}, std::cout);
        std::cout << "\n";
      }
      return sweep::print_status(sweep::Paths{*dir}, *digest, std::cout);
    } catch (const InputError& e) {
      return report_input_error(e);
    } catch (const std::exception& e) {
      std::cerr << "gdsweep: status failed: " << e.what() << "\n";
      return kExitIoError;
    }
  };
}

Action add_maps_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("maps", "Build eta(U,f), m/m_p(U,f), A_G/g(U,f) per geometry into the store, as CSV and as figures");
  auto dir = folder_argument(cmd, "Sweep folder");
  auto no_plot = std::make_shared<bool>(false);
  cmd->add_flag("--no-plot", *no_plot, "Do not draw figures");
  return [dir, no_plot] { return maps_command(*dir, !*no_plot); };
}

}  // namespace gds::cli
