#pragma once
// Maps over (U, f), per geometry: eta, m/m_p and A_G/g on the grid of the distinct U and f values
// of the sweep. Replicate seeds are averaged (the count is kept); any other axis makes one map
// per value combination ("slice"). Written into the store under /maps with U and f attached as
// HDF5 dimension scales, and as CSV files in DIR/maps/.
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "engine/output/h5.hpp"
#include "sweeps/manifest.hpp"
#include "sweeps/run_columns.hpp"

namespace gds::sweep {

// Codes of the verdict map: the code, its CF flag meaning (one word) and its words in the map's
// `legend` attribute ("0 periodic (period 1), 1 periodic (period k > 1), ...").
// A cell whose replicate seeds reach different verdicts (a multistable damper, or one on the edge
// of chaos) is "mixed"; chaotic_runs / analysed_runs say how many of its seeds were chaotic.
struct VerdictCode {
  double code;
  const char* flag;
  const char* legend;
};
inline constexpr VerdictCode kVerdictCodes[] = {
    {0, "periodic_1", "periodic (period 1)"}, {1, "periodic_k", "periodic (period k > 1)"},
    {2, "quasi_periodic", "quasi_periodic"},  {3, "chaotic", "chaotic"},
    {4, "undetermined", "undetermined"},      {5, "mixed", "mixed (the seeds disagree)"},
};
inline constexpr double kVerdictMixed = 5;
// Codes 0-2 (periodic 1, periodic k, quasi-periodic): the damper settles, not chaotic.
inline bool verdict_not_chaotic(double code) { return code >= 0 && code <= 2; }
double verdict_code(const std::string& verdict, double period);

// The verdict of a cell's replicate seeds (the maps' cells, and the corners of a refined plan's
// cells, sweeps/refine.cpp): the seeds' common verdict code, or mixed when they disagree; the k of
// their common periodic verdict (NaN otherwise); how many have a verdict and how many are chaotic.
// Runs without a verdict (failed, or not analysed) are not counted.
struct SeedVerdict {
  double code = NAN, period = NAN;
  std::int64_t analysed = 0, chaotic = 0;
  void add(const RunRow& row);
};
std::string verdict_legend();  // the `legend` attribute

struct Map {
  std::string name;      // geometry, then ",key=value" for every other axis held fixed
  std::string geometry;
  std::vector<std::pair<std::string, std::string>> fixed;  // the other axes' values
  std::vector<double> U, U_r, f;  // m, 1, Hz (sorted, distinct)
  // Matrices are row-major [iU][if].
  // One per mapped run column (RunColumn::map), in table order: the mean over replicate seeds
  // (NaN where no successful run) and, for map_std, their standard deviation (0 for one seed).
  struct Quantity {
    std::size_t column;  // index into kRunColumns
    std::vector<double> mean, std;
  };
  std::vector<Quantity> quantities;
  std::vector<std::int64_t> runs, failed;       // runs in the cell, of which failed
  // chaos verdict code (kVerdictCodes): the replicates' common verdict, or mixed; NaN: not analysed
  std::vector<double> verdict;
  // k of the replicates' common periodic verdict (the label of a period-k cell); NaN where they
  // are not all periodic with one k
  std::vector<double> period;
  std::vector<std::int64_t> analysed, chaotic;  // replicates with a verdict, of which chaotic
  // A refined sweep's map (cells not run, sweeps/refine.hpp): the verdict regions, every cell not
  // run taking the verdict of the nearest cell run (distance in units of each axis's range; inside
  // a cell that was not bisected all corners agree). Empty for a map whose every cell was run.
  std::vector<double> regions;
  std::vector<std::int64_t> below_validated;    // runs shorter or coarser than the study validated
  std::string warning;                          // non-empty when any run of the map is (their note)
  double at(const std::vector<double>& m, std::size_t iU, std::size_t iF) const { return m[iU * f.size() + iF]; }
  // The mean matrix of a mapped column by name (throws std::out_of_range for another name).
  const std::vector<double>& mean(std::string_view column) const;
};

std::vector<Map> build_maps(const Manifest& m, const std::map<std::string, RunRow>& rows);

// Where the answer stands on one map (issue 34): the fraction of the mapped (U/r, f) region that
// each verdict holds, every cell weighted by its extent (half the gap to each neighbour along
// each axis, the ends reaching to the outermost points; an axis with one value counts 1), and the
// loss factor where the damper is not chaotic (cells periodic or quasi-periodic: undetermined and
// mixed cells are not counted as either).
struct AnswerSummary {
  std::vector<double> fraction;  // [kVerdictCodes] area fraction of each verdict code
  double not_analysed = 0;       // area fraction of the cells without a verdict (NaN code)
  std::size_t not_chaotic_cells = 0;
  double eta_max = NAN, eta_max_U_r = NAN, eta_max_f = NAN;  // the largest seed-mean eta there, and its cell
  double eta_mean = NAN;         // the area-weighted mean eta over those cells
};
AnswerSummary where_the_answer_stands(const Map& map);
std::string answer_line(const Map& map, const AnswerSummary& a);  // one line for `gdsweep maps`

// Writes /maps/<name>/{U, U_r, f, the mapped columns (eta, eta_std, ...), runs, ...} into `parent` (a group of
// the store being built). U and f are dimension scales attached to every 2-D map (U also to U_r,
// the maps' auxiliary coordinate: their CF `coordinates`); chaos_verdict has CF flags beside its legend.
// What a reader draws (analysis/plots): every floating-point 2-D map without flags that no other
// map names in its CF `ancillary_variables` is a mapped column's mean; the mean names its seeds'
// standard deviation there, the verdict its period and seed counts.
void write_maps(const h5::Group& parent, const std::vector<Map>& maps);

// DIR/maps/<name>.csv, one line per (U, f) cell. Returns the files written.
std::vector<std::string> write_maps_csv(const std::string& maps_dir, const std::vector<Map>& maps);

// Reads back /maps/<name>/<dataset> names of a store (for tests and `gdsweep status`).
std::vector<std::string> map_names(const std::string& store_path);

}  // namespace gds::sweep
