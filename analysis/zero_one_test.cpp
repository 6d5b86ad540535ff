#include "analysis/zero_one_test.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "engine/common/rng.hpp"

namespace gds::analysis {

double zero_one_K_c(std::span<const double> phi, double c, double n_cut_fraction) {
  const std::size_t N = phi.size();
  const auto ncut = static_cast<std::size_t>(std::floor(n_cut_fraction * static_cast<double>(N)));
  if (ncut < 3) throw std::invalid_argument("zero_one_test: series too short");
  // translation variables p_c(n) = sum_{j<=n} phi_j cos(j c), q_c(n) = sum phi_j sin(j c), n = 0..N
  std::vector<double> p(N + 1, 0.0), q(N + 1, 0.0);
  for (std::size_t j = 1; j <= N; ++j) {
    const double jc = static_cast<double>(j) * c;
    p[j] = p[j - 1] + phi[j - 1] * std::cos(jc);
    q[j] = q[j - 1] + phi[j - 1] * std::sin(jc);
  }
  const double mean = std::accumulate(phi.begin(), phi.end(), 0.0) / static_cast<double>(N);
  const std::size_t L = N - ncut;  // every n <= ncut averages over the same L starting points
  std::vector<double> D(ncut);
  for (std::size_t n = 1; n <= ncut; ++n) {
    double m = 0.0;
    for (std::size_t j = 1; j <= L; ++j) {
      const double dp = p[j + n] - p[j], dq = q[j + n] - q[j];
      m += dp * dp + dq * dq;
    }
    m /= static_cast<double>(L);
    const double vosc = mean * mean * (1.0 - std::cos(static_cast<double>(n) * c)) / (1.0 - std::cos(c));
    D[n - 1] = m - vosc;
  }
  // correlation of xi = n with D(n)
  const double nm = 0.5 * static_cast<double>(ncut + 1);
  const double dm = std::accumulate(D.begin(), D.end(), 0.0) / static_cast<double>(ncut);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t n = 1; n <= ncut; ++n) {
    const double a = static_cast<double>(n) - nm, b = D[n - 1] - dm;
    sxy += a * b;
    sxx += a * a;
    syy += b * b;
  }
  if (!(syy > 0.0)) return 0.0;
  return sxy / std::sqrt(sxx * syy);
}

ZeroOneResult zero_one_test(std::span<const double> phi, const ZeroOneOptions& opt) {
  ZeroOneResult r;
  const std::size_t N = phi.size();
  if (N < 30) throw std::invalid_argument("zero_one_test: need at least 30 samples");
  const double mean = std::accumulate(phi.begin(), phi.end(), 0.0) / static_cast<double>(N);
  double var = 0.0;
  for (double v : phi) var += (v - mean) * (v - mean);
  var /= static_cast<double>(N);
  if (var <= 1e-24 * std::max(1.0, mean * mean)) {
    r.constant = true;
    return r;
  }
  auto rng = Rng::from_seed(opt.seed);
  r.c.reserve(opt.n_c);
  r.K_c.reserve(opt.n_c);
  for (std::size_t i = 0; i < opt.n_c; ++i) {
    const double c = rng.uniform(opt.c_min, opt.c_max);
    r.c.push_back(c);
    r.K_c.push_back(zero_one_K_c(phi, c, opt.n_cut_fraction));
  }
  std::vector<double> s = r.K_c;
  std::sort(s.begin(), s.end());
  auto quant = [&](double f) {
    const double u = f * static_cast<double>(s.size() - 1);
    const auto i = static_cast<std::size_t>(std::floor(u));
    const std::size_t j = std::min(i + 1, s.size() - 1);
    return s[i] + (u - static_cast<double>(i)) * (s[j] - s[i]);
  };
  r.K = quant(0.5);
  r.K_q25 = quant(0.25);
  r.K_q75 = quant(0.75);
  return r;
}

}  // namespace gds::analysis
