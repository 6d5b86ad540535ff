#include "analysis/determinism.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/common/rng.hpp"

namespace gds::analysis {

double prediction_error(std::span<const Point2> p, std::size_t step, std::size_t modulus,
                        std::size_t theiler, Predict what) {
  const double wa = what == Predict::both ? 1.0 : 0.0;
  const std::size_t n = p.size();
  if (step == 0 || modulus == 0 || n <= step + 8) return 1.0;
  double ma = 0.0, mb = 0.0;
  for (const auto& q : p) ma += q.a, mb += q.b;
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double var = 0.0;
  for (const auto& q : p) var += wa * (q.a - ma) * (q.a - ma) + (q.b - mb) * (q.b - mb);
  var /= static_cast<double>(n) * (1.0 + wa);  // per predicted coordinate
  if (!(var > 0.0)) return 1.0;

  const std::size_t m = n - step;  // states that have a successor
  double err = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < m; ++i) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t bj = m;
    for (std::size_t j = i % modulus; j < m; j += modulus) {
      const std::size_t gap = i > j ? i - j : j - i;
      if (gap <= theiler) continue;
      const double da = p[i].a - p[j].a, db = p[i].b - p[j].b;
      const double d = da * da + db * db;
      if (d < best) best = d, bj = j;
    }
    if (bj == m) continue;
    const double ea = p[i + step].a - p[bj + step].a, eb = p[i + step].b - p[bj + step].b;
    err += wa * ea * ea + eb * eb;
    ++count;
  }
  if (count < 8) return 1.0;
  return std::sqrt(err / static_cast<double>(count) / ((1.0 + wa) * 2.0 * var));
}

std::vector<Point2> delay_pairs(std::span<const double> x, double scale) {
  std::vector<Point2> p;
  if (x.size() < 2) return p;
  p.reserve(x.size() - 1);
  for (std::size_t i = 0; i + 1 < x.size(); ++i) p.push_back({x[i] / scale, x[i + 1] / scale});
  return p;
}

namespace {
template <class T>
void shuffle(std::vector<T>& s, Rng& rng) {
  for (std::size_t i = s.size(); i > 1; --i) std::swap(s[i - 1], s[rng.below_scaled(i)]);
}

DeterminismResult finish(double error, std::span<const double> surrogate_errors, double max_ratio) {
  DeterminismResult r;
  r.error = error;
  double sum = 0.0, mn = std::numeric_limits<double>::infinity();
  for (double e : surrogate_errors) sum += e, mn = std::min(mn, e);
  const std::size_t n_surrogates = surrogate_errors.size();
  r.surrogates = n_surrogates;
  if (n_surrogates > 0) {
    r.surrogate_error = sum / static_cast<double>(n_surrogates);
    r.surrogate_min = mn;
  }
  r.deterministic = r.error < max_ratio * r.surrogate_min;
  return r;
}

// The prediction error of `data` against that of n_surrogates shuffles of it (the shuffles
// drawn from `seed` in turn, each from the last).
template <class T, class Error>
DeterminismResult against_shuffles(std::span<const T> data, std::size_t n_surrogates, std::uint64_t seed, double max_ratio,
                                   Error error) {
  auto rng = Rng::from_seed(seed);
  std::vector<T> s(data.begin(), data.end());
  std::vector<double> es;
  for (std::size_t k = 0; k < n_surrogates; ++k) {
    shuffle(s, rng);
    es.push_back(error(std::span<const T>(s)));
  }
  return finish(error(data), es, max_ratio);
}
}  // namespace

DeterminismResult determinism(std::span<const Point2> p, std::size_t n_surrogates, std::uint64_t seed,
                              double max_ratio) {
  return against_shuffles(p, n_surrogates, seed, max_ratio, [](std::span<const Point2> q) { return prediction_error(q); });
}

DeterminismResult determinism_scalar(std::span<const double> x, std::size_t n_surrogates, std::uint64_t seed,
                                     double max_ratio) {
  return against_shuffles(x, n_surrogates, seed, max_ratio,
                          [](std::span<const double> q) { return prediction_error(delay_pairs(q), 1, 1, 1, Predict::second); });
}

}  // namespace gds::analysis
