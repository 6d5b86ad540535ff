#pragma once
// Twin runs for the chaos verdict (issue 12, item 2). After the transient the run is continued by
// copies of the System started from the main run's state at chosen periods, each perturbed at a
// macroscopic scale, and the stroboscopic separation of the primary mass between copy and main run
// is recorded over the following periods: a stable cycle draws the twin back to the grain-jitter
// level, a chaotic response carries it to the attractor's scale.
//
// - Start periods: the measured periods are p0..p1 (first_measured_period, last_measured_period);
//   twin k = 0..P-1 starts at start_k = p0 + round(k (p1 - L - p0) / max(P - 1, 1)) (round half
//   up), so that start_k + L <= p1. Twins may overlap in time. With stop.when = "answer" the
//   window is p0 + kAnswerExactPeriods .. p0 + kAnswerPeriods - 1 instead (engine/scene/scene.hpp).
// - Perturbation, at t = start_k T (drive phase 0, a step boundary since dt is aligned): the twin
//   is a whole copy of the main System with z' += delta, delta = epsilon_k * rms(z' - mean z') of
//   the main run over the one whole period before (its z' after each of the period's steps);
//   epsilon_k = epsilon / ladder_ratio^(k mod ladder) (TwinsConfig::pair_epsilon; P = pairs x ladder);
//   System::kick_primary_velocity says how the last force evaluation follows the kick.
// - Each twin takes the main run's steps in lockstep (same dt, the same code) for L periods; at each
//   period boundary (start_k + n) T, n = 0..L, dz = z_twin - z_main and dzdot = z'_twin - z'_main
//   are recorded. Row n = 0 is (0, delta) exactly (delta as applied: z'_twin - z'_main).
// - Settled stop (twins.stop = "settled"; "fixed": every twin L periods): L is a cap. Pair r
//   (r < ladder, the first and earliest pair of rung r) decides its rung's length L_r: the first
//   n >= min_periods at which its separation d_n = sqrt(dz_n^2 + (dzdot_n / omega)^2) (omega = 2 pi f:
//   displacement and velocity on one scale; only ratios of d are used) is flat: with w = n / 4
//   and A, B the RMS of d over rows n-2w+1..n-w and n-w+1..n, max(A, B) < kTwinFlatRatio min(A, B);
//   a separation that has grown (B > kTwinGrownFactor d_0) must also have n >= 2 min_periods, as
//   growth from a small kick may pause on the way up (tests/engine/twins/test_twins.cpp). No flat
//   plateau by n = L: L_r = L. Every pair of rung r is followed L_r periods (its later pairs start
//   later, so none is past L_r when it is set); rows after L_r stay NaN.
// - A twin that goes numerically unstable (the main run's checks: non-finite state, a grain outside
//   the cavity, an overlap above checks.max_overlap_fraction, energy created) leaves the main run
//   alone: its remaining rows are NaN and its status says why.
// - The main run never reads a twin: its results are bit-identical with twins on or off.
// - The kick goes to the primary mass alone. At low drive the resting grains take their share of
//   its momentum within the bed's contact time (~0.1 ms), so the rigid device's free oscillation
//   starts from (0, M delta / (M + m_p)) (tests/engine/twins/test_twins.cpp, low drive).
//
// Run file (engine/output/run_output.cpp), group /twins, only when twins.pairs > 0:
//   attributes  pairs (int64 P), periods (int64 L), epsilon (double), perturbation (string,
//               kTwinPerturbation); with a ladder also ladder (int64), ladder_ratio (double) and
//               the dataset epsilon_pair [P] double
//   datasets    start_period [P] int64, delta_zdot [P] double (m s-1), dz [P][L+1] double (m),
//               dzdot [P][L+1] double (m s-1), status [P] fixed-length strings ("ok" or the reason)
//   settled stop only: attributes stop ("settled"), min_periods (int64); dataset periods_pair [P]
//               int64 (the periods pair p was followed; 0 if it did not finish)
// A twin's status is "ok" when it was followed for all L (settled stop: L_r) periods; otherwise "unstable at step N
// (t = ... s): <reason>" or why the main run ended before it finished ("not completed: ...",
// "pending: the run was interrupted ...", "not run: settling failed").
#include <memory>
#include <string>
#include <vector>

