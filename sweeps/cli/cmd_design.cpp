// `gdsweep design PLAN.toml -o DIR [--threads N] [--no-plot] [--progress P]`: the design search
// (sweeps/README.md "Design search"). The search is the Python package's gdsweep.design (Optuna's
// TPE, Debian python3-optuna), which runs each batch of designs as an ordinary `gdsweep sweep` of
// this binary; this command execs `python3 -m gdsweep.design ARGS...` with an argument vector (no
// shell ever sees a plan or folder name), so its exit code, signals and output are the search's.
//
// The interpreter: $GDSWEEP_PYTHON if set, else /usr/bin/python3 (Debian's, with optuna, h5py,
// xarray). The package: the installed copy (BIN/../lib/python3.X/dist-packages, `cmake --install`),
// else the build tree's copy (BUILD/python, analysis/CMakeLists.txt), else the source tree's
// analysis/python; put before any PYTHONPATH already set. GDSWEEP_BINARY is set to this binary
// (unless set), so that the search's sweeps run with the build that was asked.
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/common/exit_codes.hpp"
#include "sweeps/cli/commands.hpp"

#ifndef GDSWEEP_BUILD_PYTHON_DIR
#define GDSWEEP_BUILD_PYTHON_DIR ""
#endif
#ifndef GDSWEEP_PYTHON_INSTALL_DIR
#define GDSWEEP_PYTHON_INSTALL_DIR ""
#endif
#ifndef GDSWEEP_SOURCE_DIR
#define GDSWEEP_SOURCE_DIR ""
#endif

namespace gds::cli {

namespace {

namespace fs = std::filesystem;

bool has_module(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::is_regular_file(dir / "gdsweep" / "design.py", ec);
}

// The folder that holds the gdsweep package this binary belongs with ("" if none is found).
std::string package_dir(const fs::path& exe) {
  std::vector<fs::path> candidates;
  const fs::path install = GDSWEEP_PYTHON_INSTALL_DIR;
  if (!exe.empty() && !install.empty())
    candidates.push_back(install.is_absolute() ? install : exe.parent_path().parent_path() / install);
  candidates.emplace_back(GDSWEEP_BUILD_PYTHON_DIR);
  if (std::string(GDSWEEP_SOURCE_DIR).size()) candidates.push_back(fs::path(GDSWEEP_SOURCE_DIR) / "analysis" / "python");
  for (const auto& c : candidates)
    if (has_module(c)) return c.lexically_normal().string();
  return {};
}

}  // namespace

Action add_design_command(CLI::App& app) {
  auto args = add_pass_through_command(
      app, "design",
      "Design search: design PLAN.toml -o DIR [--threads N] [--no-plot]: the plan's [design] names free scene keys, "
      "a band, an objective, constraints and a budget; Optuna's TPE proposes designs, each run as sweep points in DIR/sweep "
      "(gdsweep design --help for the search's help)");
  return [args] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    const std::string pkg = package_dir(ec ? fs::path() : exe);
    if (pkg.empty()) {
      std::cerr << "gdsweep: error: the gdsweep Python package (gdsweep/design.py) was not found beside this binary, "
                   "in its build tree or its source tree; install it (cmake --install, or pip install analysis/python)\n";
      return kExitBadInput;
    }
    const std::string python = python_interpreter("optuna, h5py and xarray");
    if (python.empty()) return kExitBadInput;
    const char* old = std::getenv("PYTHONPATH");
    const std::string path = old && *old ? pkg + ":" + old : pkg;
    ::setenv("PYTHONPATH", path.c_str(), 1);
    if (!ec) ::setenv("GDSWEEP_BINARY", exe.c_str(), 0);
    std::vector<std::string> argv_s{python, "-m", "gdsweep.design"};
    argv_s.insert(argv_s.end(), args->begin(), args->end());
    std::vector<char*> argv = exec_argv(argv_s);
    std::cout.flush();
    ::signal(SIGPIPE, SIG_DFL);  // gdsweep ignores SIGPIPE (main.cpp); the search gets the default back
    ::execv(python.c_str(), argv.data());
    std::cerr << "gdsweep: error: cannot run " << python << ": " << std::strerror(errno) << "\n";
    return kExitFailure;
  };
}

}  // namespace gds::cli
