#include "sweeps/plan.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "engine/common/hash.hpp"
#include "engine/common/input_error.hpp"
#include "engine/common/number_text.hpp"
#include "engine/system/placement.hpp"
#include "engine/scene/scene_io.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

double lin_value(double lo, double hi, long long i, long long n) {
  if (i == 0) return lo;
  if (i == n - 1) return hi;
  return lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
}

int lattice_level(const RefineSettings& r, long long i, long long j) {
  // on the level-k lattice: i and j both multiples of 2^(levels - k); the coarsest such k
  int level = 0;
  for (long long s = r.stride(); s > 1; s /= 2, ++level)
    if (i % s == 0 && j % s == 0) return level;
  return r.levels;
}

std::string run_id(const Scene& scene) { return hex64(fnv1a(scene_identity_text(scene))); }

std::string continued_run_id(const Scene& scene, const std::string& predecessor_id) {
  // the predecessor's id carries its own predecessor's, and so on: a point is reused only when
  // its whole path up to it is unchanged
  const std::string from = predecessor_id.empty() ? "settled packing" : predecessor_id;
  return hex64(fnv1a(scene_identity_text(scene) + "\n[continuation]\nfrom = \"" + from + "\"\n"));
}

double expected_cost(const Scene& s) {
  // the twins take the main run's steps beside it: P x L periods more (with the settled stop L is
  // the cap, an upper bound; the measured ns per grain-step of stored runs corrects the scale)
  const double twin_s = s.twins.pairs > 0 ? static_cast<double>(s.twins.total_pairs()) * s.twins.periods / s.drive.frequency_Hz : 0.0;
  const double steps = (driven_time_s(s) + twin_s) / nominal_dt(s);
  double factor = 1.0;
  if (s.cone.enabled) factor += 0.5;
  if (s.obstacles.layout != ObstacleLayout::none) factor += 0.25;
  // A dense, barely fluidised packing (scaled acceleration below ~2) has many lasting contacts
  // and costs several times a fluidised one: estimate the acceleration from the linear response
  // of the rigid device (mass plus grains).
  if (s.drive.mode == DriveMode::spring_mass) {
    const double w = 2.0 * M_PI * s.drive.frequency_Hz;
    const double gamma = s.drive.amplitude_m * w * w * rigid_device_gain(s) / std::max(s.gravity_m_per_s2, 1e-9);
    factor *= 1.0 + 3.0 / (1.0 + std::pow(gamma / 1.5, 4));
  }
  return steps * std::max(s.particles.count, 1) * factor;
}

namespace {

// A plan key as the user wrote it, and the scene key it stands for.
std::string alias(const std::string& key) {
  if (key == "U") return "drive.amplitude";
  if (key == "U_r") return "drive.amplitude_r";
  if (key == "f") return "drive.frequency";
  return key;
}

std::string value_text(const toml::node& n) {
  if (auto s = n.as_string()) return s->get();
  if (auto f = n.as_floating_point()) return shortest_text(f->get());
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  std::ostringstream os;
  if (auto a = n.as_array()) os << *a;
  else if (auto t = n.as_table()) os << *t;
  return os.str();
}

bool value_number(const toml::node& n, double& out) {
  if (auto f = n.as_floating_point()) { out = f->get(); return true; }
  if (auto i = n.as_integer()) { out = static_cast<double>(i->get()); return true; }
  if (auto b = n.as_boolean()) { out = b->get() ? 1.0 : 0.0; return true; }
  return false;
}

struct Leaf {
  std::string key;
  const toml::node* node;
  std::size_t line, column;
};

bool is_range_spec(const toml::table& t) {
  static const std::set<std::string> spec = {"lin", "log", "n", "values", "replicates", "first"};
  if (t.empty()) return false;
  for (const auto& [k, v] : t)
    if (!spec.count(std::string(k.str()))) return false;
  return true;
}

// Flattens nested tables (scene-file layout or dotted keys) into "section.key" leaves in file
// order. Tables that are range specs are leaves when `specs` is set.
void flatten(const toml::table& t, const std::string& prefix, bool specs, std::vector<Leaf>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table(); sub && !(specs && is_range_spec(*sub))) {
      flatten(*sub, key, specs, out);
      continue;
    }
    out.push_back({key, &v, v.source().begin.line, v.source().begin.column});
  }
}

void sort_leaves(std::vector<Leaf>& leaves) {
  std::stable_sort(leaves.begin(), leaves.end(), [](const Leaf& a, const Leaf& b) {
    return a.line != b.line ? a.line < b.line : a.column < b.column;
  });
  // particles.radius first: lengths given in units of r depend on it
  std::stable_partition(leaves.begin(), leaves.end(), [](const Leaf& l) { return alias(l.key) == "particles.radius"; });
}

// Applies one key and rethrows errors under the plan's own key name.
void apply(Scene& s, const std::string& where, const std::string& key, const toml::node& v) {
  try {
    apply_scene_override(s, alias(key), v);
  } catch (const InputError& e) {
    const std::string named = where + key;
    throw InputError(named, e.value(), e.key() == alias(key) ? e.rule() : e.key() + ": " + e.rule());
  }
}

