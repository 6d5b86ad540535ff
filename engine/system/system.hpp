#pragma once
// The coupled system of one run: the grains (DEM) and the primary mass (eq. 1), advanced
// together by velocity Verlet (MODEL.md §4). System owns the state and the neighbour lists;
// it knows nothing about recording, files or schedules.
#include <array>
#include <cstddef>
#include <new>
#include <vector>

#include "engine/contact/contact_law.hpp"
#include "engine/surfaces/geometry.hpp"
#include "engine/lists/neighbor_list.hpp"
#include "engine/system/particles.hpp"
#include "engine/scene/scene.hpp"
#include "engine/surfaces/surfaces.hpp"

namespace gds {

// std::allocator with 64-byte (cache-line) alignment.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) { return true; }
};

// Constants derived once from the scene (§3): the grain's and the contact law's.
struct Material {
  double radius_m, mass_kg, inertia_kg_m2;  // grain: I = 2/5 m r^2
  ContactParameters contact;
};
Material derive_material(const Scene& scene, const CavityGeometry& geo);

// How the cavity moves.
enum class CavityMotion {
  held,         // fixed at its position (settling; also the tests' static boxes)
  spring_mass,  // eq. (1)
  prescribed    // z = Z cos(wt)
};

struct CavityState {
  double z = 0, zdot = 0, zacc = 0;  // primary-mass (cavity floor) position, velocity, acceleration
};

// Running energy account of §6 (all in J). residual = work_F - (E - E_0) - dissipated.
struct EnergyAccount {
  double work_F = 0;       // Int F z' dt
  double dissipated = 0;   // Int D dt, D = contact dissipation power
  double E0 = 0;           // device energy when the account was reset
  double power_F = 0;      // F z' at the last step (trapezoid rule)
  double power_D = 0;      // D at the last step
};

// How far the grains may have moved since a list was made, each a sum over the steps of dt times
// a speed bound (engine/MODEL.md §4, eq. 8). `pair` bounds every grain's displacement relative to one
// motion common to all grains: a pair's distance has changed by at most 2 pair, in any frame,
// so a bed that moves as one body does not age the pair lists. `surface` bounds every grain's
// displacement relative to the cavity: its distance to a wall, the cone or an obstacle has
// changed by at most that.
struct DisplacementBound {
  double pair = 0;
  double surface = 0;
};

// What the force evaluation produced in the last step.
struct StepForces {
  double F = 0;          // eq. (2), N
  double F_part = 0;     // vertical force of the grains on the cavity, N
  double dissipation_W = 0;
  double max_overlap_m = 0;
};

class System {
 public:
  explicit System(const Scene& scene);

  const Scene& scene() const { return scene_; }
  const CavityGeometry& geometry() const { return geo_; }
  const Material& material() const { return mat_; }

  // The grains at the end of the last step (a pending half kick done first: finish_kick).
  GrainState& grains() {
    finish_kick();
    return g_;
  }
  const GrainState& grains() const {
    finish_kick();
    return g_;
  }
  CavityState& cavity() { return cav_; }
  const CavityState& cavity() const { return cav_; }
  const StepForces& forces() const { return last_; }
  const EnergyAccount& energy() const { return energy_; }
  EnergyAccount& energy() { return energy_; }
  const NeighborLists& lists() const { return lists_; }       // outer Verlet lists
  const NeighborLists& near_lists() const { return near_; }  // what the force loops visit

  double time() const { return t_; }       // drive time (s), 0 when the drive starts
  long long step_index() const { return step_; }
  double dt() const { return dt_; }
  double omega() const { return omega_; }
  int rebuild_count() const { return rebuilds_; }
  DisplacementBound displacement_bound() const { return outer_moved_; }  // since the outer lists' build
  DisplacementBound near_bound() const { return near_moved_; }  // since the near pairs' and surfaces' refines
  // Totals over all steps: candidate pairs examined and grain-grain contacts evaluated.
  long long pair_candidates() const { return pair_candidates_; }
  long long pair_contacts() const { return pair_contacts_; }

