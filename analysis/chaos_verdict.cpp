#include "analysis/chaos_verdict.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace gds::analysis {

const char* to_string(Regime r) {
  switch (r) {
    case Regime::periodic: return "periodic";
    case Regime::quasi_periodic: return "quasi_periodic";
    case Regime::chaotic: return "chaotic";
    case Regime::undetermined: return "undetermined";
  }
  return "?";
}

const char* to_string(VerdictReason r) {
  switch (r) {
    case VerdictReason::none: return "none";
    case VerdictReason::too_few_periods: return "too_few_periods";
    case VerdictReason::noise_dominated: return "noise_dominated";
    case VerdictReason::inconsistent: return "inconsistent";
  }
  return "?";
}

namespace {

void summarise(ChaosVerdict& v) {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s%s (%s): %zu periods, D1=%.3g, K=%.3f, E=%.3f/%.3f, lambda=%.3f/period",
                to_string(v.regime),
                v.regime == Regime::periodic ? (" k=" + std::to_string(v.period)).c_str() : "",
                to_string(v.reason), v.periods,
                v.poincare.dispersion.size() > 1 ? v.poincare.dispersion[1] : 0.0,
                v.zero_one ? v.zero_one->K : -1.0, v.determinism ? v.determinism->error : -1.0,
                v.determinism ? v.determinism->surrogate_error : -1.0,
                v.lyapunov ? v.lyapunov->exponent : 0.0);
  v.summary = buf;
}

}  // namespace

// Decision, in order (each step only if the previous did not decide):
//  1. fewer than min_periods_periodic points -> undetermined (too_few_periods).
//  2. Poincare says periodic -> periodic k. The Poincare test compares the dispersion about the k
//     cluster centres with the attractor size and requires the residual to be noise-like (or
//     decaying), so measurement noise of a few % cannot turn a periodic orbit into chaos; K is
//     not used here because the 0-1 test returns K ~ 1 for a noisy fixed point of the section.
//  3. fewer than min_periods points -> undetermined (too_few_periods): the 0-1 test and the
//     Lyapunov fit need long series (README).
//  4. The nearest-neighbour prediction error E of the section against shuffled surrogates: if it
//     is not below determinism_ratio x the surrogate floor, the section is noise as far as the
//     data can tell -> undetermined (noise_dominated). This is what stops noise (K ~ 1, Rosenstein
//     slope > 0) from being called chaos.
//  5. Poincare quasi-periodic (order-preserving closed curve) and K < K_chaotic -> quasi_periodic;
//     K < K_regular alone (deterministic, non-periodic, non-diffusive) -> quasi_periodic too.
//  6. K > K_chaotic and Rosenstein exponent per period > lyapunov_min -> chaotic.
//  7. anything else -> undetermined (inconsistent).
ChaosVerdict classify_section(const Section& s, const VerdictOptions& opt) {
  ChaosVerdict v;
  v.periods = s.size();
  if (v.periods < opt.min_periods_periodic) {
    v.reason = VerdictReason::too_few_periods;
    v.poincare.points = v.periods;
    summarise(v);
    return v;
  }
  v.poincare = analyse_section(s, opt.poincare);
  // 40: the least the 0-1 test (N/10 >= 4 lags) and the Rosenstein fit (20 steps) can use.
  const bool long_enough = v.periods >= std::max<std::size_t>(opt.min_periods, 40);
  // The other indicators are computed whenever the series is long enough, also for a periodic
  // section, so that every verdict carries all its numbers.
  if (long_enough) {
    const std::vector<Point2> p = section_points(s);
    v.zero_one = zero_one_test(s.x, opt.zero_one);
    RosensteinOptions ro = opt.rosenstein;
    ro.dt = 1.0;  // exponent per drive period
    ro.max_steps = std::min<std::size_t>(ro.max_steps, 20);
    ro.theiler = ro.theiler ? ro.theiler : 1;
    if (!s.v.empty()) {
      v.determinism = determinism(p, opt.surrogates, opt.seed, opt.determinism_ratio);
      std::vector<double> st(2 * p.size());
      for (std::size_t i = 0; i < p.size(); ++i) st[2 * i] = p[i].a, st[2 * i + 1] = p[i].b;
      v.lyapunov = rosenstein_states(st, 2, ro);
    } else {
      v.determinism = determinism_scalar(s.x, opt.surrogates, opt.seed, opt.determinism_ratio);
      ro.dimension = 2;  // a map series: delay pairs are the natural state
      ro.delay = 1;
      v.lyapunov = rosenstein(s.x, ro);
    }
  }

  if (v.poincare.kind == SectionKind::periodic) {
    v.regime = Regime::periodic;
    v.period = v.poincare.period;
  } else if (!long_enough) {
    v.reason = VerdictReason::too_few_periods;
  } else if (!v.determinism->deterministic) {
    v.reason = VerdictReason::noise_dominated;
  } else {
    const double K = v.zero_one->K;
    const bool lyap_pos = v.lyapunov->ok && v.lyapunov->exponent > opt.lyapunov_min;
    const bool lyap_zero = v.lyapunov->ok && !lyap_pos;
    const bool curve = v.poincare.kind == SectionKind::quasi_periodic;
    if ((curve && (K < opt.K_chaotic || lyap_zero)) || (K < opt.K_regular && lyap_zero)) {
      v.regime = Regime::quasi_periodic;
      v.period = curve ? v.poincare.period : 0;
    } else if (!curve && K > opt.K_chaotic && lyap_pos) {
      v.regime = Regime::chaotic;
    } else {
      v.reason = VerdictReason::inconsistent;
    }
  }
  summarise(v);
  return v;
}

ChaosVerdict classify_trajectory(std::span<const double> z, std::span<const double> zdot, double dt,
                                 double omega, std::size_t start, const VerdictOptions& opt) {
  const Section s = stroboscopic_section(z, zdot, dt, omega, start);
  ChaosVerdict v = classify_section(s, opt);
  if (z.size() > start + 16) {
    // Transform a whole number of drive periods when T/dt is an integer, so that the drive's
    // harmonics and subharmonics sit exactly on bins (no leakage into "broadband").
    std::size_t len = z.size() - start;
    const double per = 2.0 * std::numbers::pi / omega / dt;
    const double whole = std::floor(static_cast<double>(len) / per);
    const double L = std::round(whole * per);
    if (whole >= 1.0 && std::abs(whole * per - L) < 1e-6 && L >= 16.0) len = static_cast<std::size_t>(L);
    const PowerSpectrum ps = power_spectrum(z.subspan(start, len), dt, Window::hann, true);
    v.spectrum = spectral_split(ps, omega / (2.0 * std::numbers::pi), opt.poincare.max_period);
  }
  return v;
}

}  // namespace gds::analysis
