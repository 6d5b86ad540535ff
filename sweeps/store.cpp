#include "sweeps/store.hpp"

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "analysis/run_analysis.hpp"
#include "engine/output/atomic_file.hpp"
#include "engine/output/h5.hpp"
#include "engine/common/hash.hpp"
#include "engine/common/input_error.hpp"
#include "engine/common/number_text.hpp"
#include "engine/output/run_output.hpp"
#include "engine/scene/scene_accuracy.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/system_state.hpp"
#include "sweeps/maps.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

int Manifest::column(const std::string& col) const {
  for (std::size_t i = 0; i < numeric_columns.size(); ++i)
    if (numeric_columns[i] == col) return static_cast<int>(i);
  return -1;
}

bool status_is_done(const std::string& s) {
  return s == "completed" || s == "converged_early" || s == "unstable" || s == "invalid" || s == "error" || s == "path_ended";
}

namespace {

double text_num(const std::string& s) {
  if (s == "nan") return NAN;
  double v = NAN;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// The scene value of a plan key (aliases and `_r` lengths resolved); false if not a scalar.
bool resolved_number(const Scene& s, const std::vector<SceneEntry>& entries, const std::string& key, double& out, std::string& unit) {
  std::string k = key;
  if (k == "U") k = "drive.amplitude";
  else if (k == "U_r") k = "drive.amplitude_r";
  else if (k == "f") k = "drive.frequency";
  double scale = 1.0;
  if (k.size() > 2 && k.compare(k.size() - 2, 2, "_r") == 0) {
    k = k.substr(0, k.size() - 2);
    scale = 1.0 / s.particles.radius_m;
  }
  for (const auto& e : entries)
    if (e.key == k) {
      out = e.value * scale;
      unit = scale == 1.0 ? e.unit : "1";
      return true;
    }
  return false;
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') { out += "\\n"; continue; }
    out += c;
  }
  return out + "\"";
}

std::string list(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + quote(v[i]);
  return out + "]";
}

std::vector<std::string> read_list(const toml::node* n) {
  std::vector<std::string> out;
  if (const auto* a = n ? n->as_array() : nullptr)
    for (const auto& e : *a) out.push_back(e.value_or(std::string()));
  return out;
}

}  // namespace

Manifest make_manifest(const Plan& plan) {
  Manifest m;
  m.name = plan.name;
  m.base_hash = hex64(plan.base_hash);
  for (const auto& a : plan.axes) m.axes.push_back(a.key);
  m.continuation_axis = plan.continuation.axis;
  for (const auto& a : plan.refine.axes) m.refine_axes.push_back(a.key);
  m.refine_level = plan.refine_level;
  m.refine_levels = plan.refine.levels;
  m.refine_final = plan.refine_final;
  m.numeric_columns = {"U", "U_r", "f", "seed"};
  m.numeric_units = {"m", "1", "Hz", "1"};
  m.text_columns = {"geometry"};
  static const std::set<std::string> builtin = {"geometry", "U", "U_r", "f", "seed", "drive.amplitude", "drive.amplitude_r", "drive.frequency"};
  // every other key a run is placed by (axes, then keys of explicit points), numeric if the scene has it as a scalar
  std::vector<std::string> keys;
  for (const auto& a : plan.axes) keys.push_back(a.key);
  for (const auto& r : plan.runs)
    for (const auto& c : r.coords) keys.push_back(c.key);
  std::vector<std::string> extra_num, extra_text;
  std::set<std::string> seen;
  if (plan.continued()) {  // continuation: the path, its branch, the place on it, the predecessor
    m.text_columns.insert(m.text_columns.end(), {"path", "branch", "predecessor"});
    m.numeric_columns.push_back("path_order");
    m.numeric_units.push_back("1");
    seen.insert({"path", "branch", "predecessor", "path_order"});
  }
  if (plan.refined()) {  // refinement: the level that first needed the point
    m.numeric_columns.push_back("refine_level");
    m.numeric_units.push_back("1");
    seen.insert("refine_level");
  }
  for (const auto& k : keys) {
    if (builtin.count(k) || !seen.insert(k).second) continue;
    double v;
    std::string unit;
    if (resolved_number(plan.base, scene_entries(plan.base), k, v, unit)) {
      m.numeric_columns.push_back(k);
      m.numeric_units.push_back(unit);
    } else {
      m.text_columns.push_back(k);
    }
  }
  for (const auto& r : plan.runs) {
    ManifestRun mr;
    mr.id = r.id;
    mr.geometry = r.geometry;
    mr.cost = r.cost;
    mr.valid = r.valid;
    mr.invalid_reason = r.invalid_reason;
    const auto entries = scene_entries(r.scene);
    for (const auto& col : m.numeric_columns) {
      double v = NAN;
      std::string unit;
      if (col == "path_order") v = r.path >= 0 ? r.order : NAN;
      else if (col == "refine_level") v = r.level >= 0 ? r.level : NAN;
      else if (!resolved_number(r.scene, entries, col, v, unit)) v = NAN;
      mr.numbers.push_back(v);
    }
    for (const auto& col : m.text_columns) {
      if (col == "geometry") { mr.texts.push_back(r.geometry); continue; }
      if (plan.continued() && (col == "path" || col == "branch" || col == "predecessor")) {
        mr.texts.push_back(r.path < 0 ? "" : col == "path" ? plan.paths[static_cast<std::size_t>(r.path)].label : col == "branch" ? r.branch : r.predecessor_id);
        continue;
      }
      std::string t;
      for (const auto& c : r.coords)
        if (c.key == col) t = c.text;
      mr.texts.push_back(t);
    }
    m.runs.push_back(std::move(mr));
  }
  return m;
}