std::string geometry_label(const std::string& spec) {
  const fs::path p(spec);
  return p.extension() == ".toml" ? p.stem().string() : spec;
}

Scene load_geometry(const std::string& spec, const std::string& base_dir, const std::string& key) {
  std::string path = spec;
  const fs::path p(spec);
  if (p.extension() == ".toml" && p.is_relative()) path = (fs::path(base_dir) / p).string();
  try {
    return load_scene(path);
  } catch (const InputError& e) {
    throw InputError(key, "\"" + spec + "\"", e.what());
  }
}

struct AxisValues {
  Axis axis;
  toml::array values;
  bool lin = false, ints = false;  // a lin range (with integer ends), for [refine]
  double lo = 0, hi = 0;
};

std::string too_many_runs(std::size_t max_runs) {
  return "a plan may expand to at most " + std::to_string(max_runs) + " runs; split it into several plans";
}

AxisValues parse_axis(const Leaf& leaf, std::size_t max_runs) {
  AxisValues a;
  a.axis.key = leaf.key;
  a.axis.scene_key = leaf.key == "geometry" ? "geometry" : alias(leaf.key);
  const std::string where = "axes." + leaf.key;
  const toml::node& n = *leaf.node;
  if (const auto* arr = n.as_array()) {
    a.values = *arr;
  } else if (const auto* t = n.as_table()) {
    auto num = [&](const toml::node* x, const std::string& what) {
      double v;
      if (!x || !value_number(*x, v) || !std::isfinite(v)) throw InputError(where + "." + what, x ? value_text(*x) : "(missing)", "must be a number");
      return v;
    };
    if (const auto* vals = t->get("values")) {
      if (!vals->is_array()) throw InputError(where + ".values", value_text(*vals), "must be a list");
      a.values = *vals->as_array();
    } else if (const auto* rep = t->get("replicates")) {
      const auto* ri = rep->as_integer();
      if (!ri || ri->get() < 1) throw InputError(where + ".replicates", value_text(*rep), "must be an integer >= 1");
      if (static_cast<unsigned long long>(ri->get()) > max_runs) throw InputError(where + ".replicates", value_text(*rep), too_many_runs(max_runs));
      long long first = 1;
      if (const auto* f = t->get("first")) {
        const auto* fi = f->as_integer();
        if (!fi || fi->get() < 0) throw InputError(where + ".first", value_text(*f), "must be an integer >= 0");
        first = fi->get();
      }
      // the last replicate, first + replicates - 1, must not overflow
      if (first > std::numeric_limits<long long>::max() - (ri->get() - 1))
        throw InputError(where + ".first", std::to_string(first), "first + replicates - 1 must not exceed " + std::to_string(std::numeric_limits<long long>::max()));
      for (long long i = 0; i < ri->get(); ++i) a.values.push_back(first + i);
    } else {
      const bool lin = t->contains("lin"), lg = t->contains("log");
      if (lin == lg) throw InputError(where, "{...}", "a range needs exactly one of lin = [a, b] or log = [a, b] (with n = count), or values = [...]");
      const std::string kind = lin ? "lin" : "log";
      const auto* ends = t->get(kind)->as_array();
      if (!ends || ends->size() != 2) throw InputError(where + "." + kind, value_text(*t->get(kind)), "must be [first, last]");
      const auto* nn = t->get("n");
      if (!nn || !nn->as_integer()) throw InputError(where + ".n", nn ? value_text(*nn) : "(missing)", "a range needs n = number of points (an integer)");
      const long long n_pts = nn->as_integer()->get();
      if (n_pts < 1) throw InputError(where + ".n", std::to_string(n_pts), "must be >= 1 (an axis needs at least one value)");
      if (static_cast<unsigned long long>(n_pts) > max_runs) throw InputError(where + ".n", std::to_string(n_pts), too_many_runs(max_runs));
      const double lo = num(&(*ends)[0], kind + "[0]"), hi = num(&(*ends)[1], kind + "[1]");
      if (lg && !(lo > 0 && hi > 0)) throw InputError(where + ".log", value_text(*ends), "a log range needs positive ends");
      const bool ints = (*ends)[0].is_integer() && (*ends)[1].is_integer() && lin;
      a.lin = lin;
      a.ints = ints;
      a.lo = lo;
      a.hi = hi;
      for (long long i = 0; i < n_pts; ++i) {
        double v;
        if (lin) v = lin_value(lo, hi, i, n_pts);
        else if (i == 0) v = lo;
        else if (i == n_pts - 1) v = hi;
        else v = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * static_cast<double>(i) / static_cast<double>(n_pts - 1));
        if (ints) a.values.push_back(static_cast<long long>(std::llround(v)));
        else a.values.push_back(v);
      }
    }
  } else {
    a.values.push_back(n);  // a single value: an axis of one point
  }
  if (a.values.empty()) throw InputError(where, "[]", "an axis needs at least one value");
  if (a.values.size() > max_runs) throw InputError(where, std::to_string(a.values.size()) + " values", too_many_runs(max_runs));
  for (const auto& v : a.values) {
    if (a.axis.scene_key == "geometry" && !v.is_string())
      throw InputError(where, value_text(v), "geometry values are preset names or scene files (strings)");
    a.axis.labels.push_back(a.axis.scene_key == "geometry" ? geometry_label(value_text(v)) : value_text(v));
  }
  return a;
}

