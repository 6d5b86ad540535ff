#pragma once
// Sweep plans (TOML): a base scene, overrides for every run, axes whose product is the grid, and
// explicit points. Every run is identified by the hash of its canonical resolved scene, so the
// same point is recognised across plans, axis orders and resumes. Layout in sweeps/README.md.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/common/number_text.hpp"
#include "engine/scene/scene.hpp"

namespace gds::sweep {

// One coordinate of a run: the axis key as written in the plan ("geometry", "U_r",
// "contact.mu", ...), the value as text, and as a number when it is one (NaN otherwise).
struct Coord {
  std::string key;
  std::string text;
  double number = 0;
  bool numeric = false;
};

struct PlannedRun {
  std::string id;            // 16 hex digits: fnv1a of scene_to_toml(scene)
  std::string geometry;      // label of the geometry (preset name or scene-file stem)
  std::vector<Coord> coords; // one per plan axis (grid runs), or the keys a point sets
  Scene scene;
  bool valid = true;         // false: the scene breaks a rule (recorded as failed, not run)
  std::string invalid_reason;
  double cost = 0;           // expected cost in grain-steps (longest first; dry-run estimate)
  std::uint64_t settle_key = 0;
  // On a continuation path ([continuation]): the path, the branch ("up" or "down"), the place on
  // it (0: the independent start) and the index in Plan::runs of the predecessor (-1: none).
  int path = -1;
  std::string branch;
  int order = 0;
  long long predecessor = -1;
  std::string predecessor_id;
  // On the finest lattice of a refined plan ([refine], sweeps/refine.hpp): the combination of the
  // other axes (odometer index over them, last fastest), the indices along the two refined axes
  // and the level that first needs the point (-1: not on the lattice, an explicit point).
  std::size_t combo = 0;
  long long lattice_i = -1, lattice_j = -1;
  int level = -1;
};

// [refine]: two numeric lin axes whose cells are bisected, level by level, where a criterion holds
// between the corners (sweeps/refine.hpp, sweeps/README.md "Refinement").
struct RefineAxis {
  std::string key;        // as written in [axes]
  std::size_t axis = 0;   // index into Plan::axes
  double lo = 0, hi = 0;  // the ends of its lin range
  long long n = 0;        // its values: the coarsest grid (level 0)
};
struct RefineSettings {
  std::vector<RefineAxis> axes;  // two; empty: the plan is not refined
  int levels = 0;                // the finest step is the coarse step / 2^levels
  bool verdict = true;           // refine where the corners' chaos verdicts differ
  double eta = -1, mass_ratio = -1;  // refine where |delta eta| (|delta m/m_p|) exceeds this (< 0: not a criterion)
  bool enabled() const { return !axes.empty(); }
  long long stride() const { return 1LL << levels; }  // fine lattice steps per coarse step
  long long fine_n(std::size_t a) const { return (axes[a].n - 1) * stride() + 1; }
};

// A point of the finest lattice: the combination of the other axes and the fine indices.
struct LatticePoint {
  std::size_t combo = 0;
  long long i = 0, j = 0;
  bool operator<(const LatticePoint& o) const { return combo != o.combo ? combo < o.combo : i != o.i ? i < o.i : j < o.j; }
  bool operator==(const LatticePoint& o) const { return combo == o.combo && i == o.i && j == o.j; }
};

// The i-th of the n values of a lin axis from lo to hi (ends exact). The one formula of lin axes
// and of the refinement lattice: a lattice point gets the value, and so the scene and the run id,
// it has in the uniform plan of the finest step.
double lin_value(double lo, double hi, long long i, long long n);

// [continuation]: one axis swept as paths, each point starting from its predecessor's final state.
struct ContinuationSettings {
  std::string axis;           // as written in [axes] ("" : no continuation)
  std::string direction;      // up, down or both
  int transient_periods = -1; // discarded periods of a continued point (-1: as an independent start)
};

// One continuation path: runs (indices into Plan::runs) in path order.
struct Path {
  std::string label;   // the other axes' values and the branch, e.g. "flat,seed=1,up"
  std::string branch;  // up or down
  std::vector<std::size_t> runs;
  double cost = 0;     // sum of its runs' costs
};

struct Axis {
  std::string key;                  // as written (aliases kept for display)
  std::string scene_key;            // resolved scene key, or "geometry"
  std::vector<std::string> labels;  // one per value
  std::size_t size() const { return labels.size(); }
};

struct CheckpointSettings {
  long long every_periods = 0;
  double every_wall_s = 30.0;
};

struct Plan {
  std::string origin;      // file path or "plan"
  std::string text;        // the plan file as given
  std::string name;        // [sweep] name, default: the file stem
  std::string base_spec;   // preset name or scene file
  Scene base;              // base with [set] applied (validated)
  std::uint64_t base_hash = 0;
  std::string base_toml;   // scene_to_toml(base)
  std::vector<Axis> axes;  // in file order
  std::vector<PlannedRun> runs;  // grid (last axis fastest), then points; duplicates removed
  std::size_t duplicates = 0;    // points that resolved to an already listed scene
  CheckpointSettings checkpoint;
  ContinuationSettings continuation;
  std::vector<Path> paths;       // empty without [continuation]
  bool continued() const { return !continuation.axis.empty(); }
  std::string base_dir = ".";    // where relative scene files are (the plan file's folder)
  std::size_t max_runs = 0;      // the expansion cap it was parsed with
  RefineSettings refine;         // [refine]; the runs are those of `refine_level` and below
  int refine_level = 0;          // the highest level the runs hold
  bool refine_final = false;     // no level will be added (the finest, or nothing to refine)
  bool refined() const { return refine.enabled(); }
};

// The most runs a plan may expand to (grid + points). A larger plan is refused before anything
// is expanded: `n = 1000000000` or a product of long axes must not exhaust memory and time.
inline constexpr std::size_t kMaxPlanRuns = 100000;

// Parses a plan; every error is an InputError naming the key. `base_dir` resolves relative
// scene-file paths (the plan file's folder). `max_runs` caps the expansion (tests lower it).
Plan parse_plan(const std::string& text, const std::string& origin = "plan", const std::string& base_dir = ".",
                std::size_t max_runs = kMaxPlanRuns);
Plan load_plan(const std::string& path);
// A refined plan with the lattice points `extra` (beside the level-0 grid, which it always holds)
// at the levels their indices give: the plan re-parsed from its text, so every run is made as the
// grid makes its runs. Throws InputError (naming refine.levels) past the plan's run cap.
Plan with_lattice_points(const Plan& plan, const std::vector<LatticePoint>& extra);
// The coarsest level at which a lattice point lies on the grid (0: the plan's own axes).
int lattice_level(const RefineSettings& r, long long i, long long j);

// The run identity of a resolved scene.
std::string run_id(const Scene& scene);
// The identity of a point on a continuation path: its scene and where it starts, the settled
// packing (predecessor "") or the final state of the run `predecessor_id`.
std::string continued_run_id(const Scene& scene, const std::string& predecessor_id);
using gds::hex64;  // (engine/common/number_text.hpp)

// Expected cost of a run in grain-steps ((driven + twin) steps x max(grains, 1) x a geometry factor).
double expected_cost(const Scene& scene);

// Scene keys that differ between two resolved scenes (for the conflicting-base message).
std::vector<std::string> scene_differences(const Scene& a, const Scene& b);

}  // namespace gds::sweep