void write_manifest(const Paths& p, const Manifest& m) {
  std::ostringstream os;
  os << "# gdsweep sweep manifest: every planned run of the last plan given for this folder\n";
  os << "format = \"gdsweep-sweep-manifest\"\nformat_version = " << kStoreFormatVersion << "\n";
  os << "name = " << quote(m.name) << "\nbase_hash = " << quote(m.base_hash) << "\n";
  os << "axes = " << list(m.axes) << "\nnumeric_columns = " << list(m.numeric_columns) << "\n";
  os << "numeric_units = " << list(m.numeric_units) << "\ntext_columns = " << list(m.text_columns) << "\n";
  if (!m.continuation_axis.empty()) os << "continuation_axis = " << quote(m.continuation_axis) << "\n";
  if (!m.refine_axes.empty())
    os << "refine_axes = " << list(m.refine_axes) << "\nrefine_level = " << m.refine_level << "\nrefine_levels = " << m.refine_levels
       << "\nrefine_final = " << (m.refine_final ? "true" : "false") << "\n";
  for (const auto& r : m.runs) {
    std::vector<std::string> nums;
    for (double v : r.numbers) nums.push_back(table_text(v));
    os << "\n[[runs]]\nid = " << quote(r.id) << "\ngeometry = " << quote(r.geometry) << "\ncost = " << quote(table_text(r.cost))
       << "\nvalid = " << (r.valid ? "true" : "false") << "\n";
    if (!r.valid) os << "reason = " << quote(r.invalid_reason) << "\n";
    os << "numbers = " << list(nums) << "\ntexts = " << list(r.texts) << "\n";
  }
  replace_file(p.manifest(), os.str());
}

