#include "engine/lists/pair_filter.hpp"

#include <algorithm>

#include "engine/system/simd.hpp"

namespace gds {

void pack_position_rows_scalar(long n, const double* __restrict x0, const double* __restrict x1, const double* __restrict x2,
                               double* __restrict rows) {
  for (long k = 0; k < n; ++k) {
    double* r = rows + kPositionRow * k;
    r[0] = x0[k]; r[1] = x1[k]; r[2] = x2[k]; r[3] = 0.0;
  }
}

// Compacted without branches (when about half the pairs stay, a branch per pair would mispredict
// on every other one).
std::size_t pairs_closer_than_scalar(std::size_t n, const int* __restrict pi, const int* __restrict pj,
                                     const double* __restrict rows, double cut2, int* __restrict oi, int* __restrict oj,
                                     double* __restrict od2) {
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const int i = pi[q], j = pj[q];
    const double* a = rows + kPositionRow * i;
    const double* b = rows + kPositionRow * j;
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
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
// Eight grains' positions as rows (x, y, z, 0): two grains per register, each lane placed by one
// two-source permute and the z lane by a second one.
__attribute__((target("avx512f"))) void pack_position_rows_avx512(long n, const double* __restrict x0, const double* __restrict x1,
                                                                 const double* __restrict x2, double* __restrict rows) {
  long k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m512d X = _mm512_loadu_pd(x0 + k), Y = _mm512_loadu_pd(x1 + k), Z = _mm512_loadu_pd(x2 + k);
    for (int h = 0; h < 4; ++h) {  // grains 2h, 2h + 1: (x y z 0 x y z 0)
      const int a = 2 * h, b = 2 * h + 1;
      const __m512i xy = _mm512_set_epi64(0, 0, 8 + b, b, 0, 0, 8 + a, a);
      const __m512i zz = _mm512_set_epi64(0, b, 0, 0, 0, a, 0, 0);
      __m512d r = _mm512_maskz_permutex2var_pd(0x33, X, xy, Y);
      r = _mm512_mask_permutexvar_pd(r, 0x44, zz, Z);
      _mm512_store_pd(rows + kPositionRow * (k + a), r);
    }
  }
  pack_position_rows_scalar(n - k, x0 + k, x1 + k, x2 + k, rows + kPositionRow * k);
}

// Eight pairs at a time: two 32-byte row loads per pair, the differences two pairs to a register,
// transposed into the columns dx, dy, dz by two unpacks and three permutes, the square by the
// scalar loop's operations in its order, the kept pairs compressed in a register and stored whole
// (hence kPairFilterSlack). Gathering the six coordinates of a pair from the position columns
// instead (vgatherdpd, sixteen pairs at a time) was a fifth of a fluidised step on the Zen 5 of
// the benchmarks; the rows, their packing included, took 4 % off the chaos map (its cells
// 0.98-1.19x) and 1.2-1.3x off the fluidised benchmark (tests/bench/peer_lammps).
__attribute__((target("avx512f"))) std::size_t pairs_closer_than_avx512(std::size_t n, const int* __restrict pi,
                                                                      const int* __restrict pj, const double* __restrict rows,
                                                                      double cut2, int* __restrict oi, int* __restrict oj,
                                                                      double* __restrict od2) {
  const __m512d c2 = _mm512_set1_pd(cut2);
  const __m512i lo = _mm512_set_epi64(13, 9, 12, 8, 5, 1, 4, 0);    // lanes 0, 1 of each half: pairs in order
  const __m512i hi = _mm512_set_epi64(15, 11, 14, 10, 7, 3, 6, 2);  // lanes 2, 3
  const __m256d zero = _mm256_setzero_pd();
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; q += 8) {
    const std::size_t k = std::min<std::size_t>(8, n - q);
    const __mmask8 live = static_cast<__mmask8>((1u << k) - 1u);
    __m512d D[4];
    for (int h = 0; h < 4; ++h) {  // pairs 2h, 2h + 1; past the end: 0 (masked off below)
      const std::size_t a = q + 2 * h, b = a + 1;
      const __m256d da = a < n ? _mm256_sub_pd(_mm256_load_pd(rows + kPositionRow * pi[a]), _mm256_load_pd(rows + kPositionRow * pj[a])) : zero;
      const __m256d db = b < n ? _mm256_sub_pd(_mm256_load_pd(rows + kPositionRow * pi[b]), _mm256_load_pd(rows + kPositionRow * pj[b])) : zero;
      D[h] = _mm512_insertf64x4(_mm512_castpd256_pd512(da), db, 1);
    }
    // D[h] = (dx dy dz 0 | dx dy dz 0) of pairs 2h, 2h + 1
    const __m512d s0 = _mm512_unpacklo_pd(D[0], D[1]);  // dx0 dx2 dz0 dz2 | dx1 dx3 dz1 dz3
    const __m512d s1 = _mm512_unpackhi_pd(D[0], D[1]);  // dy0 dy2 0 0 | dy1 dy3 0 0
    const __m512d s2 = _mm512_unpacklo_pd(D[2], D[3]);
    const __m512d s3 = _mm512_unpackhi_pd(D[2], D[3]);
    const __m512d dx = _mm512_permutex2var_pd(s0, lo, s2);
    const __m512d dy = _mm512_permutex2var_pd(s1, lo, s3);
    const __m512d dz = _mm512_permutex2var_pd(s0, hi, s2);
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __mmask8 keep = _mm512_mask_cmp_pd_mask(live, d2, c2, _CMP_LT_OQ);  // NaN: not kept, as `<`
    _mm512_storeu_si512(oi + m, _mm512_maskz_compress_epi32(keep, _mm512_maskz_loadu_epi32(live, pi + q)));
    _mm512_storeu_si512(oj + m, _mm512_maskz_compress_epi32(keep, _mm512_maskz_loadu_epi32(live, pj + q)));
    if (od2) _mm512_storeu_pd(od2 + m, _mm512_maskz_compress_pd(keep, d2));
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

void pack_position_rows(long n, const double* x0, const double* x1, const double* x2, double* rows) {
#if GDS_HAVE_AVX512
  if (cpu_has_avx512f()) return pack_position_rows_avx512(n, x0, x1, x2, rows);
#endif
  pack_position_rows_scalar(n, x0, x1, x2, rows);
}

std::size_t pairs_closer_than(std::size_t n, const int* pi, const int* pj, const double* rows, double cut2, int* oi,
                              int* oj, double* od2) {
#if GDS_HAVE_AVX512
  if (cpu_has_avx512f()) return pairs_closer_than_avx512(n, pi, pj, rows, cut2, oi, oj, od2);
#endif
  return pairs_closer_than_scalar(n, pi, pj, rows, cut2, oi, oj, od2);
}

std::size_t pairs_below(std::size_t n, const int* pi, const int* pj, const double* d2, double limit, int* oi, int* oj) {
#if GDS_HAVE_AVX512
  if (cpu_has_avx512f()) return pairs_below_avx512(n, pi, pj, d2, limit, oi, oj);
#endif
  return pairs_below_scalar(n, pi, pj, d2, limit, oi, oj);
}

}  // namespace gds
