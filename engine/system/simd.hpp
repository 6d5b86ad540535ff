#pragma once
// What the hot loops of engine/ may use of the CPU, in one place. Kernels written with AVX-512F
// intrinsics are compiled beside their portable versions (target attributes, not -march) and
// chosen at run time by cpu_has_avx512f(); GDS_SIMD_CLONES compiles a plain loop for AVX-512F,
// AVX2 and the baseline and picks one at load time. Either way the results are the same bit for
// bit: add, multiply, divide and sqrt are correctly rounded in every instruction set, and no
// a * b + c is fused into one FMA (which rounds once for two operations): GCC fuses by default in
// C++, so the build sets -ffp-contract=off (cmake/GdsweepOptions.cmake). Without it
// ForcePasses.BothPairPassesEqualThePlainLoopBitForBit fails and the digests change.
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define GDS_HAVE_AVX512 1  // AVX-512F kernels compiled, taken where cpu_has_avx512f()
// Around the AVX-512 kernels: GCC 12's own intrinsic headers (_mm512_undefined_pd is
// "__m512d __Y = __Y") warn -Wmaybe-uninitialized in Release, -Wuninitialized with the sanitizers.
#if defined(__clang__)
#define GDS_AVX512_DIAGNOSTICS_PUSH _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#else
#define GDS_AVX512_DIAGNOSTICS_PUSH                                                                            \
  _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"") \
      _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#endif
#define GDS_AVX512_DIAGNOSTICS_POP _Pragma("GCC diagnostic pop")
#else
#define GDS_HAVE_AVX512 0
#endif

// The loops over grains and contacts are free functions with restrict-qualified array parameters
// (GCC honours restrict on parameters only), so the compiler knows the arrays do not overlap.
// On the 2-core Zen 5 of the benchmarks the clones' AVX-512 versions take 7-10 % off a step,
// dense or fluidised.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define GDS_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GDS_SIMD_CLONES
#endif

namespace gds {

inline bool cpu_has_avx512f() {
#if GDS_HAVE_AVX512
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
#else
  return false;
#endif
}

}  // namespace gds
