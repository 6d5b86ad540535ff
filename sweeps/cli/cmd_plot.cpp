// `gdsweep plot KIND INPUT... [-o OUT] [options]`: the figures (trajectory, phase, poincare,
// spectrum, response, maps) are drawn by analysis/plots/gdsweep_plot.py with Debian's matplotlib;
// this runs it and passes its exit code through. Every argument after `plot` goes to the script
// unchanged (`gdsweep plot --help`, `gdsweep plot phase --help` show its help).
//
// The script: $GDSWEEP_PLOT_SCRIPT if set, else the source tree's copy (compile definition below).
// The interpreter: $GDSWEEP_PYTHON if set, else /usr/bin/python3 (the one with h5py/matplotlib).
#include <sys/wait.h>
#include <csignal>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/common/input_error.hpp"
#include "sweeps/cli/commands.hpp"

// The build gives the source tree (sweeps/CMakeLists.txt: GDSWEEP_SOURCE_DIR), used when no
// installed copy sits beside the binary; GDSWEEP_PLOT_SCRIPT overrides both.
#ifndef GDSWEEP_PLOT_SCRIPT_DEFAULT
#ifdef GDSWEEP_SOURCE_DIR
#define GDSWEEP_PLOT_SCRIPT_DEFAULT GDSWEEP_SOURCE_DIR "/analysis/plots/gdsweep_plot.py"
#else
#define GDSWEEP_PLOT_SCRIPT_DEFAULT ""
#endif
#endif

namespace gds::cli {

namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// The script beside an installed binary (BIN/../share/gdsweep/plots, `cmake --install`), else the
// source tree the binary was built from.
std::string default_script() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "gdsweep" / "plots" / "gdsweep_plot.py";
    if (std::filesystem::is_regular_file(installed, ec)) return installed.string();
  }
  return GDSWEEP_PLOT_SCRIPT_DEFAULT;
}

}  // namespace

std::string python_interpreter(const std::string& needs) {
  const std::string python = env_or("GDSWEEP_PYTHON", "/usr/bin/python3");
  if (::access(python.c_str(), X_OK) == 0) return python;
  std::cerr << "gdsweep: error: Python interpreter " << python << " not found; set GDSWEEP_PYTHON to a python3 with " << needs << "\n";
  return {};
}

std::vector<char*> exec_argv(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

// Runs the plot script with `args` as its argument vector (fork + execv: no shell ever sees a
// folder name or any other user text) and returns its exit code.
int run_plot(const std::vector<std::string>& args) {
  const std::string script = env_or("GDSWEEP_PLOT_SCRIPT", default_script());
  if (script.empty() || !std::filesystem::is_regular_file(script)) {
    std::cerr << "gdsweep: error: plotting script not found (\"" << script
              << "\"); set GDSWEEP_PLOT_SCRIPT to the path of analysis/plots/gdsweep_plot.py\n";
    return kExitBadInput;
  }
  const std::string python = python_interpreter("matplotlib, h5py and numpy");
  if (python.empty()) return kExitBadInput;
  std::vector<std::string> argv_s{python, script};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv = exec_argv(argv_s);
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid < 0) {
    std::cerr << "gdsweep: error: cannot start " << python << ": " << std::strerror(errno) << "\n";
    return kExitIoError;
  }
  if (pid == 0) {
    ::signal(SIGPIPE, SIG_DFL);  // gdsweep ignores SIGPIPE (main.cpp); the script gets the default back
    ::execv(python.c_str(), argv.data());
    std::cerr << "gdsweep: error: cannot run " << python << ": " << std::strerror(errno) << "\n";
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return kExitIoError;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return kExitFailure;
}

std::shared_ptr<std::vector<std::string>> add_pass_through_command(CLI::App& app, const std::string& name, const std::string& help) {
  auto args = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(name, help);
  cmd->prefix_command();
  cmd->set_help_flag();
  cmd->allow_extras();
  cmd->final_callback([cmd, args] { *args = cmd->remaining(); });
  return args;
}

Action add_plot_command(CLI::App& app) {
  auto args = add_pass_through_command(
      app, "plot",
      "Figures as PNG and PDF: plot KIND INPUT... [-o OUT], KIND = trajectory, phase, poincare, spectrum, response, maps, twins, hysteresis; "
      "movie (GIF or MP4 of the grain frames) "
      "(gdsweep plot --help for the script's help)");
  return [args] { return run_plot(*args); };
}

}  // namespace gds::cli
