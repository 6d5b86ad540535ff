# sweeps/: plans, scheduler, storage, resume, MPI; and the gdsweep command line (cli/).
add_executable(gdsweep cli/main.cpp cli/cmd_run.cpp)
target_link_libraries(gdsweep PRIVATE gdsweep_engine CLI11::CLI11 gdsweep_warnings)
set_target_properties(gdsweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
