#include "engine/pair_filter.hpp"

#include <algorithm>

#include "engine/simd.hpp"

namespace gds {

// Compacted without branches (when about half the pairs stay, a branch per pair would mispredict
// on every other one). Every store's address waits for the count of the pair before: in the chaos
// map's partly lifted cells (hundreds of near pairs) a pair cost about 2.5 ns, and the vector loop
// below made the whole map 1.27x faster; on a short list (the fluidised benchmark, ~93 pairs) the
// gathers cost more than this loop, 2-10 % of a step.
std::size_t pairs_closer_than_scalar(std::size_t n, const int* __restrict pi, const int* __restrict pj,
                                     const double* __restrict x0, const double* __restrict x1, const double* __restrict x2,
                                     double cut2, int* __restrict oi, int* __restrict oj, double* __restrict od2) {
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const int i = pi[q], j = pj[q];
    const double dx = x0[i] - x0[j], dy = x1[i] - x1[j], dz = x2[i] - x2[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    oi[m] = i;
    oj[m] = j;
    if (od2) od2[m] = d2;
    m += (d2 < cut2) ? 1 : 0;
  }
  return m;
}

std::size_t pairs_below_scalar(std::size_t n, const int* __restrict pi, const int* __restrict pj, const double* __restrict d2,
                               double limit, int* __restrict oi, int* __restrict oj) {
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; ++q) {
    oi[m] = pi[q];
    oj[m] = pj[q];
    m += (d2[q] < limit) ? 1 : 0;
  }
  return m;
}

#if GDS_HAVE_AVX512
namespace {
GDS_AVX512_DIAGNOSTICS_PUSH
// Sixteen pairs at a time: the positions gathered, |d|^2 by the scalar loop's operations in its
// order, the kept pairs compressed in a register and stored whole (hence kPairFilterSlack).
__attribute__((target("avx512f"))) std::size_t pairs_closer_than_avx512(std::size_t n, const int* __restrict pi,
                                                                      const int* __restrict pj, const double* __restrict x0,
                                                                      const double* __restrict x1,
                                                                      const double* __restrict x2, double cut2,
                                                                      int* __restrict oi, int* __restrict oj,
                                                                      double* __restrict od2) {
  const __m512d c2 = _mm512_set1_pd(cut2);
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; q += 16) {
    const std::size_t k = std::min<std::size_t>(16, n - q);
    const __mmask16 live = static_cast<__mmask16>((1u << k) - 1u);
    const __m512i I = _mm512_maskz_loadu_epi32(live, pi + q);  // past the end: grain 0, masked off below
    const __m512i J = _mm512_maskz_loadu_epi32(live, pj + q);
    __mmask16 keep = 0;
    __m512d half[2];
    for (int h = 0; h < 2; ++h) {
      const __m256i i8 = h ? _mm512_extracti64x4_epi64(I, 1) : _mm512_castsi512_si256(I);
      const __m256i j8 = h ? _mm512_extracti64x4_epi64(J, 1) : _mm512_castsi512_si256(J);
      const __m512d dx = _mm512_sub_pd(_mm512_i32gather_pd(i8, x0, 8), _mm512_i32gather_pd(j8, x0, 8));
      const __m512d dy = _mm512_sub_pd(_mm512_i32gather_pd(i8, x1, 8), _mm512_i32gather_pd(j8, x1, 8));
      const __m512d dz = _mm512_sub_pd(_mm512_i32gather_pd(i8, x2, 8), _mm512_i32gather_pd(j8, x2, 8));
      const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
      keep |= static_cast<__mmask16>(_mm512_cmp_pd_mask(d2, c2, _CMP_LT_OQ) << (8 * h));  // NaN: not kept, as `<`
      half[h] = d2;
    }
    keep &= live;
    _mm512_storeu_si512(oi + m, _mm512_maskz_compress_epi32(keep, I));
    _mm512_storeu_si512(oj + m, _mm512_maskz_compress_epi32(keep, J));
    if (od2) {
      const __mmask8 lo = static_cast<__mmask8>(keep), hi = static_cast<__mmask8>(keep >> 8);
      _mm512_storeu_pd(od2 + m, _mm512_maskz_compress_pd(lo, half[0]));
      _mm512_storeu_pd(od2 + m + static_cast<std::size_t>(__builtin_popcount(lo)), _mm512_maskz_compress_pd(hi, half[1]));
    }
    m += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  return m;
}

// pairs_below sixteen at a time: contiguous loads, no gather.
__attribute__((target("avx512f"))) std::size_t pairs_below_avx512(std::size_t n, const int* __restrict pi,
                                                                 const int* __restrict pj, const double* __restrict d2,
                                                                 double limit, int* __restrict oi, int* __restrict oj) {
  const __m512d L = _mm512_set1_pd(limit);
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; q += 16) {
    const std::size_t k = std::min<std::size_t>(16, n - q);
    const __mmask16 live = static_cast<__mmask16>((1u << k) - 1u);
    const __mmask8 lo_live = static_cast<__mmask8>(live), hi_live = static_cast<__mmask8>(live >> 8);
    const __mmask8 lo = _mm512_mask_cmp_pd_mask(lo_live, _mm512_maskz_loadu_pd(lo_live, d2 + q), L, _CMP_LT_OQ);
    const __mmask8 hi = _mm512_mask_cmp_pd_mask(hi_live, _mm512_maskz_loadu_pd(hi_live, d2 + q + 8), L, _CMP_LT_OQ);
    const __mmask16 keep = static_cast<__mmask16>(lo | (static_cast<unsigned>(hi) << 8));
    _mm512_storeu_si512(oi + m, _mm512_maskz_compress_epi32(keep, _mm512_maskz_loadu_epi32(live, pi + q)));
    _mm512_storeu_si512(oj + m, _mm512_maskz_compress_epi32(keep, _mm512_maskz_loadu_epi32(live, pj + q)));
    m += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  return m;
}
GDS_AVX512_DIAGNOSTICS_POP
}  // namespace
#endif

std::size_t pairs_closer_than(std::size_t n, const int* pi, const int* pj, const double* x0, const double* x1,
                              const double* x2, double cut2, int* oi, int* oj, double* od2) {
#if GDS_HAVE_AVX512
  if (cpu_has_avx512f()) return pairs_closer_than_avx512(n, pi, pj, x0, x1, x2, cut2, oi, oj, od2);
#endif
  return pairs_closer_than_scalar(n, pi, pj, x0, x1, x2, cut2, oi, oj, od2);
}

std::size_t pairs_below(std::size_t n, const int* pi, const int* pj, const double* d2, double limit, int* oi, int* oj) {
#if GDS_HAVE_AVX512
  if (cpu_has_avx512f()) return pairs_below_avx512(n, pi, pj, d2, limit, oi, oj);
#endif
  return pairs_below_scalar(n, pi, pj, d2, limit, oi, oj);
}

}  // namespace gds
