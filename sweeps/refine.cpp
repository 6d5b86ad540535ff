#include "sweeps/refine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <ostream>
#include <set>
#include <stdexcept>
#include <tuple>

#include "engine/common/number_text.hpp"
#include "sweeps/maps.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

namespace {

// A corner of a cell: its seeds pooled as the maps pool them.
struct Corner {
  bool result = false;  // some seed has a successful run
  SeedVerdict verdict;
  double eta_sum = 0, mr_sum = 0;
  int eta_n = 0, mr_n = 0;
  double eta() const { return eta_n ? eta_sum / eta_n : NAN; }
  double mass_ratio() const { return mr_n ? mr_sum / mr_n : NAN; }
};

Corner pool(const std::vector<const RunRow*>& seeds) {
  Corner c;
  for (const RunRow* row : seeds) {
    if (!row || row->failed()) continue;
    c.result = true;
    c.verdict.add(*row);
    if (const double e = row->num("eta"); std::isfinite(e)) { c.eta_sum += e; ++c.eta_n; }
    if (const double m = row->num("mass_ratio"); std::isfinite(m)) { c.mr_sum += m; ++c.mr_n; }
  }
  return c;
}

bool same_number(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

// max - min of the finite values (0 with fewer than two)
double spread(const std::vector<double>& v) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v)
    if (std::isfinite(x)) { lo = std::min(lo, x); hi = std::max(hi, x); }
  return hi > lo ? hi - lo : 0.0;
}

// The group of a run: the values of the axes that are neither refined nor seeds (every seed of a
// corner belongs to it).
std::string group_key(const Plan& plan, const PlannedRun& r) {
  std::string key = r.geometry;
  for (std::size_t a = 0; a < r.coords.size() && a < plan.axes.size(); ++a) {
    if (a == plan.refine.axes[0].axis || a == plan.refine.axes[1].axis || plan.axes[a].scene_key == "seed") continue;
    key += "," + r.coords[a].key + "=" + r.coords[a].text;
  }
  return key;
}

struct Cell {
  std::size_t group;
  long long i, j, size;  // lower corner on the fine lattice, side in fine steps
};

}  // namespace

bool cell_differs(const RefineSettings& r, const std::vector<std::vector<const RunRow*>>& corners) {
  std::vector<Corner> c;
  for (const auto& seeds : corners) c.push_back(pool(seeds));
  // the edge of the region where the runs fail is a boundary too
  for (const auto& x : c)
    if (x.result != c[0].result) return true;
  if (!c[0].result) return false;
  if (r.verdict)
    for (const auto& x : c)
      if (!same_number(x.verdict.code, c[0].verdict.code) || !same_number(x.verdict.period, c[0].verdict.period)) return true;
  std::vector<double> eta, mr;
  for (const auto& x : c) {
    eta.push_back(x.eta());
    mr.push_back(x.mass_ratio());
  }
  if (r.eta > 0 && spread(eta) > r.eta) return true;
  if (r.mass_ratio > 0 && spread(mr) > r.mass_ratio) return true;
  return false;
}