void finish_run(PlannedRun& r) {
  try {
    validate_scene(r.scene);
  } catch (const InputError& e) {
    r.valid = false;
    r.invalid_reason = std::string("invalid scene: ") + e.what();
  }
  r.id = run_id(r.scene);
  r.cost = r.valid ? expected_cost(r.scene) : 0.0;  // an invalid run costs nothing (and may have no finite cost)
  r.settle_key = r.valid ? settle_key(r.scene) : 0;
}

// A continued point starts at drive phase 0, where its predecessor ended: every run of a path
// must end on a whole drive period (dt aligned to the period, a whole number of periods driven).
void check_whole_periods(const PlannedRun& r) {
  if (!r.valid) return;  // recorded as invalid; it ends its path
  const Scene& s = r.scene;
  const double periods = driven_time_s(s) * s.drive.frequency_Hz;
  char at[160];
  std::snprintf(at, sizeof at, "the run %s at f = %.17g Hz", r.id.c_str(), s.drive.frequency_Hz);
  if (!s.time.align_dt_to_period)
    throw InputError("time.align_dt_to_period", "false", std::string("a continuation path needs dt aligned to the drive period (") + at + ")");
  if (std::abs(periods - std::round(periods)) > 1e-9 * std::max(1.0, periods))
    throw InputError("time.duration", shortest_text(driven_time_s(s)) + " s",
                     std::string("a continuation path needs runs of a whole number of drive periods (") + at + " drives " + shortest_text(periods) +
                         " periods); set time.periods instead");
}

std::map<std::string, std::string> toml_lines(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') { section = line.substr(1, line.find(']') - 1); continue; }
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    out[(section.empty() ? "" : section + ".") + line.substr(0, eq)] = line.substr(eq + 3);
  }
  return out;
}

// [continuation]: axis, direction, transient_periods; every error names its key.
ContinuationSettings parse_continuation(const toml::node* node, const std::vector<Axis>& axes) {
  const auto* t = node->as_table();
  if (!t) throw InputError("continuation", value_text(*node), "must be a table: axis = \"U_r\", direction = \"up\" | \"down\" | \"both\"");
  ContinuationSettings c;
  c.direction = "both";
  for (const auto& [k, v] : *t) {
    const std::string key = "continuation." + std::string(k.str());
    if (k.str() == "axis") {
      if (!v.is_string()) throw InputError(key, value_text(v), "must be the name of an axis of [axes] (a string)");
      c.axis = v.as_string()->get();
    } else if (k.str() == "direction") {
      const std::string d = v.value_or(std::string());
      if (d != "up" && d != "down" && d != "both") throw InputError(key, value_text(v), "must be \"up\", \"down\" or \"both\"");
      c.direction = d;
    } else if (k.str() == "transient_periods") {
      const auto* i = v.as_integer();
      if (!i || i->get() < 0 || i->get() > 100000) throw InputError(key, value_text(v), "must be a whole number of periods, 0 to 100000");
      c.transient_periods = static_cast<int>(i->get());
    } else {
      throw InputError(key, value_text(v), "unknown key; valid: axis, direction, transient_periods");
    }
  }
  if (c.axis.empty()) throw InputError("continuation.axis", "(missing)", "name the axis of [axes] to continue along, e.g. axis = \"U_r\"");
  std::string names;
  const Axis* found = nullptr;
  for (const auto& a : axes) {
    names += (names.empty() ? "" : ", ") + a.key;
    if (a.key == c.axis || a.scene_key == alias(c.axis)) found = &a;
  }
  const std::string shown = "\"" + c.axis + "\"";
  if (!found) throw InputError("continuation.axis", shown, "is not an axis of [axes]" + (names.empty() ? std::string(" (the plan has none)") : " (axes: " + names + ")"));
  // a path carries its grains from point to point: what replaces or re-creates them cannot vary along it
  static const std::set<std::string> fixed = {"geometry", "seed", "particles.count", "particles.radius"};
  if (fixed.count(found->scene_key))
    throw InputError("continuation.axis", shown, "cannot be a continuation path: the grains are carried from point to point, so " + found->key + " must not change along it");
  c.axis = found->key;
  return c;
}

