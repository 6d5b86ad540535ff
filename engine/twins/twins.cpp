#include "engine/twins/twins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "engine/system/system_state.hpp"
#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/stability.hpp"

namespace gds {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

std::vector<long long> twin_start_periods(const Scene& s) {
  std::vector<long long> out;
  const long long P = s.twins.total_pairs(), L = s.twins.periods;
  if (P <= 0) return out;
  long long p0 = first_measured_period(s), p1 = last_measured_period(s);
  // the answer stop: every twin has finished when the section first holds kAnswerPeriods points,
  // at period p0 + kAnswerPeriods - 1 (n measured periods give n + 1 points); validate_twins: L <= 67
  if (s.stop.when == StopWhen::answer) p1 = p0 + kAnswerPeriods - 1, p0 += kAnswerExactPeriods;
  const long long span = p1 - L - p0, den = std::max(P - 1, 1LL);
  // start_k = p0 + round(k span / den), in integers (round half up; span >= 0 after validation)
  for (long long k = 0; k < P; ++k) out.push_back(p0 + (2 * k * span + den) / (2 * den));
  return out;
}

bool twin_settled(const std::vector<double>& dz, const std::vector<double>& dzdot, long long n, double omega, int min_periods) {
  auto d2 = [&](long long i) { return dz[i] * dz[i] + dzdot[i] / omega * (dzdot[i] / omega); };
  const long long w = n / 4;
  double a = 0, b = 0;
  for (long long i = n - 2 * w + 1; i <= n - w; ++i) a += d2(i);
  for (long long i = n - w + 1; i <= n; ++i) b += d2(i);
  a = std::sqrt(a / static_cast<double>(w)), b = std::sqrt(b / static_cast<double>(w));
  if (!(std::min(a, b) > 0.0) || !(std::max(a, b) < kTwinFlatRatio * std::min(a, b))) return false;
  return !(b > kTwinGrownFactor * std::sqrt(d2(0))) || n >= 2LL * min_periods;
}

long long twin_settled_length(const std::vector<double>& dz, const std::vector<double>& dzdot, long long cap, double omega, int min_periods) {
  for (long long n = min_periods; n < cap; ++n)
    if (twin_settled(dz, dzdot, n, omega, min_periods)) return n;
  return cap;
}

struct TwinRuns::Twin {
  int k = 0;
  std::unique_ptr<System> sys;
  std::unique_ptr<StabilityWatch> watch;
};

TwinRuns::TwinRuns(const Scene& scene) : scene_(scene) {
  validate_twins(scene);
  if (scene.twins.pairs <= 0) throw InputError("twins.pairs", std::to_string(scene.twins.pairs), "twin runs need twins.pairs >= 1");
  spp_ = steps_per_period(scene);
  check_every_ = std::max(1, scene.checks.check_interval_steps);
  const int P = scene.twins.total_pairs(), L = scene.twins.periods;
  res_.pairs = P;
  res_.periods = L;
  res_.epsilon = scene.twins.epsilon;
  res_.ladder = scene.twins.ladder;
  res_.ladder_ratio = scene.twins.ladder_ratio;
  for (int i = 0; i < P; ++i) res_.pair_epsilon.push_back(scene.twins.pair_epsilon(i));
  res_.perturbation = kTwinPerturbation;
  res_.start_period = twin_start_periods(scene);
  res_.delta_zdot.assign(P, kNaN);
  res_.dz.assign(P, std::vector<double>(static_cast<std::size_t>(L) + 1, kNaN));
  res_.dzdot = res_.dz;
  res_.status.assign(P, "");
  if (scene.twins.stop == TwinStop::settled) {
    res_.settled_stop = true;
    res_.min_periods = scene.twins.min_periods;
    res_.periods_pair.assign(P, 0);
    rung_length_.assign(static_cast<std::size_t>(scene.twins.ladder), -1);
  }
}

TwinRuns::~TwinRuns() = default;

int TwinRuns::active_count() const { return static_cast<int>(active_.size()); }

void TwinRuns::fail(Twin& t, const std::string& why, long long step, double time) {
  res_.status[t.k] = "unstable at step " + std::to_string(step) + " (t = " + significant_text(time, 6) + " s): " + why;
  t.sys.reset();  // removed from active_ by the caller
}

long long TwinRuns::followed_length(int k, long long row) {
  if (!res_.settled_stop) return res_.periods;
  const int rung = k % res_.ladder;
  long long& len = rung_length_[static_cast<std::size_t>(rung)];
  if (len < 0 && k == rung &&
      (row >= res_.periods ||
       (row >= res_.min_periods && twin_settled(res_.dz[k], res_.dzdot[k], row, 2.0 * std::numbers::pi * scene_.drive.frequency_Hz, res_.min_periods))))
    len = row;
  return len;
}

void TwinRuns::start_twin(int k, const System& main) {
  auto t = std::make_unique<Twin>();
  t->k = k;
  t->sys = std::make_unique<System>(main);  // the whole state, neighbour lists and last forces included
  // rms(z' - mean z') over the period that just ended (Welford: no cancellation)
  const double rms = zdot_n_ > 0 ? std::sqrt(zdot_m2_ / static_cast<double>(zdot_n_)) : 0.0;
  const double applied = t->sys->kick_primary_velocity(res_.pair_epsilon[static_cast<std::size_t>(k)] * rms);
  t->watch = std::make_unique<StabilityWatch>(t->sys->scene(), *t->sys);
  res_.delta_zdot[k] = applied;
  res_.dz[k][0] = t->sys->cavity().z - main.cavity().z;
  res_.dzdot[k][0] = t->sys->cavity().zdot - main.cavity().zdot;
  active_.push_back(std::move(t));
}

void TwinRuns::after_main_step(const System& main, bool track_energy) {
  const long long n = main.step_index();
  // 1. the twins take the step the main run just took
  for (auto& t : active_) {
    t->sys->step_leaving_kick(track_energy);
    std::string why = t->watch->every_step();
    if (why.empty() && n % check_every_ == 0) why = t->watch->periodic();
    if (!why.empty()) fail(*t, why, n, t->sys->time());
  }
  // 2. the main run's z' over the current period, for the next start's delta
  const double zd = main.cavity().zdot;
  ++zdot_n_;
  const double d = zd - zdot_mean_;
  zdot_mean_ += d / static_cast<double>(zdot_n_);
  zdot_m2_ += d * (zd - zdot_mean_);

  if (n % spp_ == 0) {  // 3. a period boundary: rows, finished twins, new twins
    const long long p = n / spp_;
    for (auto& t : active_) {
      if (!t->sys) continue;
      if (const std::string why = t->watch->periodic(); !why.empty()) {  // never record an unsound state
        fail(*t, why, n, t->sys->time());
        continue;
      }
      const long long row = p - res_.start_period[t->k];
      res_.dz[t->k][row] = t->sys->cavity().z - main.cavity().z;
      res_.dzdot[t->k][row] = t->sys->cavity().zdot - main.cavity().zdot;
      if (row == followed_length(t->k, row)) {
        res_.status[t->k] = "ok";
        if (res_.settled_stop) res_.periods_pair[t->k] = row;
        t->sys.reset();
      }
    }
    while (next_ < res_.pairs && res_.start_period[next_] == p) start_twin(next_++, main);
    zdot_n_ = 0;
    zdot_mean_ = zdot_m2_ = 0;
  }
  std::erase_if(active_, [](const std::unique_ptr<Twin>& t) { return !t->sys; });
}

void TwinRuns::finish(const std::string& why) {
  for (int k = 0; k < res_.pairs; ++k)
    if (res_.status[k].empty()) res_.status[k] = why;
  active_.clear();
}

namespace {
std::vector<double> flat(const std::vector<std::vector<double>>& m) {
  std::vector<double> out;
  for (const auto& r : m) out.insert(out.end(), r.begin(), r.end());
  return out;
}
void unflat(const std::vector<double>& v, std::size_t rows, std::size_t cols, std::vector<std::vector<double>>& m) {
  if (v.size() != rows * cols) throw h5::Error("twins: row data has the wrong size");
  m.assign(rows, std::vector<double>(cols));
  for (std::size_t i = 0; i < rows; ++i) std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(i * cols), cols, m[i].begin());
}
}  // namespace

