#include "sweeps/hysteresis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <set>
#include <sstream>
#include <utility>

#include "engine/output/atomic_file.hpp"
#include "engine/common/input_error.hpp"

namespace gds::sweep {

namespace {

constexpr std::size_t kMetrics = std::size(kHysteresisMetrics);
const char* const kShown[] = {"eta", "m/m_p", "A_G/g"};

std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// Columns that do not tell two pairs apart: the path bookkeeping, the seed, the path axis itself
// (and its twin in the other unit).
bool pooled_column(const std::string& col, const std::string& axis) {
  static const std::set<std::string> skip = {"path", "branch", "predecessor", "path_order", "seed"};
  if (skip.count(col) || col == axis) return true;
  return (axis == "U" || axis == "U_r") && (col == "U" || col == "U_r");
}

}  // namespace

std::vector<BranchPair> hysteresis_report(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows, double k) {
  const int ax = m.column(m.continuation_axis);
  const int br = [&] {
    for (std::size_t c = 0; c < m.text_columns.size(); ++c)
      if (m.text_columns[c] == "branch") return static_cast<int>(c);
    return -1;
  }();
  if (m.continuation_axis.empty() || ax < 0 || br < 0)
    throw InputError("DIR", "\"" + p.dir + "\"", "holds no continuation paths (a plan with [continuation] axis = ... makes them)");
  struct Acc {
    std::set<double> x;
    std::vector<std::pair<std::string, const ManifestRun*>> runs;  // branch, run
  };
  std::vector<std::string> order;
  std::map<std::string, Acc> acc;
  for (const auto& r : m.runs) {
    const std::string& branch = r.texts[static_cast<std::size_t>(br)];
    if (branch.empty()) continue;  // an explicit point, not on a path
    std::string name = r.geometry;
    for (std::size_t c = 1; c < m.text_columns.size(); ++c)
      if (!pooled_column(m.text_columns[c], m.continuation_axis)) name += "," + m.text_columns[c] + "=" + r.texts[c];
    for (std::size_t c = 0; c < m.numeric_columns.size(); ++c)
      if (!pooled_column(m.numeric_columns[c], m.continuation_axis)) name += "," + m.numeric_columns[c] + "=" + g4(r.numbers[c]);
    if (!acc.count(name)) order.push_back(name);
    auto& a = acc[name];
    a.x.insert(r.numbers[static_cast<std::size_t>(ax)]);
    a.runs.emplace_back(branch, &r);
  }
  const int po = m.column("path_order");
  std::vector<BranchPair> out;
  for (const auto& name : order) {
    const auto& a = acc[name];
    const std::vector<double> x(a.x.begin(), a.x.end());
    analysis::BranchSamples up, down;
    up.values.assign(kMetrics, std::vector<std::vector<double>>(x.size()));
    down.values = up.values;
    BranchPair pair{name, {}, {}, {}, 0};
    std::map<std::pair<std::string, double>, std::size_t> seeds;  // (branch, value): the plan's runs there
    for (const auto& [branch, r] : a.runs) {
      const double xv = r->numbers[static_cast<std::size_t>(ax)];
      ++seeds[{branch, xv}];
      if (po >= 0 && r->numbers[static_cast<std::size_t>(po)] == 0) {
        (branch == "up" ? pair.up_starts : pair.down_starts).insert(xv);
        continue;
      }
      const auto it = rows.find(r->id);
      if (it == rows.end() || it->second.failed()) continue;
      const auto i = static_cast<std::size_t>(std::lower_bound(x.begin(), x.end(), xv) - x.begin());
      for (std::size_t q = 0; q < kMetrics; ++q) {
        const double v = it->second.num(kHysteresisMetrics[q]);
        if (std::isfinite(v)) (branch == "up" ? up : down).values[q][i].push_back(v);
      }
    }
    for (const auto& e : seeds) pair.min_seeds = pair.min_seeds ? std::min(pair.min_seeds, e.second) : e.second;
    analysis::HysteresisSettings st;
    st.k = k;
    pair.result = analysis::find_hysteresis(x, up, down, st);
    out.push_back(std::move(pair));
  }
  return out;
}

void print_hysteresis(std::ostream& out, const Manifest& m, const std::vector<BranchPair>& pairs, double k) {
  const std::string& a = m.continuation_axis;
  out << "hysteresis along " << a << ": up and down branches differ where |mean up - mean down| > " << g4(k)
      << " s (s: the replicate seeds' pooled standard deviation) in eta, m/m_p or A_G/g\n"
      << "(a difference is also what a continued point shows while it still lags behind a changed response: an\n"
      << " interval is bistable when it stays with a longer [continuation] transient_periods; paths' first points\n"
      << " are independent starts and are not compared)\n";
  auto sizes = [](const analysis::Jump& j) {
    std::string t;
    for (std::size_t q = 0; q < j.size.size(); ++q) t += (q ? ", " : "") + std::string(kShown[q]) + " " + (j.size[q] >= 0 ? "+" : "") + g4(j.size[q]);
    return t;
  };
  for (const auto& p : pairs) {
    const auto& r = p.result;
    // r.min_replicates: the fewest results compared at a point (0: no point had results on both branches)
    out << p.name << " (" << r.x.size() << (r.x.size() == 1 ? " point" : " points") << ", at least " << p.min_seeds
        << " seed(s) per point and branch):\n";
    if (r.min_replicates == 0)
      out << "  note: no point has continued results on both branches (a path's first point is an independent start), so none is compared\n";
    else if (r.min_replicates < p.min_seeds)
      out << "  note: as few as " << r.min_replicates << " result(s) per branch at a compared point (failed or not stored runs)\n";
    if (r.min_replicates == 1) out << "  note: fewer than 2 seeds somewhere: no scatter there, so no difference can be told from it\n";
    auto values = [](const std::set<double>& v) {
      std::string t;
      for (const double x : v) t += (t.empty() ? "" : ", ") + g4(x);
      return t;
    };
    if (!p.up_starts.empty() || !p.down_starts.empty()) {
      out << "  not compared (a path's independent start): " << a << " = ";
      if (!p.up_starts.empty()) out << values(p.up_starts) << " (up)" << (p.down_starts.empty() ? "" : ", ");
      if (!p.down_starts.empty()) out << values(p.down_starts) << " (down)";
      out << "\n";
    }
    if (r.min_replicates == 0) {
      out << "  bistable interval: none (no point compared)\n";
      continue;
    }
    if (r.intervals.empty()) {
      std::size_t at = 0, metric = 0;
      for (std::size_t q = 0; q < r.separation.size(); ++q)
        for (std::size_t i = 0; i < r.x.size(); ++i)
          if (r.separation[q][i] > r.separation[metric][at]) { metric = q; at = i; }
      out << "  bistable interval: none; the largest difference is " << g4(r.max_separation) << " of the allowance";
      if (!r.x.empty()) out << " (" << kShown[metric] << " at " << a << " = " << g4(r.x[at]) << ")";
      out << "\n";
      continue;
    }
    for (const auto& iv : r.intervals) {
      out << "  bistable: " << a << " = " << g4(iv.lo) << " to " << g4(iv.hi) << " (" << iv.last - iv.first + 1 << " point(s))\n";
      if (iv.up_jump.found) out << "    up branch jumps between " << g4(iv.up_jump.from) << " and " << g4(iv.up_jump.to) << ": " << sizes(iv.up_jump) << "\n";
      else out << "    up branch: still apart at the top of the swept range\n";
      if (iv.down_jump.found)
        out << "    down branch jumps between " << g4(iv.down_jump.from) << " and " << g4(iv.down_jump.to) << ": " << sizes(iv.down_jump) << "\n";
      else out << "    down branch: still apart at the bottom of the swept range\n";
    }
  }
}

std::string write_hysteresis_csv(const std::string& maps_dir, const Manifest& m, const std::vector<BranchPair>& pairs) {
  std::ostringstream os;
  os << "pair," << m.continuation_axis;
  for (const char* q : kHysteresisMetrics) os << ",up_" << q << ",up_" << q << "_std,down_" << q << ",down_" << q << "_std,separation_" << q;
  os << ",bistable,interval_lo,interval_hi,up_jump_to,down_jump_to\n";
  for (const auto& p : pairs) {
    const auto& r = p.result;
    for (std::size_t i = 0; i < r.x.size(); ++i) {
      os << '"' << p.name << "\"," << g4(r.x[i]);
      for (std::size_t q = 0; q < kMetrics; ++q)
        os << "," << r.up_mean[q][i] << "," << r.up_std[q][i] << "," << r.down_mean[q][i] << "," << r.down_std[q][i] << "," << r.separation[q][i];
      const analysis::Interval* in = nullptr;
      for (const auto& iv : r.intervals)
        if (i >= iv.first && i <= iv.last) in = &iv;
      os << "," << (r.bistable[i] ? 1 : 0);
      if (in) os << "," << in->lo << "," << in->hi << "," << (in->up_jump.found ? g4(in->up_jump.to) : "nan") << "," << (in->down_jump.found ? g4(in->down_jump.to) : "nan");
      else os << ",nan,nan,nan,nan";
      os << "\n";
    }
  }
  std::filesystem::create_directories(maps_dir);
  const std::string path = maps_dir + "/hysteresis.csv";
  replace_file(path, os.str());
  return path;
}

}  // namespace gds::sweep
