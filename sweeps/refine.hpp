#pragma once
// Refinement as a plan mode ([refine], sweeps/README.md "Refinement"): two numeric lin axes of the
// plan (U_r and f first) are refined level by level. Level 0 is the plan's grid; after a level,
// every cell of it whose four corners differ by a criterion (their chaos verdicts, or |delta eta|,
// |delta m/m_p| above a tolerance) is bisected: its edge midpoints and centre are the next level's
// points. Every point lies on the finest lattice (the coarse step / 2^levels), where it gets the
// scene, and so the id, it has in the uniform plan of the finest step: a refined sweep is a sparse
// subset of that plan, and reuses every point stored by it or by a coarser refinement.
//
// The other axes (geometry, any other key) are refined independently, one lattice per value
// combination; replicate seeds are pooled: a corner's verdict is its seeds' common verdict, or
// "mixed" when they disagree (SeedVerdict, as in the maps), its eta and m/m_p the seeds' means,
// and every seed of a corner is run.
//
// The levels are recomputed from the stored results alone, so a rerun resumes where the last one
// stopped (a SIGKILL loses only the runs in progress), and every MPI rank plans the same level.
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "sweeps/plan.hpp"
#include "sweeps/run_columns.hpp"
#include "sweeps/store.hpp"
#include "sweeps/sweep.hpp"

namespace gds::sweep {

// The stored result of a run by id (nullptr: none yet). A failed run counts as stored.
using RowLookup = std::function<const RunRow*(const std::string& id)>;

struct LevelCells {
  std::size_t cells = 0;    // cells of the level examined (every combination)
  std::size_t refined = 0;  // of which bisected
  std::size_t points = 0;   // runs of the level (every seed), the next level's new points
};

// How far a refinement stands, given what is stored.
struct RefineState {
  Plan plan;                 // the plan of every level planned (level 0 and `extra`)
  std::vector<LatticePoint> extra;  // the points beyond level 0
  int level = 0;             // the highest level planned
  bool final = false;        // no level will be added: the finest level, or no cell to refine
  std::vector<LevelCells> levels;  // per level decided: its cells and how many were bisected
};

// Replays the refinement on the stored results: levels whose corners are all stored are decided,
// up to the first level with runs still to do (or the last one).
RefineState plan_refinement(const Plan& plan, const RowLookup& stored);

// Whether a cell is bisected: its corners' rows (one vector of seed rows per corner; a corner
// with no successful run is "no result", which differs from a corner with results).
bool cell_differs(const RefineSettings& r, const std::vector<std::vector<const RunRow*>>& corners);

struct RefineReport {
  SweepReport sweep;  // over every level of this invocation (total: the runs planned at the end)
  int level = 0;      // the highest level planned
  int levels = 0;     // the finest level
  bool final = false;
  std::vector<LevelCells> cells;
};

// Runs a refined plan into opt.dir: each level is a sweep (run_sweep: threads, MPI, checkpoints,
// stops), then the next level is planned from the stored results. Returns once the refinement is
// done (sweep.complete) or a level stopped (signal, wall time: rerun to resume).
RefineReport run_refined_sweep(const Plan& plan, const SweepOptions& opt);

// `--dry-run` of a refined plan: the levels the stored results decide, the runs of the level to
// run now and their cost, and what the later levels may add.
void print_refine_dry_run(const Plan& plan, const Paths& p, int threads, std::ostream& out);

}  // namespace gds::sweep
