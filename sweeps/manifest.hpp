#pragma once
// The manifest of a sweep folder (DIR/sweep.toml) as the summary table and the maps see it:
// every planned run with its coordinates. Read and written by sweeps/store; the maps
// (sweeps/maps) build on it without the store.
#include <string>
#include <vector>

namespace gds::sweep {

// What the summary table knows about a planned run before it has run.
struct ManifestRun {
  std::string id, geometry;
  double cost = 0;
  bool valid = true;
  std::string invalid_reason;
  std::vector<double> numbers;     // one per Manifest::numeric_columns
  std::vector<std::string> texts;  // one per Manifest::text_columns
};

struct Manifest {
  std::string name;
  std::string base_hash;                     // hex64 of the resolved base scene
  std::vector<std::string> axes;             // plan axis keys, in file order
  std::string continuation_axis;             // [continuation] axis ("": none)
  // [refine]: the refined axes (none: not refined), the highest level planned, the finest level,
  // and whether no level will be added (the refinement is done once its runs are)
  std::vector<std::string> refine_axes;
  int refine_level = 0, refine_levels = 0;
  bool refine_final = false;
  std::vector<std::string> numeric_columns;  // U, U_r, f, seed, then numeric axis keys
  std::vector<std::string> numeric_units;
  std::vector<std::string> text_columns;     // geometry, then text axis keys
  std::vector<ManifestRun> runs;             // plan order
  int column(const std::string& col) const;  // index in numeric_columns, -1 if absent
};

}  // namespace gds::sweep