// Turns the grid runs (the first `grid_runs` of plan.runs) into continuation paths: one per
// combination of the other axes and per branch, ordered by the path axis. A path's first point is
// an independent start; every other point starts from its predecessor's final state, with
// `transient_periods` discarded and as many measured periods as an independent start.
void build_paths(Plan& plan, std::size_t grid_runs, std::set<std::string>& seen) {
  const auto& c = plan.continuation;
  std::size_t ax = 0;
  while (plan.axes[ax].key != c.axis) ++ax;
  std::vector<PlannedRun> grid(std::make_move_iterator(plan.runs.begin()), std::make_move_iterator(plan.runs.begin() + static_cast<long>(grid_runs)));
  plan.runs.erase(plan.runs.begin(), plan.runs.begin() + static_cast<long>(grid_runs));
  std::vector<PlannedRun> rest = std::move(plan.runs);
  plan.runs.clear();
  seen.clear();
  // groups of the other axes' values, in grid order
  std::vector<std::string> keys;
  std::map<std::string, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!grid[i].coords[ax].numeric)
      throw InputError("axes." + c.axis, "\"" + grid[i].coords[ax].text + "\"", "a continuation axis needs numbers");
    std::string key = grid[i].geometry;
    for (std::size_t a = 0; a < grid[i].coords.size(); ++a)
      if (a != ax && plan.axes[a].scene_key != "geometry") key += "," + grid[i].coords[a].key + "=" + grid[i].coords[a].text;
    if (!groups.count(key)) keys.push_back(key);
    groups[key].push_back(i);
  }
  std::vector<std::string> branches;
  if (c.direction != "down") branches.push_back("up");
  if (c.direction != "up") branches.push_back("down");
  for (const auto& key : keys) {
    auto members = groups[key];
    std::stable_sort(members.begin(), members.end(), [&](std::size_t a, std::size_t b) { return grid[a].coords[ax].number < grid[b].coords[ax].number; });
    for (const auto& branch : branches) {
      Path path;
      path.label = key + "," + branch;
      path.branch = branch;
      if (branch == "down") std::reverse(members.begin(), members.end());
      for (std::size_t k = 0; k < members.size(); ++k) {
        PlannedRun r = grid[members[k]];
        check_whole_periods(r);
        // (an invalid point only ends its path: its times are not taken, and may not even be
        // finite periods, as the fuzzer's f = 1.5e43 Hz, whose period count overflowed)
        if (k > 0 && c.transient_periods >= 0 && r.valid) {
          const long long measured = last_measured_period(r.scene) - first_measured_period(r.scene);
          r.scene.time.transient_periods = c.transient_periods;
          if (c.transient_periods == 0) r.scene.time.transient_s = 0;
          r.scene.time.periods = static_cast<int>(c.transient_periods + measured);
          finish_run(r);
        }
        r.path = static_cast<int>(plan.paths.size());
        r.branch = branch;
        r.order = static_cast<int>(k);
        r.predecessor = k == 0 ? -1 : static_cast<long long>(path.runs.back());
        r.predecessor_id = k == 0 ? "" : plan.runs[path.runs.back()].id;
        r.id = continued_run_id(r.scene, r.predecessor_id);
        path.cost += r.cost;
        if (seen.insert(r.id).second) {
          path.runs.push_back(plan.runs.size());
          plan.runs.push_back(std::move(r));
        } else {  // a path of one point, in both directions: one run
          ++plan.duplicates;
          for (std::size_t j = 0; j < plan.runs.size(); ++j)
            if (plan.runs[j].id == r.id) path.runs.push_back(j);
        }
      }
      if (branch == "down") std::reverse(members.begin(), members.end());
      plan.paths.push_back(std::move(path));
    }
  }
  for (auto& r : rest) {
    seen.insert(r.id);
    plan.runs.push_back(std::move(r));
  }
}

}  // namespace

std::vector<std::string> scene_differences(const Scene& a, const Scene& b) {
  const auto la = toml_lines(scene_to_toml(a)), lb = toml_lines(scene_to_toml(b));
  std::vector<std::string> out;
  for (const auto& [k, v] : la) {
    auto it = lb.find(k);
    if (it == lb.end()) out.push_back(k + " " + v + " -> (none)");
    else if (it->second != v) out.push_back(k + " " + v + " -> " + it->second);
  }
  for (const auto& [k, v] : lb)
    if (!la.count(k)) out.push_back(k + " (none) -> " + v);
  return out;
}