std::optional<Manifest> read_manifest(const Paths& p) {
  std::error_code ec;
  const auto st = fs::status(p.manifest(), ec);
  if (ec && st.type() != fs::file_type::not_found) throw InputError("DIR", "\"" + p.dir + "\"", "cannot be read: " + ec.message());
  if (!fs::exists(st)) return std::nullopt;
  // the way out of a damaged manifest: the plan copy beside it (or the user's plan) rewrites it,
  // and every stored run that is still planned is kept (run files carry their own identity)
  const std::string repair = "; rewrite it from the plan with `gdsweep sweep " + p.plan_copy() + " -o " + p.dir +
                             " --force` (every stored run of the plan is kept)";
  const auto damaged = [&](const std::string& why) { return InputError("sweep manifest", "\"" + p.manifest() + "\"", why + repair); };
  if (fs::file_size(p.manifest(), ec) == 0 && !ec) throw damaged("is empty");
  toml::table t;
  try {
    t = toml::parse_file(p.manifest());
  } catch (const toml::parse_error& e) {
    throw damaged("is not a readable sweep manifest (truncated or edited?): " + std::string(e.description()));
  }
  if (t["format"].value_or(std::string()) != "gdsweep-sweep-manifest") throw damaged("is not a gdsweep sweep manifest (no format = \"gdsweep-sweep-manifest\")");
  if (const auto v = t["format_version"].value<std::int64_t>(); !v || *v != kStoreFormatVersion)
    throw damaged("has format_version " + (v ? std::to_string(*v) : std::string("(none)")) + "; this gdsweep reads version " +
                  std::to_string(kStoreFormatVersion));
  Manifest m;
  m.name = t["name"].value_or(std::string());
  m.base_hash = t["base_hash"].value_or(std::string());
  m.axes = read_list(t["axes"].node());
  m.numeric_columns = read_list(t["numeric_columns"].node());
  m.numeric_units = read_list(t["numeric_units"].node());
  m.text_columns = read_list(t["text_columns"].node());
  m.continuation_axis = t["continuation_axis"].value_or(std::string());
  m.refine_axes = read_list(t["refine_axes"].node());
  m.refine_level = static_cast<int>(t["refine_level"].value_or(std::int64_t{0}));
  m.refine_levels = static_cast<int>(t["refine_levels"].value_or(std::int64_t{0}));
  m.refine_final = t["refine_final"].value_or(false);
  if (const auto* runs = t["runs"].as_array())
    for (const auto& n : *runs) {
      const auto* rt = n.as_table();
      if (!rt) continue;
      ManifestRun r;
      r.id = (*rt)["id"].value_or(std::string());
      r.geometry = (*rt)["geometry"].value_or(std::string());
      r.cost = text_num((*rt)["cost"].value_or(std::string("nan")));
      r.valid = (*rt)["valid"].value_or(true);
      r.invalid_reason = (*rt)["reason"].value_or(std::string());
      for (const auto& s : read_list((*rt)["numbers"].node())) r.numbers.push_back(text_num(s));
      r.texts = read_list((*rt)["texts"].node());
      r.numbers.resize(m.numeric_columns.size(), NAN);
      r.texts.resize(m.text_columns.size());
      m.runs.push_back(std::move(r));
    }
  return m;
}

namespace {

// The long names of a run file's result items (CF `long_name`): their descriptions in the column
// table (sweeps/run_columns.hpp).
void name_results(const h5::Group& root) {
  for (const RunColumn& col : kRunColumns) {
    if (col.item[0] == '@' || !root.exists(col.group)) continue;
    const auto g = root.open_group(col.group);
    if (g.exists(col.item)) g.dataset(col.item).attr("long_name", std::string(col.description));
  }
}

void write_sweep_attrs(const h5::Group& root, const PlannedRun& run) {
  root.attr("run_id", run.id);
  const auto sw = root.create_group("sweep");
  sw.attr("run_id", run.id);
  sw.attr("geometry", run.geometry);
  // shorter or coarser than the run-time/error study validated (engine/scene/scene_accuracy.hpp)
  if (const std::string note = outside_validated_protocol(run.scene); !note.empty()) sw.attr("accuracy_note", note);
  for (const auto& c : run.coords) {
    if (c.numeric) sw.attr(c.key, c.number);
    else sw.attr(c.key, c.text);
  }
  if (run.path >= 0) {  // continuation: where on which path, started from what
    sw.attr("path", static_cast<std::int64_t>(run.path));
    sw.attr("branch", run.branch);
    sw.attr("path_order", static_cast<std::int64_t>(run.order));
    sw.attr("predecessor", run.predecessor_id);
  }
}

}  // namespace

void write_run_record(const Paths& p, const PlannedRun& run, const RunResult& result) {
  replace_file(p.run_file(run.id), [&](const std::string& tmp) {
    const h5::File f(tmp, h5::File::Mode::in_memory);
    write_run(result, f.root());
    write_sweep_attrs(f.root(), run);
    if (result.final_state) write_system_state(f.root().create_group("final_state"), *result.final_state);
    // the chaos indicators of the primary-mass response (analysis/run_analysis.md), when the run
    // has what they need
    if (result.status != RunStatus::unstable) {
      try {
        analysis::write_analysis(f.root(), analysis::analyse_run(f.root()));
      } catch (const std::exception& e) {
        f.root().open_group("sweep").attr("analysis_skipped", std::string(e.what()));
      }
    }
    name_results(f.root());
    f.save();
  });
}