  // Which pairs the contact law visits (same results bit for bit; benchmarks compare them):
  // adaptive picks from the last step's share of touching pairs.
  enum class PairPass { adaptive, all_near, touching_only };
  void set_pair_pass(PairPass p) { pair_pass_ = p; }
  // Where the force loops add up each grain's sums (same results bit for bit; the tests check
  // every one): adaptive takes one 64-byte block per grain when the contacts outnumber the grains,
  // added to one contact at a time in 8-wide rows where the CPU has AVX-512F (block_rows; on
  // other CPUs block_rows is blocks).
  enum class GrainSums { adaptive, arrays, blocks, block_rows };
  static bool block_rows_supported();
  void set_grain_sums(GrainSums s) { grain_sums_ = s; }

  void set_motion(CavityMotion m) { motion_ = m; }
  CavityMotion motion() const { return motion_; }
  // Puts the clock at drive time t (and step index), for the start of the drive and for restore.
  void set_clock(double t, long long step) { t_ = t; step_ = step; }
  // Restores what a checkpoint holds beyond the grain and cavity state: the outer neighbour
  // lists and their bookkeeping (so that a resumed run rebuilds when the uninterrupted one
  // would), and the last force evaluation. The near lists are not saved: their skin is chosen as
  // the run goes (step), so they are refined here from the outer lists at the widest skin. The
  // forces do not depend on which non-touching pairs a list holds (ForcePasses, NeighborList).
  void restore_internals(const NeighborLists& lists, const StepForces& last, DisplacementBound moved, int rebuilds) {
    lists_ = lists;
    last_ = last;
    outer_moved_ = moved;
    rebuilds_ = rebuilds;
    refine_near_lists();
  }

  // Twin runs (engine/twins/twins.hpp): a System is copied whole (grains, cavity, lists, last forces,
  // energy account, clock; the builder holds its own copy of the geometry) and the copy is
  // stepped by the same code. This kicks the primary mass's velocity by dv at the current step
  // boundary (spring-mass mode) and returns the change as represented, z'_new - z'_old.
  double kick_primary_velocity(double dv);

  // Platform motion u(t) = U cos(wt) and u'(t).
  double u(double t) const;
  double udot(double t) const;

  // Rebuilds neighbour lists and evaluates forces at the current state (after a state change).
  void refresh();
  void rebuild_neighbors();  // outer and near lists, the near ones at the widest skin
  // One velocity-Verlet step of dt; track_energy adds the dissipation accounting.
  void step(bool track_energy);
  // The same step with the grains' second half kick left pending: the next step does it in its
  // first sweep of the arrays (one sweep instead of two, same bits), and grains() and the
  // energies do it first when called. For loops of many steps that read the grains only through
  // these accessors, never through a reference kept from before the step (the drive loop, twins).
  void step_leaving_kick(bool track_energy);

  // The kernels one at a time, at the current state (benchmarks): all forces, grain pairs only,
  // walls/cone/obstacles only, and the near-list refresh.
  void evaluate_forces();
  void evaluate_pair_forces();
  void evaluate_boundary_forces();
  void refine_near_lists() {
    refine_near_pairs(scene_.neighbor.inner_skin_m);
    refine_near_surfaces(scene_.neighbor.inner_skin_m);
  }
  // the present skins of the near pair and surface lists (each <= neighbor.inner_skin)
  double near_pair_skin() const { return near_pair_skin_; }
  double near_surface_skin() const { return near_surface_skin_; }

  // Device energy of §6: KE of M and grains, gravitational PE, elastic contact energy (J).
  double device_energy() const;
  double kinetic_energy_grains() const;
  double elastic_energy() const;
  void reset_energy_account();

  // Static equilibrium height of the cavity with the grains resting in it (spring-mass mode).
  double equilibrium_z() const;
  // The cavity's state at drive time 0 for the scene's start option (TimeConfig::start).
  CavityState initial_cavity() const;

 private:
  template <bool kEnergy> void compute_forces(const SoA3& v, const SoA3& w, double zdot);
  template <bool kEnergy> void grain_pair_forces(const SoA3& v, const SoA3& w);  // starts the sums
  std::size_t touching_pairs(const int*& pi, const int*& pj);          // pass 1: the touching near pairs
  template <bool kEnergy> void boundary_forces(const SoA3& v, const SoA3& w, double zdot);
  void finish_grain_sums();  // the sums into f and tau, if they are in pair_acc_
  // Whether block sums are added (and moved) in rows: not when blocks are asked for by name.
  bool sums_in_rows() const { return grain_sums_ != GrainSums::blocks && block_rows_supported(); }
  void collect_cavity_contacts() const;  // into cavity_ (scratch: also for elastic_energy)
  void prescribe_cavity(double t);
  DisplacementBound kick_drift(double h, double inv_m, double inv_I, double g, double zdot_drift, bool predict);
  void kick(double h, double inv_m, double inv_I, double g) const;
  void finish_kick() const;  // the grains' deferred second half kick, if one is pending
  double cavity_force(double zdot_estimate) const;
  void rebuild_outer_lists();  // the near lists are refined by the caller
  void refine_near_pairs(double skin);
  void pack_positions();  // into position_rows_
  void refine_near_surfaces(double skin);

