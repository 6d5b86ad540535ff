# Validation tests of one run (MODEL.md is the law each test checks).
gdsweep_add_test(test_engine
  test_contact_law.cpp
  test_impacts.cpp
  test_momentum.cpp
  test_rolling.cpp
  test_coupled_system.cpp
  test_presets.cpp
  test_scene_io.cpp
  test_step_rule.cpp
  test_softening.cpp
  test_checkpoint.cpp
  test_twins.cpp
  test_force_passes.cpp
  test_neighbor_list.cpp
  test_pair_filter.cpp
  test_rng.cpp
  test_particle_frames.cpp
  test_surfaces.cpp
)
target_link_libraries(test_engine PRIVATE gdsweep_engine)

gdsweep_add_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE gdsweep_engine)
target_compile_definitions(test_cli PRIVATE GDSWEEP_BINARY="$<TARGET_FILE:gdsweep>")
add_dependencies(test_cli gdsweep)

# Numerical-stability stress test, CI size (tests/bench/stress/stress.py is the long one).
add_test(NAME stress_short COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stress_short.sh $<TARGET_FILE:gdsweep>)
set_tests_properties(stress_short PROPERTIES TIMEOUT 300)
