#include "analysis/spectrum.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace gds::analysis {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

namespace {

struct FftwFree {
  void operator()(void* p) const noexcept { fftw_free(p); }
};
using RealBuffer = std::unique_ptr<double, FftwFree>;
using ComplexBuffer = std::unique_ptr<fftw_complex, FftwFree>;

RealBuffer alloc_real(std::size_t n) {
  auto* p = fftw_alloc_real(n);
  if (!p) throw std::bad_alloc();
  return RealBuffer(p);
}
ComplexBuffer alloc_complex(std::size_t n) {
  auto* p = fftw_alloc_complex(n);
  if (!p) throw std::bad_alloc();
  return ComplexBuffer(p);
}

// Plans for r2c of length n, created with FFTW_ESTIMATE (no input clobbering, deterministic) on
// fftw_malloc'd arrays. Arrays passed to the new-array execute are also fftw_malloc'd, so their
// alignment matches the plan's. The cache is never shrunk: plans live until exit, when the
// cache's destructor destroys them (the planner mutex, constructed first, outlives it).
struct PlanCache {
  std::map<std::size_t, fftw_plan> plans;
  ~PlanCache() {
    for (auto& [n, p] : plans) fftw_destroy_plan(p);
  }
};

fftw_plan r2c_plan(std::size_t n) {
  std::lock_guard lock(fftw_planner_mutex());
  static PlanCache cache_holder;
  auto& cache = cache_holder.plans;
  if (auto it = cache.find(n); it != cache.end()) return it->second;
  auto in = alloc_real(n);
  auto out = alloc_complex(n / 2 + 1);
  fftw_plan p = fftw_plan_dft_r2c_1d(static_cast<int>(n), in.get(), out.get(), FFTW_ESTIMATE);
  if (!p) throw std::runtime_error("FFTW could not create an r2c plan");
  cache.emplace(n, p);
  return p;
}

}  // namespace

double PowerSpectrum::total_power() const {
  return power.empty() ? 0.0 : std::accumulate(power.begin() + 1, power.end(), 0.0);
}

std::size_t line_halfwidth(Window window) { return window == Window::hann ? 2 : 1; }

PowerSpectrum power_spectrum(std::span<const double> x, double dt, Window window, bool remove_mean) {
  const std::size_t n = x.size();
  if (n < 4) throw std::invalid_argument("power_spectrum: need at least 4 samples");
  if (!(dt > 0.0)) throw std::invalid_argument("power_spectrum: dt must be > 0");
  const double mean = remove_mean ? std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n) : 0.0;

  auto in = alloc_real(n);
  auto out = alloc_complex(n / 2 + 1);
  double w2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    // periodic Hann: exact 3-bin main lobe for on-bin lines
    const double w = window == Window::hann
                         ? 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n)))
                         : 1.0;
    in.get()[i] = w * (x[i] - mean);
    w2 += w * w;
  }
  fftw_execute_dft_r2c(r2c_plan(n), in.get(), out.get());

  PowerSpectrum s;
  s.n = n;
  s.window = window;
  s.df = 1.0 / (static_cast<double>(n) * dt);
  const std::size_t nb = n / 2 + 1;
  s.frequency.resize(nb);
  s.power.resize(nb);
  // Parseval: sum_k |X_k|^2 (two-sided) = n sum (w x)^2, and we divide by sum w^2.
  const double norm = 1.0 / (static_cast<double>(n) * w2);
  for (std::size_t k = 0; k < nb; ++k) {
    const double re = out.get()[k][0], im = out.get()[k][1];
    const bool single = (k == 0) || (n % 2 == 0 && k == n / 2);
    s.frequency[k] = static_cast<double>(k) * s.df;
    s.power[k] = (single ? 1.0 : 2.0) * (re * re + im * im) * norm;
  }
  return s;
}

namespace {
// bins [lo, hi] of the band around f0, clipped; returns false when the band is outside the spectrum
bool band_bins(const PowerSpectrum& s, double f0, std::size_t& lo, std::size_t& hi) {
  const double c = f0 / s.df;
  const auto h = static_cast<double>(line_halfwidth(s.window));
  const double top = static_cast<double>(s.power.size() - 1);
  if (c - h > top || c + h < 0.0) return false;
  lo = static_cast<std::size_t>(std::max(1.0, std::ceil(c - h - 1e-9)));  // never DC
  hi = static_cast<std::size_t>(std::min(top, std::floor(c + h + 1e-9)));
  return lo <= hi;
}
}  // namespace

double band_power(const PowerSpectrum& s, double f0) {
  std::size_t lo = 0, hi = 0;
  if (!band_bins(s, f0, lo, hi)) return 0.0;
  double p = 0.0;
  for (std::size_t k = lo; k <= hi; ++k) p += s.power[k];
  return p;
}

std::vector<double> harmonic_amplitudes(const PowerSpectrum& s, double f, std::size_t n_harmonics) {
  std::vector<double> a(n_harmonics);
  for (std::size_t k = 1; k <= n_harmonics; ++k) a[k - 1] = std::sqrt(2.0 * band_power(s, static_cast<double>(k) * f));
  return a;
}

SpectralSplit spectral_split(const PowerSpectrum& s, double f, std::size_t max_denominator) {
  if (!(f > 0.0)) throw std::invalid_argument("spectral_split: f must be > 0");
  const std::size_t nb = s.power.size();
  // label 0 = broadband, 1 = harmonic, q >= 2 = subharmonic with denominator q
  std::vector<std::size_t> label(nb, 0);
  const double fmax = s.frequency.back();
  auto mark = [&](double f0, std::size_t q) {
    std::size_t lo = 0, hi = 0;
    if (!band_bins(s, f0, lo, hi)) return;
    for (std::size_t k = lo; k <= hi; ++k)
      if (label[k] == 0) label[k] = q;
  };
  for (std::size_t k = 1; static_cast<double>(k) * f <= fmax + s.df; ++k) mark(static_cast<double>(k) * f, 1);
  for (std::size_t q = 2; q <= max_denominator; ++q)
    for (std::size_t j = 1; static_cast<double>(j) * f / static_cast<double>(q) <= fmax + s.df; ++j)
      if (std::gcd(j, q) == 1) mark(static_cast<double>(j) * f / static_cast<double>(q), q);

  SpectralSplit r;
  r.subharmonic_by_denominator.assign(max_denominator + 1, 0.0);
  double harm = 0.0, bb = 0.0, total = 0.0;
  for (std::size_t k = 1; k < nb; ++k) {
    total += s.power[k];
    if (label[k] == 0) bb += s.power[k];
    else if (label[k] == 1) harm += s.power[k];
    else r.subharmonic_by_denominator[label[k]] += s.power[k];
  }
  r.total_power = total;
  if (total > 0.0) {
    r.harmonic_fraction = harm / total;
    r.broadband_fraction = bb / total;
    double sub = 0.0;
    for (auto& v : r.subharmonic_by_denominator) {
      v /= total;
      sub += v;
    }
    r.subharmonic_fraction = sub;
  }
  return r;
}

}  // namespace gds::analysis
