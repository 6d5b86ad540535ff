# Build options shared by every target.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GDSWEEP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GDSWEEP_BUILD_BENCH "Build the Google Benchmark micro/whole-run benchmarks" ON)
option(GDSWEEP_NATIVE "Tune for the build machine (-march=native)" OFF)
set(GDSWEEP_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined (empty: none)")

add_library(gdsweep_warnings INTERFACE)
target_compile_options(gdsweep_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)

if(GDSWEEP_NATIVE)
  add_compile_options(-march=native)
endif()
# libFuzzer targets of the scene and plan parsers (tests/fuzz): clang only. Every target gets
# the fuzzer's coverage instrumentation; the sanitizers default to address,undefined.
option(GDSWEEP_FUZZ "Build the libFuzzer targets in tests/fuzz (needs CMAKE_CXX_COMPILER=clang++)" OFF)
if(GDSWEEP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GDSWEEP_FUZZ=ON needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (Debian: clang libclang-rt-dev libomp-dev)")
  endif()
  if(NOT GDSWEEP_SANITIZE)
    set(GDSWEEP_SANITIZE address,undefined)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# The contact kernels must not be reassociated: results are bit-identical across runs only
# with IEEE semantics, so no -ffast-math anywhere. Two flags that keep every IEEE result and only
# drop side effects nobody reads: -fno-math-errno (sqrt of a negative number is NaN either way;
# errno is not set) and -fno-trapping-math (no floating-point traps are enabled, so a comparison
# or a division may be evaluated speculatively). Without them the loops over contacts keep a
# library call and branches, and do not vectorise. And -ffp-contract=off: GCC's default in C++ is
# to fuse a * b + c into one FMA wherever the target has it (AVX-512F, the first of the kernels'
# clones in engine/system/system.cpp, and -march=native), which rounds once instead of twice and so
# changes results between machines.
add_compile_options(-fno-math-errno -fno-trapping-math -ffp-contract=off)
if(GDSWEEP_SANITIZE)
  add_compile_options(-fsanitize=${GDSWEEP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GDSWEEP_SANITIZE})
endif()
# Sanitized code is much slower (address,undefined: about 12x the CPU time of Release on the DEM
# kernels), so the tests' time limits are scaled by this factor (tests/CMakeLists.txt).
if(GDSWEEP_SANITIZE)
  set(_gds_timeout_scale 4)
else()
  set(_gds_timeout_scale 1)
endif()
set(GDSWEEP_TEST_TIMEOUT_SCALE ${_gds_timeout_scale} CACHE STRING "Factor on every test's time limit (default: 4 with sanitizers, else 1)")
