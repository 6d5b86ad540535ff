#include "analysis/lyapunov.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "analysis/spectrum.hpp"

namespace gds::analysis {

namespace {

void linear_fit(std::span<const double> y, std::size_t a, std::size_t b, double dt, double& slope, double& r2) {
  const auto n = static_cast<double>(b - a + 1);
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = a; i <= b; ++i) {
    const double x = static_cast<double>(i) * dt;
    sx += x, sy += y[i], sxx += x * x, sxy += x * y[i], syy += y[i] * y[i];
  }
  const double cxx = sxx - sx * sx / n, cxy = sxy - sx * sy / n, cyy = syy - sy * sy / n;
  slope = cxx > 0 ? cxy / cxx : 0.0;
  r2 = (cxx > 0 && cyy > 0) ? cxy * cxy / (cxx * cyy) : 0.0;
}

std::size_t mean_period_samples(std::span<const double> x) {
  if (x.size() < 16) return 1;
  const PowerSpectrum s = power_spectrum(x, 1.0, Window::hann, true);
  double pw = 0.0, fw = 0.0;
  for (std::size_t k = 1; k < s.power.size(); ++k) pw += s.power[k], fw += s.power[k] * s.frequency[k];
  if (!(pw > 0.0) || !(fw > 0.0)) return 1;
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(pw / fw)));
}

LyapunovResult rosenstein_core(std::span<const double> X, std::size_t n, std::size_t dim,
                               std::size_t theiler, const RosensteinOptions& opt) {
  LyapunovResult r;
  r.theiler = theiler;
  const std::size_t steps = opt.max_steps;
  r.divergence.assign(steps + 1, 0.0);
  if (n < steps + 2 * theiler + 10) return r;
  const std::size_t m = n - steps;  // reference states whose whole future is available
  std::vector<std::size_t> nn(m, m);
  for (std::size_t i = 0; i < m; ++i) {
    double best = std::numeric_limits<double>::infinity();
    const double* xi = &X[i * dim];
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t gap = i > j ? i - j : j - i;
      if (gap <= theiler) continue;
      const double* xj = &X[j * dim];
      double d = 0.0;
      for (std::size_t c = 0; c < dim; ++c) d += (xi[c] - xj[c]) * (xi[c] - xj[c]);
      if (d < best && d > 0.0) best = d, nn[i] = j;
    }
  }
  std::vector<double> sum(steps + 1, 0.0);
  std::vector<std::size_t> cnt(steps + 1, 0);
  for (std::size_t i = 0; i < m; ++i) {
    if (nn[i] == m) continue;
    ++r.pairs;
    for (std::size_t s = 0; s <= steps; ++s) {
      const double* a = &X[(i + s) * dim];
      const double* b = &X[(nn[i] + s) * dim];
      double d = 0.0;
      for (std::size_t c = 0; c < dim; ++c) d += (a[c] - b[c]) * (a[c] - b[c]);
      if (d > 0.0) sum[s] += 0.5 * std::log(d), ++cnt[s];
    }
  }
  for (std::size_t s = 0; s <= steps; ++s) r.divergence[s] = cnt[s] ? sum[s] / static_cast<double>(cnt[s]) : 0.0;
  if (r.pairs < 10) return r;
  std::size_t a = opt.fit_first, b = opt.fit_last;
  if (b == 0) detect_scaling_region(r.divergence, a, b);
  b = std::min(b, steps);
  if (b <= a) return r;
  r.fit_first = a;
  r.fit_last = b;
  linear_fit(r.divergence, a, b, opt.dt, r.exponent, r.fit_r2);
  r.ok = true;
  return r;
}

}  // namespace

// Automatic scaling region. y rises from y(0) (the mean log nearest-neighbour distance) towards a
// plateau (log attractor size). Let D = max(y) - y(0). The scaling region is where y lies between
// y(0) + 0.1 D and y(0) + 0.7 D: this skips the first, fast re-orientation steps and stops before
// the curve bends into saturation. If that leaves fewer than 3 points (very short growth, e.g.
// noise, whose divergence jumps to the plateau in one step), the first three steps are used.
void detect_scaling_region(std::span<const double> y, std::size_t& first, std::size_t& last) {
  const std::size_t n = y.size();
  first = 0;
  last = std::min<std::size_t>(2, n - 1);
  if (n < 4) return;
  const std::size_t imax = static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin());
  const double D = y[imax] - y[0];
  if (!(D > 0.0)) return;
  const double lo = y[0] + 0.1 * D, hi = y[0] + 0.7 * D;
  std::size_t a = 0;
  while (a < imax && y[a] < lo) ++a;
  if (a > 0 && (y[a] - lo) > (lo - y[a - 1])) --a;  // the nearer of the two samples around lo
  std::size_t b = a;
  while (b + 1 <= imax && y[b + 1] <= hi) ++b;
  if (b < a + 2) return;
  first = a;
  last = b;
}

LyapunovResult rosenstein(std::span<const double> x, const RosensteinOptions& opt) {
  if (opt.dimension == 0 || opt.delay == 0) throw std::invalid_argument("rosenstein: dimension and delay must be >= 1");
  const std::size_t span = (opt.dimension - 1) * opt.delay;
  if (x.size() <= span) return {};
  const std::size_t n = x.size() - span;
  std::vector<double> X(n * opt.dimension);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < opt.dimension; ++c) X[i * opt.dimension + c] = x[i + c * opt.delay];
  const std::size_t theiler = opt.theiler ? opt.theiler : mean_period_samples(x);
  return rosenstein_core(X, n, opt.dimension, theiler, opt);
}

LyapunovResult rosenstein_states(std::span<const double> states, std::size_t dim, const RosensteinOptions& opt) {
  if (dim == 0 || states.size() % dim) throw std::invalid_argument("rosenstein_states: size not a multiple of dim");
  return rosenstein_core(states, states.size() / dim, dim, opt.theiler ? opt.theiler : 1, opt);
}

BenettinResult benettin_exponent(std::span<const double> d, double d0, double tau, std::size_t skip) {
  if (!(d0 > 0.0) || !(tau > 0.0)) throw std::invalid_argument("benettin_exponent: d0 and tau must be > 0");
  BenettinResult r;
  if (d.size() <= skip) return r;
  const std::size_t n = d.size() - skip;
  std::vector<double> l(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(d[skip + k] > 0.0)) throw std::invalid_argument("benettin_exponent: separations must be > 0");
    l[k] = std::log(d[skip + k] / d0) / tau;
  }
  r.intervals = n;
  r.exponent = std::accumulate(l.begin(), l.end(), 0.0) / static_cast<double>(n);
  if (n >= 10) {
    const std::size_t B = 10, len = n / B;
    double s = 0.0, s2 = 0.0;
    for (std::size_t b = 0; b < B; ++b) {
      const double m = std::accumulate(l.begin() + static_cast<std::ptrdiff_t>(b * len),
                                       l.begin() + static_cast<std::ptrdiff_t>((b + 1) * len), 0.0) / static_cast<double>(len);
      s += m, s2 += m * m;
    }
    const double mb = s / B;
    const double var = std::max(0.0, s2 / B - mb * mb) * B / (B - 1);
    r.standard_error = std::sqrt(var / B);
  }
  return r;
}

}  // namespace gds::analysis
