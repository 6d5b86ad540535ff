// `gdsweep analyse RUN.h5 [RUN.h5 ...]`: the per-run analysis (analysis/run_analysis.hpp) -
// chaos verdict of the primary-mass response, spectra, fundamentals recomputed from the stored
// signals - written into each run file as /analysis and printed with its numbers.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "analysis/run_analysis.hpp"
#include "engine/output/atomic_file.hpp"
#include "engine/common/input_error.hpp"
#include "engine/common/number_text.hpp"
#include "sweeps/cli/commands.hpp"

namespace gds::cli {

namespace {

struct AnalyseArgs {
  std::vector<std::string> files;
  std::size_t min_periods = 0, min_periods_periodic = 0;
  bool quiet = false;
};

void print(const std::string& path, const analysis::RunAnalysis& a) {
  namespace an = analysis;
  const an::ChaosVerdict& v = a.verdict;
  std::cout << path << ": " << an::to_string(v.regime);
  if (v.regime == an::Regime::periodic) std::cout << " (period " << v.period << ")";
  if (v.regime == an::Regime::quasi_periodic && v.period > 0) std::cout << " (" << v.period << " loop(s))";
  if (v.reason != an::VerdictReason::none) std::cout << " [" << an::to_string(v.reason) << "]";
  std::cout << ", " << v.periods << " stroboscopic points, run status " << a.status << "\n";
  const auto& p = v.poincare;
  std::cout << "  Poincare section: " << an::to_string(p.kind);
  if (p.dispersion.size() > 1) {
    std::cout << ", dispersion";
    for (std::size_t k = 1; k < p.dispersion.size() && k <= 4; ++k) std::cout << " D" << k << "=" << printf_text("%.3g", p.dispersion[k]);
  }
  std::cout << " (normalised by " << a.scale_source << ": sd z " << printf_text("%.3g", a.scale_z * 1e3) << " mm, sd z' "
            << printf_text("%.3g", a.scale_zdot * 1e3) << " mm/s)\n";
  if (v.zero_one || v.lyapunov || v.determinism) {
    std::cout << " ";
    if (v.zero_one) std::cout << " 0-1 test K=" << printf_text("%.3f", v.zero_one->K);
    if (v.lyapunov) std::cout << "  Lyapunov " << printf_text("%.3f", v.lyapunov->exponent) << "/period";
    if (v.determinism)
      std::cout << "  determinism E=" << printf_text("%.3f", v.determinism->error) << " vs surrogates "
                << printf_text("%.3f", v.determinism->surrogate_error);
    std::cout << "\n";
  }
  for (const auto& s : a.spectra)
    std::cout << "  spectrum " << s.signal << ": harmonic " << printf_text("%.1f", 100 * s.split.harmonic_fraction) << " %, subharmonic "
              << printf_text("%.1f", 100 * s.split.subharmonic_fraction) << " %, broadband " << printf_text("%.1f", 100 * s.split.broadband_fraction)
              << " % (" << printf_text("%.0f", s.periods) << " periods)\n";
  if (a.fundamentals) {
    const auto& f = *a.fundamentals;
    std::cout << "  fundamentals from stored signals (" << printf_text("%.1f", f.samples_per_period) << " samples/period, "
              << f.loss.force.periods << " periods): eta " << printf_text("%.4g", f.loss.eta) << ", m/m_p " << printf_text("%.4g", f.mass_ratio)
              << ", A_G/g " << printf_text("%.4g", f.loss.scaled_acceleration) << "\n";
    if (f.have_on_the_fly)
      std::cout << "  fundamentals on the fly (every step):                  eta " << printf_text("%.4g", f.eta_on_the_fly) << ", m/m_p "
                << printf_text("%.4g", f.mass_ratio_on_the_fly) << ", A_G/g " << printf_text("%.4g", f.A_G_over_g_on_the_fly) << "\n";
  }
  for (const auto& n : a.notes) std::cout << "  note: " << n << "\n";
}

int analyse_command(const AnalyseArgs& args) {
  analysis::RunAnalysisOptions opt;
  if (args.min_periods) opt.verdict.min_periods = args.min_periods;
  if (args.min_periods_periodic) opt.verdict.min_periods_periodic = args.min_periods_periodic;
  int rc = 0;
  for (const auto& path : args.files) {
    if (!std::filesystem::exists(path)) {
      std::cerr << "gdsweep: error: " << path << ": no such file\n";
      rc = kExitBadInput;
      continue;
    }
    try {
      const analysis::RunAnalysis a = analysis::analyse_run_file(path, opt);
      if (args.quiet)
        std::cout << path << ": " << a.verdict.summary << "\n";
      else
        print(path, a);
    } catch (const IoError& e) {  // the analysis could not be written back: the file is as it was
      std::cerr << "gdsweep: error: " << e.what() << " (the run file is unchanged)\n";
      rc = kExitIoError;
    } catch (const std::exception& e) {
      std::cerr << "gdsweep: error: " << path << ": " << e.what() << "\n";
      rc = kExitBadInput;
    }
  }
  return rc;
}

}  // namespace

Action add_analyse_command(CLI::App& app) {
  auto args = std::make_shared<AnalyseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyse", "Chaos verdict, spectra and recomputed fundamentals of run files; writes /analysis into each");
  cmd->alias("analyze");
  cmd->add_option("runs", args->files, "Run files (HDF5, from gdsweep run or a sweep's runs/ folder)")->required();
  cmd->add_option("--min-periods", args->min_periods,
                  "Stroboscopic points needed for a chaotic or quasi-periodic verdict (default 100: issue 12; fewer give undetermined, too_few_periods)")
      ->check(number_at_least(1, true, "must be a whole number >= 1"));
  cmd->add_option("--min-periods-periodic", args->min_periods_periodic, "Points needed for a periodic verdict (default 32)")
      ->check(number_at_least(1, true, "must be a whole number >= 1"));
  cmd->add_flag("-q,--quiet", args->quiet, "One summary line per run");
  return [args] { return analyse_command(*args); };
}

}  // namespace gds::cli
