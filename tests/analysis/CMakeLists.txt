# Validation tests of the analysis library (known results: Fourier identities, logistic map,
# forced Duffing oscillator, Lorenz system, noise). One executable, one test per case.
gdsweep_add_test(test_analysis
  test_fundamentals.cpp
  test_spectrum.cpp
  test_zero_one_test.cpp
  test_lyapunov.cpp
  test_poincare.cpp
  test_chaos_verdict.cpp)
target_link_libraries(test_analysis PRIVATE gdsweep_analysis)
target_include_directories(test_analysis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(test_analysis PRIVATE Threads::Threads)