namespace {

void check_top_keys(const toml::table& tbl) {
  static const std::set<std::string> top = {"name", "base", "set", "axes", "points", "checkpoint", "continuation", "refine"};
  for (const auto& [k, v] : tbl)
    if (!top.count(std::string(k.str()))) {
      const std::string near = nearest_name(std::string(k.str()), {top.begin(), top.end()}, 3);
      throw InputError(std::string(k.str()), v.is_table() ? "{...}" : value_text(v),
                       "unknown plan key" + (near.empty() ? std::string() : " (did you mean " + near + "?)") +
                           "; a plan has: name, base, [set], [axes], [[points]], [checkpoint], [continuation], [refine]");
    }
}

// [checkpoint]: every_periods, every_wall_s.
CheckpointSettings parse_checkpoint(const toml::node_view<const toml::node> c) {
  CheckpointSettings out;
  if (!c) return out;
  const auto* ct = c.as_table();
  if (!ct) throw InputError("checkpoint", value_text(*c.node()), "must be a table");
  for (const auto& [k, v] : *ct) {
    const std::string key(k.str());
    double x;
    if (!value_number(v, x) || !(x >= 0)) throw InputError("checkpoint." + key, value_text(v), "must be a number >= 0");
    if (key == "every_periods") {
      // a period count (converted to an integer: 1e300 or inf would not fit)
      if (x > 2e9) throw InputError("checkpoint." + key, value_text(v), "must be at most 2e9 periods");
      out.every_periods = static_cast<long long>(x);
    }
    else if (key == "every_wall_s") out.every_wall_s = x;
    else throw InputError("checkpoint." + key, value_text(v), "unknown key; valid: every_periods, every_wall_s");
  }
  return out;
}

// [set]: overrides of every run, applied after the base (or geometry) scene.
std::vector<Leaf> parse_set(const toml::node_view<const toml::node> s) {
  std::vector<Leaf> items;
  if (!s) return items;
  if (!s.is_table()) throw InputError("set", value_text(*s.node()), "must be a table of scene keys");
  flatten(*s.as_table(), "", false, items);
  sort_leaves(items);
  return items;
}

void apply_set(Scene& sc, const std::vector<Leaf>& set_items) {
  for (const auto& l : set_items) apply(sc, "set.", l.key, *l.node);
}

// The base scene with [set] applied, validated (every run starts from it or from a geometry).
void make_base(Plan& plan, const std::vector<Leaf>& set_items, const std::string& base_dir) {
  plan.base = load_geometry(plan.base_spec, base_dir, "base");
  apply_set(plan.base, set_items);
  try {
    validate_scene(plan.base);
  } catch (const InputError& e) {
    throw InputError("base", "\"" + plan.base_spec + "\"", std::string("with [set] applied: ") + e.what());
  }
  plan.base_toml = scene_to_toml(plan.base);
  plan.base_hash = fnv1a(scene_identity_text(plan.base));
}

std::vector<AxisValues> parse_axes(const toml::node_view<const toml::node> a, std::size_t max_runs) {
  std::vector<AxisValues> axes;
  if (!a) return axes;
  if (!a.is_table()) throw InputError("axes", value_text(*a.node()), "must be a table: key = [values] or key = {lin|log = [a, b], n = N}");
  std::vector<Leaf> leaves;
  flatten(*a.as_table(), "", true, leaves);
  sort_leaves(leaves);
  for (const auto& l : leaves) axes.push_back(parse_axis(l, max_runs));
  return axes;
}

// The size of the grid (and of the points) is checked before anything is expanded.
void check_grid_size(const std::vector<AxisValues>& axes, const toml::array* points, std::size_t max_runs) {
  std::size_t grid = axes.empty() ? 0 : 1;
  std::string grid_shape;
  for (const auto& a : axes) {
    grid *= a.values.size();  // each factor <= max_runs and grid <= max_runs: no overflow
    grid_shape += (grid_shape.empty() ? "" : " x ") + std::to_string(a.values.size());
    if (grid > max_runs) throw InputError("axes", grid_shape + " runs", too_many_runs(max_runs));
  }
  if (points && grid + points->size() > max_runs)
    throw InputError("points", std::to_string(points->size()) + " points + " + std::to_string(grid) + " grid runs", too_many_runs(max_runs));
}

// The geometry axis (at most one) replaces the scene, so it comes first in application order.
struct GeometryAxis {
  int index = -1;  // into the axes; -1: none
  std::vector<Scene> scenes;
};

GeometryAxis load_geometry_axis(const std::vector<AxisValues>& axes, const std::string& base_dir) {
  GeometryAxis g;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (axes[i].axis.scene_key != "geometry") continue;
    if (g.index >= 0) throw InputError("axes.geometry", "(twice)", "only one geometry axis");
    g.index = static_cast<int>(i);
    for (const auto& v : axes[i].values) g.scenes.push_back(load_geometry(v.as_string()->get(), base_dir, "axes.geometry"));
  }
  return g;
}

// Each axis key is applied once, to the base, so that an unknown key fails before expansion.
void probe_axis_keys(const std::vector<AxisValues>& axes, const Scene& base) {
  for (const auto& a : axes) {
    if (a.axis.scene_key == "geometry") continue;
    Scene probe = base;
    apply(probe, "axes.", a.axis.key, a.values[0]);
  }
}

// Adds runs to the plan, counting (and dropping) those with an id seen before.
struct RunAdder {
  Plan& plan;
  std::set<std::string> seen;
  void add(PlannedRun&& r) {
    finish_run(r);
    if (!seen.insert(r.id).second) { ++plan.duplicates; return; }
    plan.runs.push_back(std::move(r));
  }
};

