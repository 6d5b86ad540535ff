# All dependencies come from Debian packages (cmake/install-deps.sh installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Eigen's heap arrays on 64-byte boundaries (the stack ones as before), for every target alike (one
# rule for the whole program: an array allocated in one file may be freed in another). Each
# column of the grain state then starts at the same offset within a cache line in every array,
# so the integration sweeps can align all their loads and stores at once (engine/system/system.cpp,
# kick_drift). The arithmetic does not change: Eigen's SSE2 packets need 16 bytes either way.
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(FFTW3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(GDSWEEP_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(GDSWEEP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(NOT benchmark_FOUND)
    message(STATUS "Google Benchmark not found: the bench target is disabled")
    set(GDSWEEP_BUILD_BENCH OFF)
  endif()
endif()

add_library(gdsweep_hdf5 INTERFACE)
target_include_directories(gdsweep_hdf5 INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(gdsweep_hdf5 INTERFACE ${HDF5_LIBRARIES} ${HDF5_HL_LIBRARIES})
target_compile_definitions(gdsweep_hdf5 INTERFACE ${HDF5_DEFINITIONS})