void write_failed_record(const Paths& p, const PlannedRun& run, const std::string& status, const std::string& reason) {
  replace_file(p.run_file(run.id), [&](const std::string& tmp) {
    const h5::File f(tmp, h5::File::Mode::in_memory);
    const auto root = f.root();
    root.attr("format", std::string("gdsweep-run"));
    root.attr("format_version", static_cast<std::int64_t>(kRunFormatVersion));
    root.attr("status", status);
    root.attr("Conventions", std::string(h5::kConventions));
    const auto scene = root.create_group("scene");
    scene.attr("toml", scene_to_toml(run.scene));
    scene.attr("name", run.scene.name);
    const auto res = root.create_group("results");
    res.attr("status", status);
    res.attr("failure_reason", reason);
    write_sweep_attrs(root, run);
    f.save();
  });
}

void write_synthetic_record(const Paths& p, const PlannedRun& run, const RunRow& row) {
  replace_file(p.run_file(run.id), [&](const std::string& tmp) {
    const h5::File f(tmp, h5::File::Mode::in_memory);
    const auto root = f.root();
    root.attr("format", std::string("gdsweep-run"));
    root.attr("format_version", static_cast<std::int64_t>(kRunFormatVersion));
    root.attr("status", row.status);
    root.attr("synthetic", std::string("a test stand-in's result, not a simulation (SweepOptions::synthetic)"));
    const auto scene = root.create_group("scene");
    scene.attr("toml", scene_to_toml(run.scene));
    scene.attr("name", run.scene.name);
    const auto res = root.create_group("results");
    res.attr("status", row.status);
    if (!row.reason.empty()) res.attr("failure_reason", row.reason);
    write_sweep_attrs(root, run);
    for (std::size_t c = 0; c < kRunColumnCount; ++c) {  // where read_row_of reads each column
      const RunColumn& col = kRunColumns[c];
      const bool text = col.kind == ColumnKind::text;
      if (text ? row.texts[c].empty() : std::isnan(row.numbers[c])) continue;
      const auto g = root.exists(col.group) ? root.open_group(col.group) : root.create_group(col.group);
      if (col.item[0] == '@') {
        if (text) g.attr(col.item + 1, row.texts[c]);
        else g.attr(col.item + 1, row.numbers[c]);
      } else if (text) {
        g.write_string(col.item, row.texts[c]);
      } else {
        g.write_scalar(col.item, row.numbers[c]);
      }
    }
    f.save();
  });
}

std::shared_ptr<const System> read_final_state(const std::string& run_file, const Scene& scene) {
  const h5::File f(run_file, h5::File::Mode::read);
  if (!f.root().exists("final_state")) throw h5::Error(run_file + " holds no final state");
  auto sys = std::make_shared<System>(scene);
  read_system_state(f.root().open_group("final_state"), *sys);
  return sys;
}