void TwinRuns::write(const h5::Group& g) const {
  const auto P = static_cast<std::size_t>(res_.pairs), cols = static_cast<std::size_t>(res_.periods) + 1;
  g.attr("pairs", static_cast<std::int64_t>(res_.pairs));
  g.attr("periods", static_cast<std::int64_t>(res_.periods));
  g.attr("next", static_cast<std::int64_t>(next_));
  g.attr("zdot_n", static_cast<std::int64_t>(zdot_n_));
  g.attr("zdot_mean", zdot_mean_);
  g.attr("zdot_m2", zdot_m2_);
  g.write("delta_zdot", res_.delta_zdot);
  g.write_matrix("dz", flat(res_.dz).data(), P, cols);
  g.write_matrix("dzdot", flat(res_.dzdot).data(), P, cols);
  g.write_strings("status", res_.status);
  if (res_.settled_stop) {
    g.write("periods_pair", std::vector<std::int64_t>(res_.periods_pair.begin(), res_.periods_pair.end()));
    g.write("rung_length", std::vector<std::int64_t>(rung_length_.begin(), rung_length_.end()));
  }
  std::vector<std::int64_t> active;
  for (const auto& t : active_) {
    active.push_back(t->k);
    write_system_state(g.create_group("pair_" + std::to_string(t->k)), *t->sys);
  }
  g.write("active", active);
}