// One run of the grid: the axes' values at `idx`; on a refined plan the refined axes take the
// lattice values at the fine indices `fine` (lin_value: the values of the uniform finest grid).
PlannedRun grid_run(const std::vector<AxisValues>& axes, const GeometryAxis& geo, const std::vector<Leaf>& set_items, const Plan& plan,
                    const std::vector<std::size_t>& idx, const long long* fine) {
  PlannedRun r;
  r.scene = geo.index >= 0 ? geo.scenes[idx[geo.index]] : plan.base;
  if (geo.index >= 0) apply_set(r.scene, set_items);
  r.geometry = geo.index >= 0 ? axes[geo.index].axis.labels[idx[geo.index]] : geometry_label(plan.base_spec);
  const RefineSettings& rf = plan.refine;
  std::size_t combo = 0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    int refined = -1;
    for (std::size_t k = 0; k < rf.axes.size(); ++k)
      if (rf.axes[k].axis == i) refined = static_cast<int>(k);
    toml::value<double> lattice(0.0);
    const toml::node* v = &axes[i].values[idx[i]];
    if (refined >= 0) {
      const auto& ax = rf.axes[static_cast<std::size_t>(refined)];
      lattice = toml::value<double>(lin_value(ax.lo, ax.hi, fine[refined], rf.fine_n(static_cast<std::size_t>(refined))));
      v = &lattice;
    } else {
      combo = combo * axes[i].values.size() + idx[i];
    }
    Coord c{axes[i].axis.key, refined >= 0 ? value_text(*v) : axes[i].axis.labels[idx[i]], 0, false};
    c.numeric = value_number(*v, c.number);
    r.coords.push_back(c);
    if (static_cast<int>(i) != geo.index) apply(r.scene, "axes.", axes[i].axis.key, *v);
  }
  if (rf.enabled()) {
    r.combo = combo;
    r.lattice_i = fine[0];
    r.lattice_j = fine[1];
    r.level = lattice_level(rf, fine[0], fine[1]);
  }
  return r;
}

// The grid: every combination of the axes' values, the last axis fastest (on a refined plan, the
// level-0 lattice).
void expand_grid(const std::vector<AxisValues>& axes, const GeometryAxis& geo, const std::vector<Leaf>& set_items, RunAdder& runs) {
  if (axes.empty()) return;
  const Plan& plan = runs.plan;
  std::vector<std::size_t> idx(axes.size(), 0);
  while (true) {
    long long fine[2] = {0, 0};
    for (std::size_t k = 0; k < plan.refine.axes.size(); ++k) fine[k] = static_cast<long long>(idx[plan.refine.axes[k].axis]) * plan.refine.stride();
    runs.add(grid_run(axes, geo, set_items, plan, idx, fine));
    // odometer, last axis fastest
    std::size_t d = axes.size();
    while (d > 0) {
      --d;
      if (++idx[d] < axes[d].values.size()) break;
      idx[d] = 0;
      if (d == 0) { d = axes.size() + 1; break; }
    }
    if (d == axes.size() + 1) break;
  }
}

// The refined plan's points beyond level 0 (sorted by level, then combination and indices), each
// made as the grid makes its runs.
void add_lattice_points(const std::vector<AxisValues>& axes, const GeometryAxis& geo, const std::vector<Leaf>& set_items,
                        std::vector<LatticePoint> extra, std::size_t max_runs, RunAdder& runs) {
  const Plan& plan = runs.plan;
  const RefineSettings& rf = plan.refine;
  std::stable_sort(extra.begin(), extra.end(), [&](const LatticePoint& a, const LatticePoint& b) {
    const int la = lattice_level(rf, a.i, a.j), lb = lattice_level(rf, b.i, b.j);
    return la != lb ? la < lb : a < b;
  });
  for (const auto& p : extra) {
    if (p.i < 0 || p.j < 0 || p.i >= rf.fine_n(0) || p.j >= rf.fine_n(1)) throw std::out_of_range("a lattice point off the lattice");
    std::vector<std::size_t> idx(axes.size(), 0);
    std::size_t c = p.combo;
    for (std::size_t i = axes.size(); i-- > 0;) {
      if (i == rf.axes[0].axis || i == rf.axes[1].axis) continue;
      idx[i] = c % axes[i].values.size();
      c /= axes[i].values.size();
    }
    if (c != 0) throw std::out_of_range("a lattice point of no combination of the axes");
    const long long fine[2] = {p.i, p.j};
    runs.add(grid_run(axes, geo, set_items, plan, idx, fine));
    if (plan.runs.size() > max_runs)
      throw InputError("refine.levels", std::to_string(rf.levels), "the refined points exceed the cap: " + too_many_runs(max_runs));
  }
}

