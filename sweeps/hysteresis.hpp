#pragma once
// The hysteresis report of a continuation sweep (`gdsweep hysteresis DIR`, also written by
// `gdsweep maps`): for every combination of the other axes (replicate seeds pooled), the up and
// down branches of eta, m/m_p and A_G/g along the continuation axis, the bistable interval where
// they differ beyond the seed scatter, and the jumps (analysis/hysteresis.hpp).
#include <iosfwd>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "analysis/hysteresis.hpp"
#include "sweeps/store.hpp"

namespace gds::sweep {

inline constexpr const char* kHysteresisMetrics[] = {"eta", "mass_ratio", "A_G_over_g"};

struct BranchPair {
  std::string name;  // geometry, then ",key=value" for the other axes held fixed (seeds pooled)
  analysis::HysteresisResult result;
  // Axis values where a branch's run is its path's first point: an independent start from the
  // settled packing, not a continued state, so it is left out of the comparison there.
  std::set<double> up_starts, down_starts;
  // Fewest runs (replicate seeds) the plan has at any point of either branch (its start
  // included); result.min_replicates counts the results actually compared (0: none was).
  std::size_t min_seeds = 0;
};

// `p`: the sweep folder the manifest and rows are of (named in the error). Throws InputError
// when the sweep has no continuation paths.
std::vector<BranchPair> hysteresis_report(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows, double k);
void print_hysteresis(std::ostream& out, const Manifest& m, const std::vector<BranchPair>& pairs, double k);
// DIR/maps/hysteresis.csv: one line per pair and point. Returns the file written.
std::string write_hysteresis_csv(const std::string& maps_dir, const Manifest& m, const std::vector<BranchPair>& pairs);

}  // namespace gds::sweep