void TwinRuns::read(const h5::Group& g) {
  if (g.attr_int("pairs") != res_.pairs || g.attr_int("periods") != res_.periods) throw h5::Error("twins: pairs or periods differ");
  const auto P = static_cast<std::size_t>(res_.pairs), cols = static_cast<std::size_t>(res_.periods) + 1;
  const std::int64_t next = g.attr_int("next");
  if (next < 0 || next > res_.pairs) throw h5::Error("twins: corrupt start index");
  TwinResults r = res_;
  r.delta_zdot = g.read_doubles("delta_zdot");
  if (r.delta_zdot.size() != P) throw h5::Error("twins: delta_zdot has the wrong size");
  std::size_t rows = 0, c = 0;
  unflat(g.read_matrix("dz", rows, c), P, cols, r.dz);
  unflat(g.read_matrix("dzdot", rows, c), P, cols, r.dzdot);
  r.status = g.read_strings("status");
  if (r.status.size() != P) throw h5::Error("twins: status has the wrong size");
  std::vector<long long> rung_length = rung_length_;
  if (res_.settled_stop) {
    const auto pp = g.read_ints("periods_pair"), rl = g.read_ints("rung_length");
    if (pp.size() != P || rl.size() != rung_length_.size()) throw h5::Error("twins: settled-stop lengths have the wrong size");
    r.periods_pair.assign(pp.begin(), pp.end());
    rung_length.assign(rl.begin(), rl.end());
  }
  std::vector<std::unique_ptr<Twin>> active;
  for (const std::int64_t k : g.read_ints("active")) {
    if (k < 0 || k >= next || !r.status[k].empty()) throw h5::Error("twins: corrupt list of active twins");
    auto t = std::make_unique<Twin>();
    t->k = static_cast<int>(k);
    t->sys = std::make_unique<System>(scene_);
    t->sys->set_motion(CavityMotion::spring_mass);
    read_system_state(g.open_group("pair_" + std::to_string(k)), *t->sys);
    t->watch = std::make_unique<StabilityWatch>(t->sys->scene(), *t->sys);
    active.push_back(std::move(t));
  }
  res_ = std::move(r);
  rung_length_ = std::move(rung_length);
  active_ = std::move(active);
  next_ = static_cast<int>(next);
  zdot_n_ = g.attr_int("zdot_n");
  zdot_mean_ = g.attr_double("zdot_mean");
  zdot_m2_ = g.attr_double("zdot_m2");
}

}  // namespace gds