RefineState plan_refinement(const Plan& plan, const RowLookup& stored) {
  const RefineSettings& rf = plan.refine;
  if (!rf.enabled()) throw std::logic_error("plan_refinement: the plan has no [refine]");
  RefineState st;
  st.plan = plan;
  st.plan.refine_level = 0;
  // the groups and their seed combinations, from the level-0 grid
  std::map<std::string, std::size_t> group_index;
  std::vector<std::vector<std::size_t>> combos;  // per group, its combinations (seeds)
  for (const auto& r : plan.runs) {
    if (r.level != 0) continue;
    auto [it, fresh] = group_index.emplace(group_key(plan, r), combos.size());
    if (fresh) combos.emplace_back();
    auto& cs = combos[it->second];
    if (std::find(cs.begin(), cs.end(), r.combo) == cs.end()) cs.push_back(r.combo);
  }
  std::vector<Cell> cells;
  const long long S = rf.stride();
  for (std::size_t g = 0; g < combos.size(); ++g)
    for (long long i = 0; i + S < rf.fine_n(0); i += S)
      for (long long j = 0; j + S < rf.fine_n(1); j += S) cells.push_back({g, i, j, S});
  std::set<LatticePoint> extra;
  for (int k = 0;; ++k) {
    st.level = k;
    st.plan.refine_level = k;
    if (k == rf.levels) {
      st.final = true;
      return st;
    }
    std::map<LatticePoint, const PlannedRun*> at;
    for (const auto& r : st.plan.runs)
      if (r.level >= 0) at[{r.combo, r.lattice_i, r.lattice_j}] = &r;
    // the corners' rows; a corner without them: level k is still running
    const auto seeds_at = [&](std::size_t g, long long i, long long j, bool& missing) {
      std::vector<const RunRow*> rows;
      for (std::size_t c : combos[g]) {
        const auto it = at.find({c, i, j});
        const RunRow* row = it == at.end() ? nullptr : stored(it->second->id);
        if (it != at.end() && !row) missing = true;
        rows.push_back(row);
      }
      return rows;
    };
    std::vector<std::vector<std::vector<const RunRow*>>> corners(cells.size());
    for (std::size_t n = 0; n < cells.size(); ++n) {
      const Cell& c = cells[n];
      bool missing = false;
      for (const auto& [di, dj] : {std::pair{0LL, 0LL}, {c.size, 0LL}, {0LL, c.size}, {c.size, c.size}})
        corners[n].push_back(seeds_at(c.group, c.i + di, c.j + dj, missing));
      if (missing) return st;
    }
    LevelCells lc;
    lc.cells = cells.size();
    for (const auto& r : st.plan.runs) lc.points += r.level == k ? 1 : 0;
    std::vector<Cell> next;
    for (std::size_t n = 0; n < cells.size(); ++n) {
      if (!cell_differs(rf, corners[n])) continue;
      ++lc.refined;
      const Cell& c = cells[n];
      const long long h = c.size / 2;
      for (const auto& [di, dj] : {std::pair{h, 0LL}, {0LL, h}, {h, h}, {2 * h, h}, {h, 2 * h}})
        for (std::size_t combo : combos[c.group]) extra.insert({combo, c.i + di, c.j + dj});
      for (const auto& [di, dj] : {std::pair{0LL, 0LL}, {h, 0LL}, {0LL, h}, {h, h}}) next.push_back({c.group, c.i + di, c.j + dj, h});
    }
    st.levels.push_back(lc);
    if (lc.refined == 0) {  // nothing to bisect: this level is the last
      st.final = true;
      return st;
    }
    st.extra.assign(extra.begin(), extra.end());
    st.plan = with_lattice_points(plan, st.extra);
    cells = std::move(next);
  }
}

namespace {

// The stored rows of a sweep folder by id, read once (a run file must be the run's own: read_run_file).
class FolderRows {
 public:
  explicit FolderRows(const Paths& p) : p_(p) {}
  // With `failed_pending`, a failed run counts as not stored (--retry-failed runs it again).
  const RunRow* get(const std::string& id, bool failed_pending) {
    if (auto it = rows_.find(id); it != rows_.end()) return failed_pending && it->second.failed() ? nullptr : &it->second;
    RunFile rf = read_run_file(p_.run_file(id), id);
    if (!rf.row || !status_is_done(rf.row->status)) return nullptr;
    if (failed_pending && rf.row->failed()) return nullptr;
    return &rows_.emplace(id, std::move(*rf.row)).first->second;
  }
  void forget_failed() {
    for (auto it = rows_.begin(); it != rows_.end();) it = it->second.failed() ? rows_.erase(it) : std::next(it);
  }

 private:
  const Paths& p_;
  std::map<std::string, RunRow> rows_;
};

std::string axes_text(const RefineSettings& rf) { return rf.axes[0].key + " x " + rf.axes[1].key; }

}  // namespace