// [continuation]: the grid runs become paths.
void add_continuation(const toml::node& c, const toml::array* points, std::size_t max_runs, RunAdder& runs) {
  Plan& plan = runs.plan;
  const std::size_t grid_runs = plan.runs.size();
  plan.continuation = parse_continuation(&c, plan.axes);
  build_paths(plan, grid_runs, runs.seen);
  // direction = "both" runs every grid point twice: the cap holds for what is actually run
  const std::size_t n_points = points ? points->size() : 0;
  if (plan.runs.size() + n_points > max_runs)
    throw InputError("continuation.direction", "\"" + plan.continuation.direction + "\" (" + std::to_string(plan.runs.size()) + " runs on paths + " +
                         std::to_string(n_points) + " points)", too_many_runs(max_runs));
}

// [[points]]: single runs, each a table of scene keys on the base (or on its own geometry).
void add_points(const toml::node& p, const std::vector<Leaf>& set_items, const std::string& base_dir, RunAdder& runs) {
  const Plan& plan = runs.plan;
  const auto* arr = p.as_array();
  if (!arr) throw InputError("points", value_text(p), "must be an array of tables ([[points]])");
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const std::string where = "points[" + std::to_string(i) + "].";
    const auto* pt = (*arr)[i].as_table();
    if (!pt) throw InputError("points[" + std::to_string(i) + "]", value_text((*arr)[i]), "must be a table of scene keys");
    std::vector<Leaf> leaves;
    flatten(*pt, "", false, leaves);
    sort_leaves(leaves);
    PlannedRun r;
    r.scene = plan.base;
    r.geometry = geometry_label(plan.base_spec);
    for (const auto& l : leaves)
      if (l.key == "geometry") {
        if (!l.node->is_string()) throw InputError(where + "geometry", value_text(*l.node), "must be a preset name or a scene file");
        r.scene = load_geometry(l.node->as_string()->get(), base_dir, where + "geometry");
        apply_set(r.scene, set_items);
        r.geometry = geometry_label(l.node->as_string()->get());
      }
    for (const auto& l : leaves) {
      Coord c{l.key, l.key == "geometry" ? r.geometry : value_text(*l.node), 0, false};
      c.numeric = l.key != "geometry" && value_number(*l.node, c.number);
      r.coords.push_back(c);
      if (l.key != "geometry") apply(r.scene, where, l.key, *l.node);
    }
    runs.add(std::move(r));
  }
}


// [refine]: axes (two lin axes of [axes]), levels, and the criteria; every error names its key.
RefineSettings parse_refine(const toml::node& node, const std::vector<AxisValues>& axes, std::size_t max_runs) {
  const auto* t = node.as_table();
  if (!t) throw InputError("refine", value_text(node), "must be a table: axes = [\"U_r\", \"f\"], levels = N, and the criteria");
  RefineSettings r;
  std::vector<std::string> names;
  bool has_axes = false, has_levels = false;
  const auto tolerance = [&](const std::string& key, const toml::node& v) {
    double x;
    if (!value_number(v, x) || v.is_boolean() || !std::isfinite(x) || !(x > 0))
      throw InputError(key, value_text(v), "must be a tolerance > 0 (refine where the corners differ by more)");
    return x;
  };
  for (const auto& [k, v] : *t) {
    const std::string key = "refine." + std::string(k.str());
    if (k.str() == "axes") {
      const auto* a = v.as_array();
      if (!a || a->size() != 2 || !(*a)[0].is_string() || !(*a)[1].is_string())
        throw InputError(key, value_text(v), "must name two axes of [axes], e.g. axes = [\"U_r\", \"f\"]");
      for (const auto& n : *a) names.push_back(n.as_string()->get());
      has_axes = true;
    } else if (k.str() == "levels") {
      const auto* i = v.as_integer();
      if (!i || i->get() < 1 || i->get() > 12) throw InputError(key, value_text(v), "must be an integer from 1 to 12 (the finest step is the coarse step / 2^levels)");
      r.levels = static_cast<int>(i->get());
      has_levels = true;
    } else if (k.str() == "verdict") {
      if (!v.is_boolean()) throw InputError(key, value_text(v), "must be true or false (refine where the chaos verdicts of the corners differ)");
      r.verdict = v.as_boolean()->get();
    } else if (k.str() == "eta") {
      r.eta = tolerance(key, v);
    } else if (k.str() == "mass_ratio") {
      r.mass_ratio = tolerance(key, v);
    } else {
      throw InputError(key, value_text(v), "unknown key; valid: axes, levels, verdict, eta, mass_ratio");
    }
  }
  if (!has_axes) throw InputError("refine.axes", "(missing)", "name the two axes of [axes] to refine, e.g. axes = [\"U_r\", \"f\"]");
  if (!has_levels) throw InputError("refine.levels", "(missing)", "give the finest level, e.g. levels = 2 (the coarse step / 4)");
  if (!r.verdict && r.eta < 0 && r.mass_ratio < 0)
    throw InputError("refine.verdict", "false", "a refinement needs a criterion: verdict = true, or eta = tolerance, or mass_ratio = tolerance");
  if (names[0] == names[1] || alias(names[0]) == alias(names[1])) throw InputError("refine.axes", value_text(*t->get("axes")), "must name two different axes");
  std::string listed;
  for (const auto& a : axes) listed += (listed.empty() ? "" : ", ") + a.axis.key;
  for (const auto& name : names) {
    const std::string shown = "\"" + name + "\"";
    std::size_t found = axes.size();
    for (std::size_t i = 0; i < axes.size(); ++i)
      if (axes[i].axis.key == name || axes[i].axis.scene_key == alias(name)) found = i;
    if (found == axes.size()) throw InputError("refine.axes", shown, "is not an axis of [axes]" + (listed.empty() ? std::string(" (the plan has none)") : " (axes: " + listed + ")"));
    const AxisValues& a = axes[found];
    if (a.axis.scene_key == "geometry" || a.axis.scene_key == "seed")
      throw InputError("refine.axes", shown, "must be a numeric axis (geometry and seed are refined separately per value, not bisected)");
    if (!a.lin) throw InputError("axes." + a.axis.key, value_text(a.values), "a refined axis must be a range { lin = [a, b], n = N } (its points are the coarsest grid)");
    if (a.ints) throw InputError("axes." + a.axis.key + ".lin", "[" + table_text(a.lo) + ", " + table_text(a.hi) + "]", "a refined axis needs real ends (write 8.0, not 8): bisected values are not integers");
    if (a.values.size() < 2) throw InputError("axes." + a.axis.key + ".n", std::to_string(a.values.size()), "a refined axis needs n >= 2 (cells between its points)");
    RefineAxis ra;
    ra.key = a.axis.key;
    ra.axis = found;
    ra.lo = a.lo;
    ra.hi = a.hi;
    ra.n = static_cast<long long>(a.values.size());
    r.axes.push_back(ra);
    if (r.fine_n(r.axes.size() - 1) > static_cast<long long>(max_runs))
      throw InputError("refine.levels", std::to_string(r.levels), "the finest lattice of " + ra.key + " has " + std::to_string(r.fine_n(r.axes.size() - 1)) + " values; " + too_many_runs(max_runs));
  }
  return r;
}
}  // namespace

