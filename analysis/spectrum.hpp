#pragma once
// Power spectrum with FFTW (real-to-complex), harmonic amplitudes and the split of the power into
// harmonics of the drive, subharmonics and broadband.
//
// Thread safety: FFTW plan creation is not thread-safe, execution of an existing plan on new arrays
// (fftw_execute_dft_r2c) is. Plans are created once per length, under fftw_planner_mutex(), and
// cached for the life of the process; every other FFTW planner call in the program (engine, sweeps)
// should take the same mutex.
#include <cstddef>
#include <mutex>
#include <span>
#include <vector>

namespace gds::analysis {

/// The mutex that serialises FFTW planner calls in the whole program.
std::mutex& fftw_planner_mutex();

enum class Window { rectangular, hann };

/// One-sided power spectrum, normalised so that sum(power) = mean of (w x)^2 / mean of w^2
/// (Parseval with the window's power gain removed): a sinusoid of amplitude A contributes A^2/2,
/// spread over the window's main lobe (3 bins for Hann when on a bin, 1 for rectangular).
struct PowerSpectrum {
  std::vector<double> frequency;  ///< bin k: k * df, k = 0..N/2
  std::vector<double> power;      ///< power per bin (signal units squared)
  double df = 0.0;                ///< 1 / (N dt)
  std::size_t n = 0;              ///< number of samples transformed
  Window window = Window::hann;
  double total_power() const;          ///< sum over all bins except DC
};

/// Power spectrum of x sampled every dt. The mean is removed first when remove_mean is true.
PowerSpectrum power_spectrum(std::span<const double> x, double dt, Window window = Window::hann,
                             bool remove_mean = true);

/// Half-width, in bins, of the band that collects a spectral line: 2 for Hann (main lobe),
/// 1 for rectangular (allows for off-bin leakage into the neighbour).
std::size_t line_halfwidth(Window window);

/// Power in the band of half-width line_halfwidth() around frequency f0 (bins clipped to the range).
double band_power(const PowerSpectrum& s, double f0);

/// Amplitudes of the harmonics k f, k = 1..n_harmonics: A_k = sqrt(2 * band power). Exact for
/// on-bin lines with the normalisation above; off-bin Hann lines lose < 0.1 % of their power.
std::vector<double> harmonic_amplitudes(const PowerSpectrum& s, double f, std::size_t n_harmonics);

/// How the (non-DC) power divides between lines of the drive and the rest.
struct SpectralSplit {
  double harmonic_fraction = 0.0;     ///< bands around k f, k >= 1
  double subharmonic_fraction = 0.0;  ///< bands around (j/q) f, q = 2..max_denominator, gcd(j,q)=1
  double broadband_fraction = 0.0;    ///< everything else (between the lines)
  double total_power = 0.0;
  std::vector<double> subharmonic_by_denominator;  ///< [q] = fraction at (j/q) f; [0], [1] unused
};

/// Each bin is counted once: a bin in a harmonic band is harmonic, else a bin in a subharmonic band
/// of the smallest denominator q is counted for q, else broadband. Lines are taken up to the
/// Nyquist frequency. max_denominator 8 matches the Poincare analysis (periods up to 8); with
/// coarse resolution (df comparable to f/q^2) the bands of different q overlap and the smaller q
/// takes them, so use at least ~10 q^2 periods of data for a clean split.
SpectralSplit spectral_split(const PowerSpectrum& s, double f, std::size_t max_denominator = 8);

}  // namespace gds::analysis