namespace {

// The reading of a run file's result columns; nullopt if it is not a complete run file.
std::optional<RunRow> read_row_of(const h5::Group& root) {
  if (!root.has_attr("status") || !root.exists("results")) return std::nullopt;
  RunRow r;
  r.status = root.attr_string("status");
  const auto res = root.open_group("results");
  if (res.has_attr("failure_reason")) r.reason = res.attr_string("failure_reason");
  if (r.status == "unstable") {
    if (res.has_attr("failure_time_s")) r.reason += " (t = " + table_text(res.attr_double("failure_time_s")) + " s)";
    if (res.has_attr("hint") && !res.attr_string("hint").empty()) r.reason += "; hint: " + res.attr_string("hint");
  }
  for (std::size_t c = 0; c < kRunColumnCount; ++c) {  // every result column of the table
    const RunColumn& col = kRunColumns[c];
    if (!root.exists(col.group)) continue;
    const auto g = root.open_group(col.group);
    const bool is_attr = col.item[0] == '@';
    const std::string item = is_attr ? col.item + 1 : col.item;
    if (is_attr ? !g.has_attr(item) : !g.exists(item)) continue;
    if (col.kind == ColumnKind::text) r.texts[c] = is_attr ? g.attr_string(item) : g.read_string(item);
    else r.numbers[c] = is_attr ? g.attr_double(item) : g.read_scalar(item);
  }
  return r;
}

// Why the run file `root` is not the run `id`, or "" when it is: its /sweep@run_id must be `id`,
// and so must the id of the resolved scene it holds (with its predecessor, on a continuation
// path), so that a file copied or restored under another run's name is never taken for it.
std::string identity_mismatch(const h5::Group& root, const std::string& id) {
  if (!root.exists("sweep") || !root.open_group("sweep").has_attr("run_id")) return "it has no /sweep@run_id (not a run file of a sweep)";
  const auto sw = root.open_group("sweep");
  const std::string own = sw.attr_string("run_id");
  if (own != id) return "it holds run " + own + " (its /sweep@run_id)";
  if (!root.exists("scene") || !root.open_group("scene").has_attr("toml")) return "it has no resolved scene (/scene@toml)";
  Scene scene;
  try {
    scene = parse_scene_toml(root.open_group("scene").attr_string("toml"), "run file");
  } catch (const InputError&) {
    // a run refused as invalid keeps the scene it was refused for: its id attribute must do
    return root.attr_string("status") == "invalid" ? std::string() : "its resolved scene cannot be read back";
  }
  const std::string from = sw.has_attr("predecessor") ? continued_run_id(scene, sw.attr_string("predecessor")) : run_id(scene);
  return from == id ? std::string() : "its resolved scene is that of run " + from;
}

}  // namespace

std::optional<RunRow> read_run_row(const std::string& path) {
  if (!fs::exists(path)) return std::nullopt;
  try {
    h5::File f(path, h5::File::Mode::read);
    return read_row_of(f.root());
  } catch (const h5::Error&) {
    return std::nullopt;
  }
}

RunFile read_run_file(const std::string& path, const std::string& id) {
  RunFile out;
  std::error_code ec;
  if (!fs::exists(path, ec)) return out;
  try {
    h5::File f(path, h5::File::Mode::read);
    out.row = read_row_of(f.root());
    if (out.row) out.foreign = identity_mismatch(f.root(), id);
    if (out.row && f.root().exists("provenance")) {
      const auto prov = f.root().open_group("provenance");
      try {
        if (prov.has_attr("git_commit")) out.made_by = prov.attr_string("git_commit");
      } catch (const h5::Error&) {
        // not a string this layer reads (written by another tool): no build to name
      }
    }
  } catch (const h5::Error&) {
    out.row.reset();
  }
  if (!out.foreign.empty()) out.row.reset();
  return out;
}

std::map<std::string, RunRow> load_rows(const Paths& p, const Manifest& m, RunFileScan* scan) {
  std::map<std::string, RunRow> rows;
  for (const auto& r : m.runs) {
    RunFile rf = read_run_file(p.run_file(r.id), r.id);
    if (rf.row) {
      rows[r.id] = std::move(*rf.row);
      if (scan && !rf.made_by.empty()) ++scan->made_by[rf.made_by];
    } else if (!rf.foreign.empty() && scan) {
      scan->foreign.push_back({r.id, std::move(rf.foreign)});
    }
  }
  return rows;
}

std::string set_aside_run_file(const Paths& p, const std::string& id) {
  fs::create_directories(p.set_aside_dir());
  std::string to = p.set_aside_dir() + "/" + id + ".h5";
  for (int k = 2; fs::exists(to); ++k) to = p.set_aside_dir() + "/" + id + "." + std::to_string(k) + ".h5";
  fs::rename(p.run_file(id), to);
  return to;
}

