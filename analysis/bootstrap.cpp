#include "analysis/bootstrap.hpp"

#include <algorithm>
#include <cmath>

#include "engine/common/rng.hpp"

namespace gds::analysis {

double integrated_autocorrelation_time(std::span<const double> x) {
  const std::size_t n = x.size();
  if (n < 4) return 1.0;
  double m = 0.0;
  for (double v : x) m += v;
  m /= static_cast<double>(n);
  double c0 = 0.0;
  for (double v : x) c0 += (v - m) * (v - m);
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  for (std::size_t t = 1; t < n / 2; ++t) {
    double c = 0.0;
    for (std::size_t i = 0; i + t < n; ++i) c += (x[i] - m) * (x[i + t] - m);
    tau += 2.0 * c / c0;
    if (static_cast<double>(t) >= 5.0 * tau) break;  // Sokal's window
  }
  return std::max(tau, 1.0);
}

namespace {

double dispersion_of(std::span<const Point2> p, std::span<const std::size_t> idx, std::size_t k) {
  std::vector<double> ca(k, 0.0), cb(k, 0.0);
  std::vector<std::size_t> cn(k, 0);
  for (std::size_t i : idx) ca[i % k] += p[i].a, cb[i % k] += p[i].b, ++cn[i % k];
  for (std::size_t c = 0; c < k; ++c)
    if (cn[c]) ca[c] /= static_cast<double>(cn[c]), cb[c] /= static_cast<double>(cn[c]);
  double d2 = 0.0;
  for (std::size_t i : idx) {
    const double a = p[i].a - ca[i % k], b = p[i].b - cb[i % k];
    d2 += a * a + b * b;
  }
  return std::sqrt(d2 / static_cast<double>(idx.size()) / 2.0);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v.back();
}

}  // namespace

double stationary_block(double tau, std::size_t n, double block) {
  const double b = block > 0.0 ? block : std::max(2.0 * tau, std::cbrt(static_cast<double>(n)));
  return std::clamp(b, 1.0, std::max(1.0, static_cast<double>(n) / 4.0));
}

void stationary_indices(Rng& rng, std::size_t n, double b, std::vector<std::size_t>& idx) {
  idx.resize(n);
  const double pnew = 1.0 / b;
  std::size_t cur = rng.below_scaled(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) cur = rng.uniform() < pnew ? rng.below_scaled(n) : (cur + 1) % n;
    idx[i] = cur;
  }
}

DispersionEstimate dispersion_estimate(std::span<const Point2> p, std::size_t k, const BootstrapOptions& opt) {
  DispersionEstimate e;
  e.k = std::max<std::size_t>(k, 1);
  e.level = opt.level;
  const std::size_t n = p.size();
  if (n < 2 * e.k + 2) return e;
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;
  e.value = dispersion_of(p, all, e.k);

  // residual coordinates about the class centroids: their memory sets the block length
  std::vector<double> ca(e.k, 0.0), cb(e.k, 0.0), cn(e.k, 0.0);
  for (std::size_t i = 0; i < n; ++i) ca[i % e.k] += p[i].a, cb[i % e.k] += p[i].b, cn[i % e.k] += 1.0;
  std::vector<double> ra(n), rb(n), r2(n);
  for (std::size_t i = 0; i < n; ++i) {
    ra[i] = p[i].a - ca[i % e.k] / cn[i % e.k];
    rb[i] = p[i].b - cb[i % e.k] / cn[i % e.k];
    r2[i] = ra[i] * ra[i] + rb[i] * rb[i];
  }
  e.tau = std::max({integrated_autocorrelation_time(ra), integrated_autocorrelation_time(rb),
                    integrated_autocorrelation_time(r2)});
  e.n_eff = static_cast<double>(n) / e.tau;
  const double b = stationary_block(e.tau, n, opt.block);
  e.block = b;

  // Stationary bootstrap: start a new block (uniform start) with probability 1/b, else continue
  // the current one (wrapping around the end of the section).
  auto rng = Rng::from_seed(opt.seed ^ (0x9e3779b97f4a7c15ULL * e.k));
  std::vector<double> reps;
  reps.reserve(opt.replicates);
  std::vector<std::size_t> idx(n);
  for (std::size_t r = 0; r < opt.replicates; ++r) {
    stationary_indices(rng, n, b, idx);
    reps.push_back(dispersion_of(p, idx, e.k));
  }
  e.replicates = reps.size();
  // The centroids absorb the slow part of correlated scatter: E[D^2] = D_pop^2 (1 - tau/n) for
  // a stationary sequence (tau of the coordinates). corrected = D / sqrt(1 - tau/n), with tau/n
  // capped at 0.75 (beyond it the run is too short to say anything and the interval shows it).
  const double taux = std::max(integrated_autocorrelation_time(ra), integrated_autocorrelation_time(rb));
  const double frac = std::min(taux / static_cast<double>(n), 0.75);
  const double c = 1.0 / std::sqrt(1.0 - frac);
  e.corrected = e.value * c;
  if (!reps.empty()) {
    const double a = 0.5 * (1.0 - opt.level);
    const double med = quantile(reps, 0.5);
    e.boot_lo = quantile(reps, a);
    e.boot_hi = quantile(reps, 1.0 - a);
    // interval for the population dispersion: the bootstrap's relative spread about its median,
    // carried over to the bias-corrected value
    e.lo = med > 0 ? e.corrected * e.boot_lo / med : e.corrected;
    e.hi = med > 0 ? e.corrected * e.boot_hi / med : e.corrected;
  }
  // asymptotic interval from the effective sample of the squared residuals
  {
    double m = 0, v = 0;
    for (double x : r2) m += x;
    m /= static_cast<double>(n);
    for (double x : r2) v += (x - m) * (x - m);
    v /= static_cast<double>(n - 1);
    const double tau2 = integrated_autocorrelation_time(r2);
    const double se = std::sqrt(v * tau2 / static_cast<double>(n)) * c * c / 2.0;  // of D^2 (per coordinate: /2)
    const double z = opt.level >= 0.95 ? 1.96 : opt.level >= 0.9 ? 1.645 : 1.0;
    const double D2 = e.corrected * e.corrected;
    e.asym_lo = std::sqrt(std::max(D2 - z * se, 0.0));
    e.asym_hi = std::sqrt(D2 + z * se);
  }
  return e;
}

}  // namespace gds::analysis
