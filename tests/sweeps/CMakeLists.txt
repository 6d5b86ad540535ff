# Tests of the sweep layer: plans, scheduler, store, resume, maps, the sweep commands.
gdsweep_add_test(test_sweeps test_plan.cpp test_sweep.cpp)
target_link_libraries(test_sweeps PRIVATE gdsweep_sweeps)

gdsweep_add_test(test_sweep_cli test_sweep_cli.cpp)
target_link_libraries(test_sweep_cli PRIVATE gdsweep_sweeps)
target_compile_definitions(test_sweep_cli PRIVATE GDSWEEP_BINARY="$<TARGET_FILE:gdsweep>")
add_dependencies(test_sweep_cli gdsweep)

if(GDSWEEP_MPI)
  add_test(NAME sweep_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh $<TARGET_FILE:gdsweep>)
  set_tests_properties(sweep_mpi PROPERTIES TIMEOUT 300)
endif()
