#include "analysis/twins.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "engine/twins/twins.hpp"  // kTwinFlatRatio, kTwinGrownFactor: the settled stop tests what this reads

namespace gds::analysis {

static_assert(TwinOptions{}.growth_factor == kTwinGrownFactor, "the settled stop's 'grown' is the analysis's growth");

const char* to_string(TwinBehaviour b) {
  switch (b) {
    case TwinBehaviour::none: return "none";
    case TwinBehaviour::decay: return "decay";
    case TwinBehaviour::exponential_growth: return "exponential_growth";
    case TwinBehaviour::diffusive_growth: return "diffusive_growth";
    case TwinBehaviour::fast_growth: return "fast_growth";
    case TwinBehaviour::neutral: return "neutral";
  }
  return "?";
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// First time (periods, interpolated linearly in ln d between samples) at which d reaches delta;
// NaN if never.
double crossing_time(const std::vector<double>& d, double delta) {
  if (d.empty()) return NAN;
  if (d[0] >= delta) return 0.0;
  for (std::size_t n = 1; n < d.size(); ++n) {
    if (d[n] >= delta) {
      const double a = std::log(std::max(d[n - 1], 1e-300)), b = std::log(d[n]);
      const double f = b > a ? (std::log(delta) - a) / (b - a) : 1.0;
      return static_cast<double>(n - 1) + std::clamp(f, 0.0, 1.0);
    }
  }
  return NAN;
}

// The same for a falling curve: first time d drops to delta.
double crossing_time_down(const std::vector<double>& d, double delta) {
  if (d.empty()) return NAN;
  if (d[0] <= delta) return 0.0;
  for (std::size_t n = 1; n < d.size(); ++n) {
    if (d[n] <= delta) {
      const double a = std::log(d[n - 1]), b = std::log(std::max(d[n], 1e-300));
      const double f = b < a ? (a - std::log(delta)) / (a - b) : 1.0;
      return static_cast<double>(n - 1) + std::clamp(f, 0.0, 1.0);
    }
  }
  return NAN;
}

// Least-squares slope and intercept of y against x.
std::pair<double, double> line_fit(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  const double den = n * sxx - sx * sx;
  if (!(std::abs(den) > 0)) return {NAN, NAN};
  const double s = (n * sxy - sx * sy) / den;
  return {s, (sy - s * sx) / n};
}

}  // namespace

namespace {
// The rung's rows up to the shortest pair length (the engine gives a rung's pairs one length).
void cut_to_followed(TwinData& r) {
  if (r.periods_pair.size() != r.pairs || r.pairs == 0) return;
  const std::size_t L = std::min(r.periods, *std::min_element(r.periods_pair.begin(), r.periods_pair.end()));
  r.periods = L;
  for (auto* rows : {&r.dz, &r.dzdot})
    for (auto& row : *rows)
      if (row.size() > L + 1) row.resize(L + 1);
}
}  // namespace

std::vector<TwinData> twin_rungs(const TwinData& t) {
  std::vector<double> eps(t.epsilon_pair);
  std::sort(eps.begin(), eps.end(), std::greater<>());
  eps.erase(std::unique(eps.begin(), eps.end()), eps.end());
  if (t.epsilon_pair.size() != t.pairs || eps.size() <= 1) {
    TwinData one = t;
    cut_to_followed(one);
    return {one};
  }
  std::vector<TwinData> out;
  for (const double e : eps) {
    TwinData r;
    r.periods = t.periods;
    r.epsilon = e;
    r.perturbation = t.perturbation;
    const bool followed = t.periods_pair.size() == t.pairs;
    for (std::size_t p = 0; p < t.pairs; ++p) {
      if (t.epsilon_pair[p] != e) continue;
      ++r.pairs;
      if (p < t.start_period.size()) r.start_period.push_back(t.start_period[p]);
      if (p < t.delta_zdot.size()) r.delta_zdot.push_back(t.delta_zdot[p]);
      if (p < t.dz.size()) r.dz.push_back(t.dz[p]);
      if (p < t.dzdot.size()) r.dzdot.push_back(t.dzdot[p]);
      if (p < t.status.size()) r.status.push_back(t.status[p]);
      if (followed) r.periods_pair.push_back(t.periods_pair[p]);
      r.epsilon_pair.push_back(e);
    }
    cut_to_followed(r);
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

// The steps of analyse_twins, in its order.

// Each pair's separation curve d_p(n) = |(dz / sz, dz' / szd)| over n = 0..L (NaN rows for a
// pair without data); returns the usable pairs: status ok, finite, and d_p(0) > 0.
std::vector<std::size_t> separation_curves(const TwinData& t, double sz, double szd, TwinResult& r) {
  const std::size_t L = t.periods;
  std::vector<std::size_t> ok;
  r.d.resize(t.pairs);
  for (std::size_t p = 0; p < t.pairs; ++p) {
    const bool rows = p < t.dz.size() && p < t.dzdot.size() && t.dz[p].size() >= L + 1 && t.dzdot[p].size() >= L + 1;
    r.d[p].assign(L + 1, NAN);
    if (!rows) continue;
    bool finite = true;
    for (std::size_t n = 0; n <= L; ++n) {
      const double a = t.dz[p][n] / sz, b = t.dzdot[p][n] / szd;
      r.d[p][n] = std::sqrt(a * a + b * b);
      finite = finite && std::isfinite(r.d[p][n]);
    }
    const bool status_ok = p >= t.status.size() || t.status[p] == "ok";
    if (status_ok && finite && r.d[p][0] > 0.0) ok.push_back(p);
  }
  return ok;
}

// RMS over the pairs: for twins that have become independent draws of a cloud of dispersion D
// the mean square separation is exactly 4 D^2 (a median would give ~0.83 x 2 D for a Gaussian)
void rms_curve(const std::vector<std::size_t>& ok, std::size_t L, TwinResult& r) {
  r.curve.resize(L + 1);
  for (std::size_t n = 0; n <= L; ++n) {
    double s2 = 0.0;
    for (std::size_t p : ok) s2 += r.d[p][n] * r.d[p][n];
    r.curve[n] = std::sqrt(s2 / static_cast<double>(ok.size()));
  }
  r.d0 = r.curve[0];
}

// The plateau: the RMS of the curve over the last third, flat when its two halves' medians are
// within 1.5x; returns the mean over the pairs of log(plateau / start) (the significance of a
// change: plateau_se is its standard error).
double measure_plateau(const std::vector<std::size_t>& ok, std::size_t L, TwinResult& r) {
  const std::size_t a = L - L / 3;
  const std::size_t mid = a + (L - a) / 2;
  {
    double s2 = 0.0;
    for (std::size_t n = a; n <= L; ++n) s2 += r.curve[n] * r.curve[n];
    r.plateau = std::sqrt(s2 / static_cast<double>(L + 1 - a));
  }
  {
    const double h1 = median(std::vector<double>(r.curve.begin() + static_cast<std::ptrdiff_t>(a),
                                                 r.curve.begin() + static_cast<std::ptrdiff_t>(mid)));
    const double h2 = median(std::vector<double>(r.curve.begin() + static_cast<std::ptrdiff_t>(mid), r.curve.end()));
    r.plateau_flat = h1 > 0 && h2 > 0 && std::abs(std::log(h2 / h1)) < std::log(kTwinFlatRatio);
  }
  std::vector<double> q;
  for (std::size_t p : ok) {
    double pp = 0.0;  // RMS over the last third, as the plateau
    for (std::size_t n = a; n <= L; ++n) pp += r.d[p][n] * r.d[p][n];
    pp = std::sqrt(pp / static_cast<double>(L + 1 - a));
    q.push_back(std::log(std::max(pp, 1e-300) / r.d[p][0]));
  }
  double qm = 0, qv = 0;
  for (double v : q) qm += v;
  qm /= static_cast<double>(q.size());
  for (double v : q) qv += (v - qm) * (v - qm);
  r.plateau_se = std::sqrt(qv / static_cast<double>(q.size() - 1) / static_cast<double>(q.size()));
  return qm;
}

// The plateau against the section's spread 2 D1, and the period the curve first reaches 80 % of it.
void measure_saturation(double D1, std::size_t L, TwinResult& r) {
  r.saturation_of_attractor = r.plateau / 2.0;
  if (D1 > 0.0) r.saturation = r.plateau / (2.0 * D1);
  for (std::size_t n = 0; n <= L; ++n)
    if (r.curve[n] >= 0.8 * r.plateau) {
      r.saturation_period = static_cast<double>(n);
      break;
    }
}

// Per-pair minima: a stable mean cycle first damps the kick (the curve dips), then the many-body
// dynamics may drive the twins apart again. Sets the dip (their median) and returns each pair's
// period of its minimum.
std::vector<std::size_t> pair_minima(const std::vector<std::size_t>& ok, std::size_t pairs, std::size_t L, TwinResult& r) {
  std::vector<double> mins;
  std::vector<std::size_t> tmin(pairs, 0);
  for (std::size_t p : ok) {
    std::size_t im = 0;
    for (std::size_t n = 1; n <= L; ++n)
      if (r.d[p][n] < r.d[p][im]) im = n;
    tmin[p] = im;
    mins.push_back(r.d[p][im]);
  }
  r.dip = median(mins);
  return tmin;
}

// Floquet multiplier from the initial decay: ln curve over n = 0..n_min, above 1.5 x the
// plateau when the curve settles onto it from above (below it, plateau and decay mix), all of
// it when the curve dips below half the plateau (the twins regrow later).
void floquet_multiplier(std::size_t L, TwinResult& r) {
  std::size_t n_min = 0;
  for (std::size_t n = 1; n <= L; ++n)
    if (r.curve[n] < r.curve[n_min]) n_min = n;
  if (n_min >= 1 && r.curve[n_min] < r.d0) {
    const bool dips_below = r.curve[n_min] < 0.5 * r.plateau;
    std::vector<double> xs, ys;
    for (std::size_t n = 0; n <= n_min; ++n) {
      if (!dips_below && !(r.curve[n] > 1.5 * r.plateau)) break;
      if (!(r.curve[n] > 0.0)) break;
      xs.push_back(static_cast<double>(n));
      ys.push_back(std::log(r.curve[n]));
      r.decay_fit_last = n;
    }
    if (xs.size() >= 2) r.multiplier = std::exp(line_fit(xs, ys).first);
  }
}

// The FSLE's mean lambda over its scales and the slope of ln |lambda| against ln delta.
void fsle_fit(TwinResult& r) {
  if (!r.fsle.empty()) {
    double m = 0;
    for (const auto& sc : r.fsle) m += sc.lambda;
    r.fsle_lambda = m / static_cast<double>(r.fsle.size());
  }
  if (r.fsle.size() >= 2) {
    std::vector<double> xs, ys;
    for (const auto& sc : r.fsle) xs.push_back(std::log(sc.delta)), ys.push_back(std::log(std::abs(sc.lambda)));
    r.fsle_slope = line_fit(xs, ys).first;
  }
}

// Twins that decay: the floor (half the plateau, an upper bound while still decaying) and the
// FSLE of the decay, the time to shrink by fsle_ratio from each scale d0 / ratio^j down to 1.5 x
// the plateau (scales that `need` pairs cross). Returns the description.
std::string analyse_decay(const std::vector<std::size_t>& ok, std::size_t need, std::size_t L, const TwinOptions& opt, TwinResult& r) {
  const double lr = std::log(opt.fsle_ratio);
  r.behaviour = TwinBehaviour::decay;
  if (r.plateau_flat) {
    r.floor = r.plateau / 2.0;
  } else {
    r.floor = r.curve[L] / 2.0;
    r.floor_upper_bound = true;
  }
  const double lowest = std::max(1.5 * r.plateau, r.dip);
  for (double delta = r.d0 / opt.fsle_ratio; delta / opt.fsle_ratio >= lowest; delta /= opt.fsle_ratio) {
    double sum = 0.0;
    std::size_t cnt = 0;
    for (std::size_t p : ok) {
      const double t1 = crossing_time_down(r.d[p], delta), t2 = crossing_time_down(r.d[p], delta / opt.fsle_ratio);
      if (std::isfinite(t1) && std::isfinite(t2) && t2 > t1) sum += t2 - t1, ++cnt;
    }
    if (cnt < need) break;
    r.fsle.push_back({delta, -lr / (sum / static_cast<double>(cnt)), sum / static_cast<double>(cnt), cnt});
  }
  fsle_fit(r);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "decay: d0 %.3g -> plateau %.3g (%s, dip %.3g), multiplier %.3g/period over n=0..%zu, floor %s%.3g",
                r.d0, r.plateau, r.plateau_flat ? "flat" : "still decaying", r.dip, r.multiplier, r.decay_fit_last,
                r.floor_upper_bound ? "<= " : "", r.floor);
  return buf;
}

// Twins that grow: the FSLE over the scales from just above the dip (or the start) up to the
// plateau, each pair's crossing times taken after its own minimum (`tmin`); exponential or
// diffusive by the FSLE's slope when resolved (two scales over min_growth_periods), else fast.
// Returns the description.
std::string analyse_growth(const std::vector<std::size_t>& ok, const std::vector<std::size_t>& tmin, std::size_t need, const TwinOptions& opt,
                           TwinResult& r) {
  const double lr = std::log(opt.fsle_ratio);
  double sat_time = 0.0;
  for (double delta = std::min(r.dip, r.d0) * opt.fsle_ratio; delta * opt.fsle_ratio <= r.plateau * (1.0 + 1e-12);
       delta *= opt.fsle_ratio) {
    double sum = 0.0;
    std::size_t cnt = 0;
    for (std::size_t p : ok) {
      const std::vector<double> tail(r.d[p].begin() + static_cast<std::ptrdiff_t>(tmin[p]), r.d[p].end());
      const double t1 = crossing_time(tail, delta), t2 = crossing_time(tail, delta * opt.fsle_ratio);
      if (std::isfinite(t1) && std::isfinite(t2) && t2 > t1) sum += t2 - t1, ++cnt;
    }
    if (cnt < need) break;
    r.fsle.push_back({delta, lr / (sum / static_cast<double>(cnt)), sum / static_cast<double>(cnt), cnt});
    sat_time += sum / static_cast<double>(cnt);
  }
  fsle_fit(r);
  r.growth_periods = sat_time;
  const bool resolved = r.fsle.size() >= 2 && sat_time >= opt.min_growth_periods;
  if (!resolved)
    r.behaviour = TwinBehaviour::fast_growth;
  else
    r.behaviour = r.fsle_slope > opt.diffusive_slope ? TwinBehaviour::exponential_growth : TwinBehaviour::diffusive_growth;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: d0 %.3g (dip %.3g) -> plateau %.3g (80 %% at period %.0f), FSLE %zu scales over %.1f periods, "
                "lambda %.3g/period, slope %.2f, initial multiplier %.3g",
                to_string(r.behaviour), r.d0, r.dip, r.plateau, r.saturation_period, r.fsle.size(), sat_time, r.fsle_lambda,
                r.fsle_slope, r.multiplier);
  return buf;
}

}  // namespace