  Scene scene_;
  CavityGeometry geo_;
  Material mat_;
  // After step_leaving_kick the grains' second half kick is pending, done in the first pass of
  // the next step or by whatever reads the grains first (finish_kick), a const read included:
  // hence mutable.
  mutable GrainState g_;
  mutable bool kick_pending_ = false;
  SoA3 v_est_, w_est_;  // predicted velocities (VelocityEstimate::predicted)
  CavityState cav_;
  NeighborBuilder builder_;
  NeighborLists lists_, near_;
  StepForces last_;
  EnergyAccount energy_;
  CavityMotion motion_ = CavityMotion::held;
  double dt_, omega_, t_ = 0;
  long long step_ = 0;
  DisplacementBound outer_moved_, near_moved_;
  double near_pair_skin_ = 0, near_surface_skin_ = 0;  // the skins the near lists were refined with
  int rebuilds_ = 0;
  long long pair_candidates_ = 0, pair_contacts_ = 0;
  std::vector<int> maybe_i_, maybe_j_;  // pass 1 of the pair loop: near pairs that may touch this step,
  std::vector<int> touch_i_, touch_j_;  // and those in contact
  std::size_t last_touching_ = 0;       // touching grain pairs of the last evaluation
  PairPass pair_pass_ = PairPass::adaptive;
  GrainSums grain_sums_ = GrainSums::adaptive;
  // The touching grain-surface contacts of this step, per surface kind in the order of Surfaces
  // (engine/surfaces/surfaces.hpp); segment_end: where each of the kinds' sums ends (the six walls, the
  // cone, the obstacles).
  struct CavityContacts {
    enum Col { kNx, kNy, kNz, kA, kK, kVx, kVy, kVz, kWx, kWy, kWz, kFx, kFy, kFz, kTx, kTy, kTz, kP, kCols };
    std::vector<int> grain;
    std::array<std::vector<double>, kCols> col;
    std::array<std::size_t, Surfaces::kSegments> segment_end{};
  };
  mutable CavityContacts cavity_;
  mutable SurfaceScratch surface_scratch_;  // the kinds' scratch columns while collecting
  // per grain: force (3), torque (3), 2 unused (pass 3); zero between evaluations. Each block on
  // its own 64-byte cache line: a block loaded or stored whole (scatter_rows_avx512) must not
  // straddle two.
  std::vector<double, CacheLineAllocator<double>> pair_acc_;
  bool sums_in_blocks_ = false;   // this evaluation's sums are in pair_acc_, not yet in f and tau (false between evaluations)
  bool forces_cleared_ = false;   // kick_drift left f and tau zero (after reading them) for this step's sums
  std::array<std::vector<double>, 8> contact_;  // per pair: F (3), torque (3), overlap, dissipation (pass 2)
  // pass 2's inputs in rows (AVX-512F, dense beds): per grain (x, v, w_x, w_y) on its own cache
  // line; per pair the columns x_i - x_j (3), v_i - v_j (3), w_i + w_j (x, y)
  std::vector<double, CacheLineAllocator<double>> pair_rows_;
  std::array<std::vector<double>, 8> geometry_;
  // the grains' positions in rows (engine/lists/pair_filter.hpp), for the distance tests of the refine
  // and of pass 1; packed by each before it reads them
  std::vector<double, CacheLineAllocator<double>> position_rows_;
  // accumulators of the force loops (per step)
  double acc_Fpart_ = 0, acc_D_ = 0, acc_overlap_ = 0;
};

// dt after the period alignment of TimeConfig (a whole number of steps per period).
double effective_dt(const Scene& scene);
long long steps_per_period(const Scene& scene);  // 0 when dt is not aligned

}  // namespace gds