RefineReport run_refined_sweep(const Plan& plan, const SweepOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Paths paths{opt.dir};
  FolderRows rows(paths);
  SweepOptions o = opt;
  RefineReport rep;
  rep.levels = plan.refine.levels;
  const bool talk = opt.rank == 0 && opt.progress != "none";
  int last_level = -1;
  std::size_t last_runs = 0;
  for (bool first = true;; first = false) {
    const bool retry = first && opt.retry_failed;
    if (opt.barrier) opt.barrier();  // MPI: no rank reads the folder while rank 0 prepares it for a level
    RefineState st = plan_refinement(plan, [&](const std::string& id) { return rows.get(id, retry); });
    if (!first && st.level == last_level && st.plan.runs.size() == last_runs && !st.final)
      throw std::runtime_error("refinement: level " + std::to_string(st.level) + " is complete but its results cannot be read back");
    last_level = st.level;
    last_runs = st.plan.runs.size();
    st.plan.refine_final = st.final;
    if (talk) {
      std::size_t new_runs = 0;
      for (const auto& r : st.plan.runs) new_runs += r.level == st.level ? 1 : 0;
      std::fprintf(stderr, "gdsweep: refine %s: level %d of %d: %zu runs planned (%zu at this level)%s\n", axes_text(plan.refine).c_str(), st.level,
                   plan.refine.levels, st.plan.runs.size(), new_runs, st.final ? ", the last level" : "");
    }
    // the limits hold for the whole invocation, not per level
    if (opt.max_walltime_s > 0) {
      o.max_walltime_s = opt.max_walltime_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (o.max_walltime_s <= 0) o.stop = [] { return true; };
    }
    if (opt.stop_after >= 0) {
      o.stop_after = opt.stop_after - static_cast<long long>(rep.sweep.ran);
      if (o.stop_after <= 0) o.stop = [] { return true; };
    }
    if (!first && opt.reset_tasks) opt.reset_tasks();  // (MPI: every rank passed the last level's final barrier)
    const SweepReport r = run_sweep(st.plan, o);
    o.retry_failed = false;
    if (retry) rows.forget_failed();
    rep.sweep.ran += r.ran;
    rep.sweep.wall_s += r.wall_s;
    rep.sweep.total = r.total;
    rep.sweep.failed = r.failed;
    rep.sweep.interrupted = r.interrupted;
    rep.sweep.skipped = r.skipped;
    const std::size_t stored = r.ran + r.reused;  // (run_sweep: every run of the plan stored at its end)
    rep.sweep.reused = stored > rep.sweep.ran ? stored - rep.sweep.ran : 0;
    rep.level = st.level;
    rep.final = st.final;
    rep.cells = st.levels;
    if (!r.complete) return rep;  // stopped: a rerun resumes this level
    if (st.final) {
      rep.sweep.complete = true;
      return rep;
    }
  }
}

void print_refine_dry_run(const Plan& plan, const Paths& p, int threads, std::ostream& out) {
  FolderRows rows(p);
  const bool folder = fs::is_directory(p.runs_dir());
  RefineState st = plan_refinement(plan, [&](const std::string& id) { return folder ? rows.get(id, false) : nullptr; });
  st.plan.refine_final = st.final;
  print_dry_run(st.plan, p, threads, out);
  const RefineSettings& rf = plan.refine;
  std::size_t combos = 0;
  for (const auto& r : plan.runs) combos += r.level == 0 && r.lattice_i == 0 && r.lattice_j == 0 ? 1 : 0;
  const long long uniform = rf.fine_n(0) * rf.fine_n(1) * static_cast<long long>(combos);
  std::size_t on_lattice = 0;
  for (const auto& r : st.plan.runs) on_lattice += r.level >= 0 ? 1 : 0;
  out << "refinement " << axes_text(rf) << ": finest level " << rf.levels << " (steps " << table_text((rf.axes[0].hi - rf.axes[0].lo) / static_cast<double>(rf.fine_n(0) - 1))
      << " and " << table_text((rf.axes[1].hi - rf.axes[1].lo) / static_cast<double>(rf.fine_n(1) - 1)) << "; the uniform plan of that step has " << uniform
      << " runs)\n";
  for (std::size_t k = 0; k < st.levels.size(); ++k)
    out << "  level " << k << ": " << st.levels[k].points << " runs, " << st.levels[k].refined << " of " << st.levels[k].cells
        << " cells bisected (decided by the stored results)\n";
  if (st.final) {
    out << "  level " << st.level << " is the last: the refinement is complete once the runs listed are done\n";
  } else {
    out << "  the runs listed are level" << (st.level ? "s 0-" + std::to_string(st.level) : std::string(" 0")) << "; level " << st.level
        << " is the first with runs to do, and the later levels depend on its results: at most " << uniform - static_cast<long long>(on_lattice)
        << " more runs (every cell bisected down to level " << rf.levels << ")\n";
  }
}

}  // namespace gds::sweep