namespace {

// The store's root attributes: its format, the sweep's name and plan, how far it is.
void write_store_header(const h5::Group& root, const Manifest& m, std::size_t done, std::size_t failed, const std::string& plan_text) {
  root.attr("format", std::string("gdsweep-sweep"));
  root.attr("format_version", static_cast<std::int64_t>(kStoreFormatVersion));
  root.attr("name", m.name);
  root.attr("base_hash", m.base_hash);
  root.attr("runs_total", static_cast<std::int64_t>(m.runs.size()));
  root.attr("runs_done", static_cast<std::int64_t>(done));
  root.attr("runs_failed", static_cast<std::int64_t>(failed));
  // a refined sweep is complete once no level will be added and its runs are done
  root.attr("complete", static_cast<std::int64_t>(done == m.runs.size() && (m.refine_axes.empty() || m.refine_final) ? 1 : 0));
  root.attr("plan", plan_text);
  if (!m.refine_axes.empty()) {  // [refine] (sweeps/README.md "Refinement")
    root.attr("refine_axes", m.refine_axes[0] + " " + m.refine_axes[1]);
    root.attr("refine_level", static_cast<std::int64_t>(m.refine_level));
    root.attr("refine_finest_level", static_cast<std::int64_t>(m.refine_levels));
    root.attr("refine_final", static_cast<std::int64_t>(m.refine_final ? 1 : 0));
  }
  root.attr("Conventions", std::string(h5::kConventions));  // netCDF-4/CF readers (engine/output/h5.hpp)
}

}  // namespace

void rebuild_store(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows, const std::string& plan_text) {
  replace_file(p.store(), [&](const std::string& tmp) {
    // the store's layout (h5::Options): no modification times, so the same content gives the same bytes
    const h5::File f(tmp, h5::File::Mode::in_memory, {.track_times = false, .nul_terminated_attrs = true});
    const h5::Group root = f.root();
    const std::size_t n = m.runs.size();
    std::size_t done = 0, failed = 0;
    std::vector<std::string> ids, status, reason;
    std::vector<std::vector<std::string>> texts(m.text_columns.size());
    std::vector<std::vector<double>> nums(m.numeric_columns.size());
    std::array<std::vector<double>, kRunColumnCount> col_num;
    std::array<std::vector<std::string>, kRunColumnCount> col_text;
    for (const auto& run : m.runs) {
      ids.push_back(run.id);
      for (std::size_t c = 0; c < texts.size(); ++c) texts[c].push_back(run.texts[c]);
      for (std::size_t c = 0; c < nums.size(); ++c) nums[c].push_back(run.numbers[c]);
      RunRow row;
      if (auto it = rows.find(run.id); it != rows.end()) {
        row = it->second;
        ++done;
        failed += row.failed() ? 1 : 0;
      } else {
        const bool ck = fs::exists(p.checkpoint(run.id) + ".a") || fs::exists(p.checkpoint(run.id) + ".b");
        row.status = ck ? "interrupted" : "pending";
      }
      status.push_back(row.status);
      reason.push_back(row.reason);
      for (std::size_t c = 0; c < kRunColumnCount; ++c) {
        col_num[c].push_back(row.numbers[c]);
        col_text[c].push_back(row.texts[c]);
      }
    }
    write_store_header(root, m, done, failed, plan_text);

    const h5::Group sum = root.create_group("summary");
    sum.attr("rows", static_cast<std::int64_t>(n));
    sum.attr("description", std::string("one row per planned run, in plan order; result columns are NaN for runs that are pending or failed"));
    sum.write_strings("id", ids);
    for (std::size_t c = 0; c < texts.size(); ++c) sum.write_strings(m.text_columns[c], texts[c]);
    for (std::size_t c = 0; c < nums.size(); ++c) sum.write(m.numeric_columns[c], nums[c], m.numeric_units[c]);
    // CF: the id and the plan's columns identify a row (auxiliary coordinates of the rest)
    std::string coordinates = "id";
    for (const auto& c : m.text_columns) coordinates += " " + c;
    for (const auto& c : m.numeric_columns) coordinates += " " + c;
    const auto row_of = [&](const h5::Dataset& d) { d.attr("coordinates", coordinates); };
    row_of(sum.write_strings("status", status));
    row_of(sum.write_strings("reason", reason));
    for (std::size_t c = 0; c < kRunColumnCount; ++c) {
      const RunColumn& col = kRunColumns[c];
      const h5::Dataset d = col.kind == ColumnKind::text ? sum.write_strings(col.name, col_text[c]) : sum.write(col.name, col_num[c], col.unit);
      d.attr("description", std::string(col.description));
      d.attr("long_name", std::string(col.description));
      row_of(d);
    }
    // the rows' dimension: `run` on the root, a dimension without values (the runs' index)
    sum.dimension(root.bare_dimension("run", n));

    const h5::Group runs = root.create_group("runs");
    for (const auto& run : m.runs)
      if (rows.count(run.id)) runs.external_link(run.id, "runs/" + run.id + ".h5", "/");

    write_maps(root, build_maps(m, rows));
    f.save();
  });
}

