#include "analysis/hysteresis.hpp"

#include <algorithm>
#include <cmath>

namespace gds::analysis {

namespace {

void mean_std(const std::vector<double>& v, double& mean, double& sd) {
  if (v.empty()) { mean = sd = NAN; return; }
  double s = 0;
  for (double x : v) s += x;
  mean = s / static_cast<double>(v.size());
  double q = 0;
  for (double x : v) q += (x - mean) * (x - mean);
  sd = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1)) : 0.0;
}

// The jump of one branch between two neighbouring points (each metric: after - before).
Jump jump(const std::vector<std::vector<double>>& mean, const std::vector<double>& x, std::size_t before, std::size_t after) {
  Jump j;
  j.found = true;
  j.from = x[before];
  j.to = x[after];
  for (const auto& m : mean) j.size.push_back(m[after] - m[before]);
  return j;
}

}  // namespace

HysteresisResult find_hysteresis(const std::vector<double>& x, const BranchSamples& up, const BranchSamples& down, const HysteresisSettings& st) {
  HysteresisResult r;
  r.x = x;
  const std::size_t nm = up.values.size(), np = x.size();
  r.up_mean.assign(nm, std::vector<double>(np, NAN));
  r.down_mean = r.up_std = r.down_std = r.up_mean;
  r.separation.assign(nm, std::vector<double>(np, 0.0));
  r.bistable.assign(np, false);
  r.min_replicates = np ? static_cast<std::size_t>(-1) : 0;
  for (std::size_t m = 0; m < nm; ++m)
    for (std::size_t i = 0; i < np; ++i) {
      const auto &a = up.values[m][i], &b = down.values[m][i];
      mean_std(a, r.up_mean[m][i], r.up_std[m][i]);
      mean_std(b, r.down_mean[m][i], r.down_std[m][i]);
      if (a.empty() || b.empty()) continue;  // not compared (no result, or a path's start left out)
      r.min_replicates = std::min({r.min_replicates, a.size(), b.size()});
      const double s = std::sqrt(0.5 * (r.up_std[m][i] * r.up_std[m][i] + r.down_std[m][i] * r.down_std[m][i]));
      const double allowance = st.k * s + (m < st.floor.size() ? st.floor[m] : 0.0);
      const double d = std::abs(r.up_mean[m][i] - r.down_mean[m][i]);
      // no allowance at all (one replicate, no floor): nothing can be told from the scatter
      r.separation[m][i] = allowance > 0 ? d / allowance : 0.0;
      r.max_separation = std::max(r.max_separation, r.separation[m][i]);
      if (r.separation[m][i] > 1) r.bistable[i] = true;
    }
  if (r.min_replicates == static_cast<std::size_t>(-1)) r.min_replicates = 0;  // no point compared
  for (std::size_t i = 0; i < np;) {
    if (!r.bistable[i]) { ++i; continue; }
    Interval iv;
    iv.first = i;
    while (i + 1 < np && r.bistable[i + 1]) ++i;
    iv.last = i;
    iv.lo = x[iv.first];
    iv.hi = x[iv.last];
    // the up branch leaves the interval at its top, the down branch at its bottom
    if (iv.last + 1 < np) iv.up_jump = jump(r.up_mean, x, iv.last, iv.last + 1);
    if (iv.first > 0) iv.down_jump = jump(r.down_mean, x, iv.first, iv.first - 1);
    r.intervals.push_back(iv);
    ++i;
  }
  return r;
}

}  // namespace gds::analysis
