# gdsweep_analysis: post-processing of run outputs (fundamentals, loss factor, apparent mass,
# spectra, Poincare sections, 0-1 test, Lyapunov exponents and the chaos verdict).
add_library(gdsweep_analysis STATIC
  fundamentals.cpp
  spectrum.cpp
  determinism.cpp
  poincare.cpp
  zero_one_test.cpp
  lyapunov.cpp
  bootstrap.cpp
  twins.cpp
  chaos_verdict.cpp
  run_analysis.cpp)
# Users write #include "analysis/spectrum.hpp". The public headers include neither FFTW nor Eigen.
target_include_directories(gdsweep_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gdsweep_analysis
  PRIVATE FFTW3::fftw3 Eigen3::Eigen gdsweep_warnings)
target_compile_features(gdsweep_analysis PUBLIC cxx_std_20)
# run_analysis reads and writes run files through the engine's HDF5 wrapper.
target_link_libraries(gdsweep_analysis PUBLIC gdsweep_engine)