std::optional<std::size_t> store_missing_runs(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows) {
  std::error_code ec;
  if (!fs::exists(p.store(), ec)) return std::nullopt;
  try {
    const h5::File f(p.store(), h5::File::Mode::read);
    const auto root = f.root();
    if (!root.has_attr("format") || root.attr_string("format") != "gdsweep-sweep" || !root.exists("summary")) return std::nullopt;
    const auto sum = root.open_group("summary");
    const auto ids = sum.read_strings("id"), status = sum.read_strings("status");
    if (ids.size() != m.runs.size() || status.size() != ids.size()) return std::nullopt;  // another plan's
    std::size_t missing = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != m.runs[i].id) return std::nullopt;
      const auto it = rows.find(ids[i]);
      // a run stored since (or a file set aside since: the store shows a result it no longer has)
      if ((it != rows.end()) != status_is_done(status[i]) || (it != rows.end() && it->second.status != status[i])) ++missing;
    }
    return missing;
  } catch (const h5::Error&) {
    return std::nullopt;
  }
}

void remove_stale_temporaries(const Paths& p) {
  // checkpoints/ too: a kill during a checkpoint write leaves `<id>.a.tmp.<pid>` there
  for (const auto& d : {p.dir, p.runs_dir(), p.settled_dir(), p.checkpoints_dir()}) {
    if (!fs::is_directory(d)) continue;
    for (const auto& e : fs::directory_iterator(d))
      if (e.is_regular_file() && e.path().filename().string().find(".tmp") != std::string::npos) fs::remove(e.path());
  }
}

// ---- digest ---------------------------------------------------------------------------------