#include "engine/output/h5.hpp"
#include "engine/scene/scene.hpp"
#include "engine/system/system.hpp"

namespace gds {

inline constexpr double kTwinFlatRatio = 1.5;   // a flat plateau, here and in the analysis (analysis/twins.cpp)
inline constexpr double kTwinGrownFactor = 2.0;  // grown: = TwinOptions::growth_factor (asserted there)
inline constexpr const char* kTwinPerturbation = "primary-mass velocity z' += epsilon * rms(z' - mean) of the preceding period";

// What the twin runs measured (RunResult::twins; the run file's /twins group has the same content).
struct TwinResults {
  int pairs = 0;    // P = twins.pairs x twins.ladder (0: twins off, the rest empty)
  int periods = 0;  // L, periods each twin is followed
  double epsilon = 0;
  int ladder = 1;            // rungs (scene twins.ladder); pair i is on rung i % ladder
  double ladder_ratio = 4;
  std::vector<double> pair_epsilon;  // [P] each pair's epsilon (epsilon / ladder_ratio^rung)
  std::string perturbation;
  std::vector<long long> start_period;         // [P] drive period index of each start
  std::vector<double> delta_zdot;              // [P] the kick applied, m/s (NaN: never started)
  std::vector<std::vector<double>> dz, dzdot;  // [P][L+1] at t = (start + n) T: m, m/s (NaN: not reached)
  std::vector<std::string> status;             // [P] "ok", or why the twin did not follow all L periods
  bool settled_stop = false;                   // twins.stop = "settled"
  int min_periods = 0;
  std::vector<long long> periods_pair;         // [P] periods followed (settled stop; 0: not finished)
};

// The settled stop's test on one pair's rows 0..n (see above); n >= min_periods.
bool twin_settled(const std::vector<double>& dz, const std::vector<double>& dzdot, long long n, double omega, int min_periods);
// The length a rung is followed when `dz`, `dzdot` (rows 0..cap) are its first pair's: the first
// n in min_periods..cap-1 that passes twin_settled, else cap (what TwinRuns finds period by period).
long long twin_settled_length(const std::vector<double>& dz, const std::vector<double>& dzdot, long long cap, double omega, int min_periods);

// The start periods of scene.twins (empty when pairs = 0); the scene must pass validate_twins.
std::vector<long long> twin_start_periods(const Scene& scene);

class StabilityWatch;

class TwinRuns {
 public:
  // Throws InputError if the scene cannot hold its twins (validate_twins).
  explicit TwinRuns(const Scene& scene);
  ~TwinRuns();
  TwinRuns(const TwinRuns&) = delete;
  TwinRuns& operator=(const TwinRuns&) = delete;

  // Called after each driven step of the main run (and after its recorder): advances the active
  // twins by the same step, records their rows at period boundaries, starts the twins due.
  void after_main_step(const System& main, bool track_energy);
  // The main run has ended: every pair that did not finish gets `why` as its status (its missing
  // rows stay NaN) and the twins' Systems are released.
  void finish(const std::string& why);

  const TwinResults& results() const { return res_; }
  int active_count() const;

  // Checkpoints: everything that evolves (the rows so far, the z' statistics of the current
  // period, each active twin's whole System under pair_<k>).
  void write(const h5::Group& group) const;
  void read(const h5::Group& group);  // throws h5::Error

 private:
  struct Twin;
  void start_twin(int k, const System& main);
  void fail(Twin& t, const std::string& why, long long step, double time);
  long long followed_length(int k, long long row);  // the length pair k is followed (-1: not yet known)

  const Scene scene_;  // a copy: restored twins are built from it
  long long spp_ = 0, check_every_ = 1;
  TwinResults res_;
  int next_ = 0;  // next pair to start
  std::vector<long long> rung_length_;  // settled stop: L_r of each rung (-1: not yet known)
  std::vector<std::unique_ptr<Twin>> active_;
  // Welford's running mean and sum of squared deviations of the main run's z' over the current period
  long long zdot_n_ = 0;
  double zdot_mean_ = 0, zdot_m2_ = 0;
};

}  // namespace gds
