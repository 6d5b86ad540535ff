#pragma once
// The sweep folder and its HDF5 store (layout in sweeps/README.md):
//   DIR/sweep.toml          manifest: plan name, base-scene hash, every planned run and its coordinates
//   DIR/plan.toml           the plan as last given;  DIR/base_scene.toml  its resolved base scene
//   DIR/runs/<id>.h5        one file per finished run (written to a temporary file, then renamed)
//   DIR/checkpoints/<id>.*  checkpoints of runs in progress (removed when the run is stored)
//   DIR/settled/<key>.h5    settled packings shared by runs of the same geometry, grains and seed
//   DIR/set_aside/<id>.h5   files found in runs/ under an id that is not theirs (kept, not used)
//   DIR/store.h5            summary table + per-run groups (external links to runs/<id>.h5) + maps,
//                           rebuilt from one thread into a temporary file and renamed
// Every function that touches HDF5 must be called from one thread at a time.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/run/run.hpp"
#include "sweeps/manifest.hpp"
#include "sweeps/plan.hpp"
#include "sweeps/run_columns.hpp"

namespace gds::sweep {

inline constexpr int kStoreFormatVersion = 1;

struct Paths {
  std::string dir;
  std::string manifest() const { return dir + "/sweep.toml"; }
  std::string plan_copy() const { return dir + "/plan.toml"; }
  std::string base_scene() const { return dir + "/base_scene.toml"; }
  std::string runs_dir() const { return dir + "/runs"; }
  std::string run_file(const std::string& id) const { return runs_dir() + "/" + id + ".h5"; }
  std::string particles_dir(const std::string& id) const { return runs_dir() + "/" + id + ".vtk"; }  // record.particles
  std::string checkpoints_dir() const { return dir + "/checkpoints"; }
  std::string checkpoint(const std::string& id) const { return checkpoints_dir() + "/" + id; }
  std::string settled_dir() const { return dir + "/settled"; }
  std::string settled_file(std::uint64_t key) const { return settled_dir() + "/" + hex64(key) + ".h5"; }
  std::string store() const { return dir + "/store.h5"; }
  std::string maps_dir() const { return dir + "/maps"; }
  std::string set_aside_dir() const { return dir + "/set_aside"; }  // run files found under another run's id
};

Manifest make_manifest(const Plan& plan);
void write_manifest(const Paths& p, const Manifest& m);
std::optional<Manifest> read_manifest(const Paths& p);

// Statuses of runs whose run file exists (the run is done, successfully or not).
bool status_is_done(const std::string& status);

// Atomic writes of one run file (temporary file + rename). Writer thread only.
void write_run_record(const Paths& p, const PlannedRun& run, const RunResult& result);
void write_failed_record(const Paths& p, const PlannedRun& run, const std::string& status, const std::string& reason);
// A run file that holds a given result row (SweepOptions::synthetic, tests): the row's columns at
// the places the column table reads them from, the run's scene and /sweep, and @synthetic.
void write_synthetic_record(const Paths& p, const PlannedRun& run, const RunRow& row);
// The final state a run on a continuation path stored (/final_state), as a System of `scene`
// (the run's scene). Throws h5::Error if the file has none or it is damaged.
std::shared_ptr<const System> read_final_state(const std::string& run_file, const Scene& scene);
// Reads the result columns; nullopt if the file is missing or not a complete run file.
std::optional<RunRow> read_run_row(const std::string& path);

// A run file read as the run `id`: its row, or why it is not that run's (`foreign`: another
// run's /sweep@run_id or resolved scene; the row is then empty).
struct RunFile {
  std::optional<RunRow> row;
  std::string foreign;
  std::string made_by;  // the build that wrote it (/provenance@git_commit; "" if none)
};
RunFile read_run_file(const std::string& path, const std::string& id);

struct ForeignRunFile {
  std::string id, why;
};
// What load_rows saw besides the rows: files under an id that is not theirs, and how many of the
// runs it loaded each build made.
struct RunFileScan {
  std::vector<ForeignRunFile> foreign;
  std::map<std::string, std::size_t> made_by;
};
// Loads the rows of every run of the manifest that has a run file of its own; files under an id
// that is not theirs are left out (and listed in `scan` when given).
std::map<std::string, RunRow> load_rows(const Paths& p, const Manifest& m, RunFileScan* scan = nullptr);
// Moves runs/<id>.h5 to set_aside/<id>.h5 (or <id>.2.h5, ...); returns the new path.
std::string set_aside_run_file(const Paths& p, const std::string& id);

// Rebuilds DIR/store.h5 (summary, per-run links, maps) atomically. `checkpointed` lists runs
// with a checkpoint (status "interrupted" in the summary).
void rebuild_store(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows, const std::string& plan_text);

// How many runs store.h5 shows otherwise than their run files (`rows`: load_rows), 0 when it is
// up to date; nothing when it is missing, damaged or of another plan (that is for `gdsweep maps`
// to rebuild, and for `status --digest` to refuse: a reader never overwrites it silently).
std::optional<std::size_t> store_missing_runs(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows);

// Deletes leftovers of killed writers (*.tmp.* files) in the sweep folder.
void remove_stale_temporaries(const Paths& p);

// A digest of the store's result content: every dataset and attribute of store.h5 and of the
// linked run files, in name order, except wall-clock and build quantities (any `provenance`
// group, `wall_time_s`, `created_utc`, the analysis's `git_commit`). Equal digests mean
// bit-identical results, whichever build made them.
std::string store_digest(const std::string& store_path);

}  // namespace gds::sweep
