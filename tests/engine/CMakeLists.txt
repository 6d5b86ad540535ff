# Validation tests of one run (MODEL.md is the law each test checks).
gdsweep_add_test(test_engine
  contact/test_contact_law.cpp
  contact/test_impacts.cpp
  system/test_momentum.cpp
  contact/test_rolling.cpp
  system/test_coupled_system.cpp
  scene/test_presets.cpp
  scene/test_scene_io.cpp
  scene/test_step_rule.cpp
  contact/test_softening.cpp
  run/test_checkpoint.cpp
  twins/test_twins.cpp
  system/test_force_passes.cpp
  lists/test_neighbor_list.cpp
  lists/test_pair_filter.cpp
  common/test_rng.cpp
  output/test_particle_frames.cpp
  surfaces/test_surfaces.cpp
)
target_link_libraries(test_engine PRIVATE gdsweep_engine)
target_include_directories(test_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # the shared test helpers beside the folders

gdsweep_add_test(test_cli run/test_cli.cpp)
target_link_libraries(test_cli PRIVATE gdsweep_engine)
target_include_directories(test_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_cli PRIVATE GDSWEEP_BINARY="$<TARGET_FILE:gdsweep>")
add_dependencies(test_cli gdsweep)

# Numerical-stability stress test, CI size (tests/bench/stress/stress.py is the long one).
add_test(NAME stress_short COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stress_short.sh $<TARGET_FILE:gdsweep>)
set_tests_properties(stress_short PROPERTIES TIMEOUT 300)