TwinResult analyse_twins(const TwinData& t, double sz, double szd, double D1, const TwinOptions& opt) {
  TwinResult r;
  r.periods = t.periods;
  const std::size_t L = t.periods;
  if (t.pairs == 0 || !(sz > 0.0) || !(szd > 0.0)) {
    r.description = t.pairs == 0 ? "no twins" : "no attractor scale to normalise the twins";
    return r;
  }
  const std::vector<std::size_t> ok = separation_curves(t, sz, szd, r);
  r.pairs_ok = ok.size();
  if (r.pairs_ok < opt.min_pairs || L < opt.min_periods) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%zu usable pairs of %zu periods (need %zu pairs, %zu periods)", r.pairs_ok, L,
                  opt.min_pairs, opt.min_periods);
    r.description = buf;
    return r;
  }
  rms_curve(ok, L, r);
  const double qm = measure_plateau(ok, L, r);
  measure_saturation(D1, L, r);
  const std::vector<std::size_t> tmin = pair_minima(ok, t.pairs, L, r);
  floquet_multiplier(L, r);

  // a significant change of the plateau from the start, and for growth a factor growth_factor
  const bool decays = qm < -opt.significance * r.plateau_se && r.plateau < r.d0;
  const bool grows = qm > opt.significance * r.plateau_se && r.plateau >= opt.growth_factor * r.d0;
  const std::size_t need = std::max<std::size_t>(opt.min_pairs, (ok.size() + 1) / 2);
  if (decays) {
    r.description = analyse_decay(ok, need, L, opt, r);
  } else if (grows) {
    r.description = analyse_growth(ok, tmin, need, opt, r);
  } else {
    r.behaviour = TwinBehaviour::neutral;
    char buf[400];
    std::snprintf(buf, sizeof buf, "neutral: d0 %.3g, plateau %.3g (log ratio %.2f +- %.2f; growth needs x%.2g, decay < x1)",
                  r.d0, r.plateau, qm, r.plateau_se, opt.growth_factor);
    r.description = buf;
  }
  return r;
}

}  // namespace gds::analysis
