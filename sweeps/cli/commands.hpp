#pragma once
// Subcommands of the gdsweep executable: each registers its options on the CLI11 app and
// returns a callback that runs it and gives the exit code.
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gds::cli {

using Action = std::function<int()>;

Action add_run_command(CLI::App& app);
Action add_scene_command(CLI::App& app);
Action add_sweep_command(CLI::App& app);   // gdsweep sweep PLAN -o DIR
Action add_status_command(CLI::App& app);  // gdsweep status DIR
Action add_maps_command(CLI::App& app);    // gdsweep maps DIR
Action add_analyse_command(CLI::App& app);  // cmd_analyse.cpp
Action add_plot_command(CLI::App& app);     // cmd_plot.cpp
Action add_hysteresis_command(CLI::App& app);  // cmd_sweep.cpp
Action add_design_command(CLI::App& app);   // cmd_design.cpp: gdsweep design PLAN -o DIR (gdsweep.design)

// Shared helpers.
// "key=value" overrides of scene keys (value in TOML syntax: 0.5, "funnel", true).
struct Overrides { std::vector<std::string> items; };
void add_override_option(CLI::App& cmd, Overrides& o);
// Prints an InputError as the user sees it (stderr) and returns exit code 2.
int report_input_error(const std::exception& e);
// An option check: a number >= lo (a whole number if `integer`), else "VALUE: rule".
CLI::Validator number_at_least(double lo, bool integer, const std::string& rule);
// `gdsweep plot ARGS...`: runs the plot script with this argument vector (never through a shell)
// and returns its exit code (cmd_plot.cpp).
int run_plot(const std::vector<std::string>& args);
// The Python interpreter a subcommand's program runs under: GDSWEEP_PYTHON, else /usr/bin/python3;
// empty, after saying why on stderr, when it cannot be run (`needs`: the modules it must have).
std::string python_interpreter(const std::string& needs);
// The argument vector execv takes, over `args` (which must outlive it), null-terminated.
std::vector<char*> exec_argv(std::vector<std::string>& args);
// A subcommand whose every argument after its name, -h/--help included, belongs to a Python
// program it runs (plot, design): the arguments it will be handed (cmd_plot.cpp).
std::shared_ptr<std::vector<std::string>> add_pass_through_command(CLI::App& app, const std::string& name, const std::string& help);

}  // namespace gds::cli