namespace {

Plan parse_plan_with(const std::string& text, const std::string& origin, const std::string& base_dir, std::size_t max_runs,
                     const std::vector<LatticePoint>* extra) {
  const toml::table tbl = parse_toml(text, origin);
  check_top_keys(tbl);
  Plan plan;
  plan.origin = origin;
  plan.text = text;
  plan.base_dir = base_dir;
  plan.max_runs = max_runs;
  plan.name = tbl["name"].value_or(fs::path(origin).stem().string());
  if (auto b = tbl["base"]; b && !b.is_string()) throw InputError("base", value_text(*b.node()), "must be a preset name or a scene file");
  plan.base_spec = tbl["base"].value_or(std::string("flat"));
  plan.checkpoint = parse_checkpoint(tbl["checkpoint"]);
  const std::vector<Leaf> set_items = parse_set(tbl["set"]);
  make_base(plan, set_items, base_dir);

  const std::vector<AxisValues> axes = parse_axes(tbl["axes"], max_runs);
  const toml::array* points = tbl["points"].as_array();
  check_grid_size(axes, points, max_runs);
  for (const auto& a : axes) plan.axes.push_back(a.axis);
  const GeometryAxis geo = load_geometry_axis(axes, base_dir);
  probe_axis_keys(axes, plan.base);
  if (auto rf = tbl["refine"]) {
    if (tbl["continuation"]) throw InputError("refine", "{...}", "cannot be combined with [continuation] (a refined level's points are independent runs)");
    plan.refine = parse_refine(*rf.node(), axes, max_runs);
  }

  RunAdder runs{plan, {}};
  expand_grid(axes, geo, set_items, runs);
  if (extra && plan.refined()) add_lattice_points(axes, geo, set_items, *extra, max_runs, runs);
  if (auto c = tbl["continuation"]) add_continuation(*c.node(), points, max_runs, runs);
  if (auto p = tbl["points"]) add_points(*p.node(), set_items, base_dir, runs);
  if (plan.runs.empty() && axes.empty()) {
    // no axes, no points: the base alone is a one-run sweep
    PlannedRun r;
    r.scene = plan.base;
    r.geometry = geometry_label(plan.base_spec);
    runs.add(std::move(r));
  }
  return plan;
}

}  // namespace

Plan parse_plan(const std::string& text, const std::string& origin, const std::string& base_dir, std::size_t max_runs) {
  return parse_plan_with(text, origin, base_dir, max_runs, nullptr);
}

Plan with_lattice_points(const Plan& plan, const std::vector<LatticePoint>& extra) {
  Plan p = parse_plan_with(plan.text, plan.origin, plan.base_dir, plan.max_runs, &extra);
  for (const auto& r : p.runs) p.refine_level = std::max(p.refine_level, r.level);
  return p;
}

Plan load_plan(const std::string& path) {
  const fs::path p(path);
  return parse_plan(read_input_file(path, "plan"), path, p.has_parent_path() ? p.parent_path().string() : ".");
}

}  // namespace gds::sweep
