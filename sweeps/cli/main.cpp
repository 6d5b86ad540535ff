// gdsweep: granular-damper DEM runs and design-space sweeps.
#include <CLI/CLI.hpp>
#include <csignal>
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"
#include "gdsweep/version.hpp"
#include "sweeps/cli/commands.hpp"

namespace {

// The one error path of every subcommand (engine/common/exit_codes.hpp): each handles what it expects
// and returns its code; whatever escapes it still gets a message and a catalogued code.
int run_action(const gds::cli::Action& action) {
  try {
    return action();
  } catch (const gds::InputError& e) {
    return gds::cli::report_input_error(e);
  } catch (const std::exception& e) {
    std::cerr << "gdsweep: error: " << e.what() << "\n";
    return gds::kExitFailure;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // A closed pipe (`gdsweep sweep ... | head -1`) must not kill a sweep the way SIGKILL would:
  // with SIGPIPE ignored, a write to it fails (EPIPE) and the work goes on to its end.
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{"gdsweep: simulate granular dampers (DEM coupled to a driven spring-mass) and sweep their design space"};
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("gdsweep ") + gds::build::kVersion + " (" + gds::build::kGitCommit + ", " +
                                        gds::build::kCompiler + ", " + gds::build::kBuildType + ")");
  std::vector<gds::cli::Action> actions;
  actions.push_back(gds::cli::add_run_command(app));
  actions.push_back(gds::cli::add_scene_command(app));
  actions.push_back(gds::cli::add_sweep_command(app));
  actions.push_back(gds::cli::add_status_command(app));
  actions.push_back(gds::cli::add_maps_command(app));
  actions.push_back(gds::cli::add_hysteresis_command(app));
  actions.push_back(gds::cli::add_analyse_command(app));
  actions.push_back(gds::cli::add_plot_command(app));
  actions.push_back(gds::cli::add_design_command(app));
  // A first word that is no subcommand (`gdsweep swep`): say so, with the nearest one, rather than
  // CLI11's "arguments were not expected".
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const auto* sub : app.get_subcommands({})) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      const std::string near = gds::nearest_name(argv[1], names, 3);
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
      std::cerr << "gdsweep: error: command = \"" << argv[1] << "\": is not a gdsweep command"
                << (near.empty() ? "" : "; did you mean `gdsweep " + near + "`?") << " (commands: " << all << "; gdsweep --help)\n";
      return gds::kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? gds::kExitOk : gds::kExitBadInput;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return gds::kExitOk;
  }
  const auto subs = app.get_subcommands();
  const auto all = app.get_subcommands({});
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all[i] == subs.front()) return run_action(actions[i]);
  return gds::kExitOk;
}
