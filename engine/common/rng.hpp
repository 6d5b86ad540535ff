#pragma once
// The one random generator of the engine and the analysis: xoshiro256** (Blackman & Vigna 2018)
// seeded through splitmix64 (Steele, Lea, Flood 2014). std distributions are
// implementation-defined, so none is used: doubles take the top 53 bits, normal deviates come
// from Box-Muller. Same seed -> same numbers on any platform.
//
// Two seedings, each fixed because stored results depend on its stream:
//  - Rng(seed, stream): a stream keyed by (seed, purpose), for the engine (grain placement);
//  - Rng::from_seed(seed): the state is the first four splitmix64 outputs of the seed, for the
//    analysis (surrogates, bootstrap, the 0-1 test's random c).
#include <cmath>
#include <cstdint>
#include <numbers>

namespace gds {

/// splitmix64's output for the state `x` before its increment (a pure mixing function).
inline std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// splitmix64 as a generator: the next output, advancing `state`.
inline std::uint64_t splitmix64_next(std::uint64_t& state) noexcept {
  const std::uint64_t z = splitmix64(state);
  state += 0x9e3779b97f4a7c15ULL;
  return z;
}

class Rng {
 public:
  /// A stream keyed by (seed, purpose): `stream` names what it is for (e.g. "place").
  Rng(std::uint64_t seed, std::uint64_t stream) noexcept {
    std::uint64_t x = splitmix64(seed ^ splitmix64(stream));
    for (auto& w : s_) w = x = splitmix64(x);
  }
  /// The analysis' seeding: the state is splitmix64's first four outputs from `seed`.
  static Rng from_seed(std::uint64_t seed) noexcept {
    Rng r;
    for (auto& w : r.s_) w = splitmix64_next(seed);
    return r;
  }

  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
    s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3]; s_[2] ^= t; s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Integer in [0, n) by remainder of one draw (bias negligible for small n): the placement's.
  std::uint64_t below(std::uint64_t n) noexcept { return next() % n; }
  /// Integer in [0, n) by scaling a uniform (n < 2^53; bias below 2^-53 * n): the analysis'.
  /// (Both stay: each stream's stored results depend on which one it used.)
  std::uint64_t below_scaled(std::uint64_t n) noexcept {
    const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1;
  }
  /// Standard normal deviate (Box-Muller, both values used).
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  Rng() = default;
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace gds
