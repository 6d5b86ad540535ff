#pragma once
// Hysteresis of a response swept up and down a parameter: where the two branches differ beyond
// the scatter of independent replicates (the bistable interval), where each branch jumps back
// onto the other, and by how much. Knows nothing about DEM: the sweep's report
// (sweeps/hysteresis.hpp) and the Duffing validation test both call it.
#include <string>
#include <vector>

namespace gds::analysis {

struct BranchSamples {
  // [metric][point]: the replicates' values at that point (NaN-free; may be empty: no result)
  std::vector<std::vector<std::vector<double>>> values;
};

struct HysteresisSettings {
  double k = 3.0;                 // branches differ when |mean_up - mean_down| > k s + floor
  std::vector<double> floor;      // per metric, an absolute allowance (0: none); deterministic systems need one
};

struct Jump {
  bool found = false;       // false: the branch does not rejoin inside the swept range
  double from = 0, to = 0;  // parameter values of the last point before and the first after the jump
  std::vector<double> size; // per metric: value after - value before, on that branch
};

struct Interval {
  double lo = 0, hi = 0;  // parameter values of its first and last bistable point
  std::size_t first = 0, last = 0;
  Jump up_jump;    // the up branch at the interval's upper end (from = hi)
  Jump down_jump;  // the down branch at the interval's lower end (from = lo)
};

struct HysteresisResult {
  std::vector<double> x;                                 // parameter values (ascending)
  std::vector<std::vector<double>> up_mean, down_mean;   // [metric][point], NaN where no result
  std::vector<std::vector<double>> up_std, down_std;     // seed standard deviations (0 for one seed)
  std::vector<std::vector<double>> separation;           // |mean difference| / (k s + floor), [metric][point]
  std::vector<bool> bistable;                            // per point: some metric's separation > 1
  std::vector<Interval> intervals;                       // contiguous runs of bistable points
  std::size_t min_replicates = 0;                        // fewest replicates at any point of either branch
  double max_separation = 0;                             // the evidence when there is no interval
};

// `x` ascending; `up` and `down` hold the same metrics and points. The seed scatter s at a point
// is the pooled standard deviation of the two branches' replicates, sqrt((s_up^2 + s_down^2)/2).
HysteresisResult find_hysteresis(const std::vector<double>& x, const BranchSamples& up, const BranchSamples& down, const HysteresisSettings& st);

}  // namespace gds::analysis