namespace {

using Hasher = Fnv1a;

bool excluded(const std::string& name) {
  // git_commit: the analysis records the build it ran with; a new build with the same results
  // must give the same digest (that is what a refactor is checked with).
  static const std::set<std::string> ex = {"provenance",         "wall_time_s", "created_utc", "settle_wall_time_s",
                                           "ns_per_particle_step", "git_commit"};
  return ex.count(name) > 0;
}

// What the files carry for netCDF-4/CF readers (engine/output/h5.hpp): CF units, long names, coordinates,
// ancillary variables (a map's seed scatter, the verdict's counts: what a reader draws them with),
// flags and conventions, and the dimension scales' bookkeeping. Metadata, not results: left out,
// as are the dimensions without values (h5::Dataset::is_bare_dimension), so that the digest of a
// store is the same with them as without.
bool reader_metadata(const std::string& attr) {
  static const std::set<std::string> m = {"units", "long_name", "coordinates", "flag_values", "flag_meanings", "ancillary_variables", "Conventions",
                                          "CLASS", "NAME", "DIMENSION_LIST", "REFERENCE_LIST", "DIMENSION_LABELS",
                                          "_Netcdf4Dimid", "_Netcdf4Coordinates"};
  return m.count(attr) > 0;
}

// Store format 1 gave its maps dimension scales and long names before the rest of that metadata
// came, and the digest has always hashed them: in a map they still count as format 1 wrote them,
// so that digests compare with those of earlier commits. On a 2-D map its scales, labels and long
// name; on the scales U and f their class and name, and their back-references by number: one per
// 2-D map (not the one from U_r, which came with netCDF).
struct Format1Map {
  bool map2d = false, scale = false;
  std::size_t maps2d = 0;  // 2-D maps in the object's map
  bool hashes(const std::string& attr) const {
    if (map2d) return attr == "DIMENSION_LIST" || attr == "DIMENSION_LABELS" || attr == "long_name";
    return scale && (attr == "CLASS" || attr == "NAME" || attr == "REFERENCE_LIST");
  }
};

// Hashes the type class, the shape and the values (vlen strings by their text).
void hash_value(Hasher& h, const h5::Value& v) {
  h.bytes(&v.type_class, sizeof v.type_class);
  h.bytes(v.dims.data(), v.dims.size() * sizeof(hsize_t));
  for (const auto& s : v.texts) h.text(s);
  h.bytes(v.bytes.data(), v.bytes.size());
}

void hash_attrs(Hasher& h, const h5::Object& obj, const Format1Map* map) {
  std::vector<std::string> attrs = obj.attr_names();
  std::sort(attrs.begin(), attrs.end());
  for (const auto& a : attrs) {
    if (excluded(a) || (reader_metadata(a) && !(map && map->hashes(a)))) continue;
    h.text("@" + a);
    if (map && map->scale && a == "REFERENCE_LIST") {  // by number (references are compared by shape)
      h5::Value refs;
      refs.type_class = H5T_COMPOUND;
      refs.dims = {map->maps2d};
      hash_value(h, refs);
      continue;
    }
    try {
      hash_value(h, obj.attr_value(a));
    } catch (const h5::Error&) {
      // listed but cannot be opened: its name alone counts
    }
  }
}

// `maps2d`: the number of 2-D maps when `obj` is in a map (/maps/<name>), else nullptr.
void hash_object(Hasher& h, h5::Object obj, const std::string& path, const std::size_t* maps2d = nullptr) {
  h.text(path);
  if (obj.kind() == h5::Kind::dataset) {
    const h5::Dataset d(std::move(obj));
    Format1Map map;
    if (maps2d) map = {.map2d = d.shape().size() == 2, .scale = d.is_scale(), .maps2d = *maps2d};
    hash_attrs(h, d, maps2d ? &map : nullptr);
    hash_value(h, d.value());
    return;
  }
  hash_attrs(h, obj, nullptr);
  if (obj.kind() != h5::Kind::group) return;
  const h5::Group g(std::move(obj));
  std::vector<std::string> names = g.link_names();
  std::sort(names.begin(), names.end());
  const auto open = [&](const std::string& n) -> std::optional<h5::Object> {
    try {
      h5::Object child = g.open(n);  // follows external links
      if (child.kind() == h5::Kind::dataset) {
        h5::Dataset d(std::move(child));
        if (d.is_bare_dimension()) return std::nullopt;  // reader metadata: no object of the digest
        return h5::Object(std::move(d));
      }
      return child;
    } catch (const h5::Error&) {
      return h5::Object();  // unresolved
    }
  };
  std::optional<std::size_t> maps2d_here;  // a map: count its 2-D maps first
  if (path.rfind("/maps/", 0) == 0 && path.find('/', 6) == std::string::npos) {
    maps2d_here = 0;
    for (const auto& n : names)
      if (auto c = open(n); c && c->kind() == h5::Kind::dataset && h5::Dataset(std::move(*c)).shape().size() == 2) ++*maps2d_here;
  }
  for (const auto& n : names) {
    if (excluded(n)) continue;
    auto child = open(n);
    if (!child) continue;
    if (child->id() < 0) {
      h.text(path + "/" + n + " (unresolved)");
      continue;
    }
    hash_object(h, std::move(*child), path + "/" + n, maps2d_here ? &*maps2d_here : nullptr);
  }
}

}  // namespace

std::string store_digest(const std::string& store_path) {
  h5::quiet_errors();
  // a digest of a damaged or foreign file would pass for a result
  const std::string shown = "\"" + store_path + "\"", rebuild = "; `gdsweep maps DIR` rebuilds it from the run files";
  std::string format;
  try {
    const h5::File check(store_path, h5::File::Mode::read);
    try {
      if (check.root().has_attr("format")) format = check.root().attr_string("format");
    } catch (const h5::Error&) {
      // not our kind of attribute: not our file
    }
  } catch (const h5::Error&) {
    throw InputError("store", shown, "cannot be opened as HDF5 (truncated, or not an HDF5 file)" + rebuild);
  }
  if (format != "gdsweep-sweep") throw InputError("store", shown, "is an HDF5 file but not a gdsweep store (no format = \"gdsweep-sweep\")" + rebuild);
  const h5::File f(store_path, h5::File::Mode::read);
  Hasher h;
  hash_object(h, f.root(), "");
  return hex64(h.h);
}

}  // namespace gds::sweep
