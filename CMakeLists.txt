cmake_minimum_required(VERSION 3.22)
project(gdsweep VERSION 0.1.0 DESCRIPTION "Granular-damper DEM engine and design-space sweeps" LANGUAGES C CXX)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GdsweepOptions)      # build type, warnings, sanitizers, native tuning
include(GdsweepDependencies) # every dependency from a Debian package; nothing is downloaded
include(GdsweepVersion)      # version + git commit baked into provenance

add_subdirectory(engine)
add_subdirectory(analysis)
add_subdirectory(sweeps)

if(GDSWEEP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GDSWEEP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
