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
# The contact kernels must not be reassociated: results are bit-identical across runs only
# with IEEE semantics, so no -ffast-math anywhere.
if(GDSWEEP_SANITIZE)
  add_compile_options(-fsanitize=${GDSWEEP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GDSWEEP_SANITIZE})
endif()
