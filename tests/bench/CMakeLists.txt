# Benchmarks (Google Benchmark): kernels and whole runs, ns per particle-step. `cmake --build
# build --target bench` runs them; they are not part of ctest (speed is not a test).
add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE gdsweep_engine benchmark::benchmark gdsweep_warnings)
add_custom_target(bench COMMAND bench_engine --benchmark_counters_tabular=true DEPENDS bench_engine
                  WORKING_DIRECTORY ${PROJECT_BINARY_DIR} USES_TERMINAL)
