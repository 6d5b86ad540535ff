#pragma once
// Gottwald-Melbourne 0-1 test for chaos (Gottwald & Melbourne, Proc. R. Soc. A 460 (2004) 603;
// SIAM J. Appl. Dyn. Syst. 8 (2009) 129), correlation method, with the modified mean-square
// displacement D_c(n) = M_c(n) - V_osc(c, n). K -> 0 for regular (periodic, quasi-periodic)
// dynamics, K -> 1 for chaotic dynamics - and also K -> 1 for noise: the test measures
// diffusion of the translation variables, not determinism.
//
// Apply it to a series sampled about once per characteristic period (a stroboscopic section or
// map iterates); an oversampled flow makes K drift towards 0.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gds::analysis {

struct ZeroOneOptions {
  std::size_t n_c = 100;              ///< number of random frequencies c
  double c_min = 0.6283185307179586;  ///< pi/5
  double c_max = 2.5132741228718345;  ///< 4 pi/5
  double n_cut_fraction = 0.1;        ///< n runs over 1..N/10 (G&M 2009)
  std::uint64_t seed = 0x01ce57ULL;   ///< the c are drawn from xoshiro256** (deterministic)
};

struct ZeroOneResult {
  double K = 0.0;             ///< median over c of K_c
  std::vector<double> K_c;    ///< one per c, in draw order
  std::vector<double> c;      ///< the frequencies used
  double K_q25 = 0.0, K_q75 = 0.0;  ///< quartiles of K_c (spread from resonant c)
  bool constant = false;      ///< the series has no variation: K = 0 (bounded, trivially regular)
};

ZeroOneResult zero_one_test(std::span<const double> phi, const ZeroOneOptions& opt = {});

/// K_c for one c (exposed for tests).
double zero_one_K_c(std::span<const double> phi, double c, double n_cut_fraction = 0.1);

}  // namespace gds::analysis
