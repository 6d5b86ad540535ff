# sweeps/: plans, scheduler, storage, resume, MPI; and the gdsweep command line (cli/).
option(GDSWEEP_MPI "Distribute sweeps over MPI ranks (mpirun -np K gdsweep sweep ...)" OFF)

add_library(gdsweep_sweeps STATIC
  lock.cpp
  maps.cpp
  mpi.cpp
  continuation.cpp
  hysteresis.cpp
  plan.cpp
  progress.cpp
  refine.cpp
  scheduler.cpp
  store.cpp
  sweep.cpp
)
target_link_libraries(gdsweep_sweeps
  PUBLIC gdsweep_engine gdsweep_analysis OpenMP::OpenMP_CXX Threads::Threads
  PRIVATE gdsweep_warnings)
if(GDSWEEP_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(gdsweep_sweeps PUBLIC MPI::MPI_CXX)
  target_compile_definitions(gdsweep_sweeps PRIVATE GDSWEEP_WITH_MPI=1)
endif()

add_executable(gdsweep cli/main.cpp cli/cmd_run.cpp cli/cmd_sweep.cpp cli/cmd_design.cpp)
target_link_libraries(gdsweep PRIVATE gdsweep_engine gdsweep_sweeps CLI11::CLI11 gdsweep_warnings)
# `gdsweep analyse` and `gdsweep plot` (analysis/), when present
foreach(src cli/cmd_analyse.cpp cli/cmd_plot.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
    target_sources(gdsweep PRIVATE ${src})
  endif()
endforeach()
if(TARGET gdsweep_analysis)
  target_link_libraries(gdsweep PRIVATE gdsweep_analysis)
endif()
# the source tree (cmd_plot.cpp finds analysis/plots/gdsweep_plot.py there)
target_compile_definitions(gdsweep PRIVATE GDSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# `gdsweep design` runs the package's gdsweep.design: the installed copy (prefix-relative), else the build's
target_compile_definitions(gdsweep PRIVATE GDSWEEP_BUILD_PYTHON_DIR="${PROJECT_BINARY_DIR}/python"
                                           GDSWEEP_PYTHON_INSTALL_DIR="${GDSWEEP_PYTHON_INSTALL_DIR}")
set_target_properties(gdsweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS gdsweep RUNTIME DESTINATION bin)
install(DIRECTORY examples/ DESTINATION share/gdsweep/examples PATTERN results EXCLUDE
        PATTERN "*.sh" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                   WORLD_READ WORLD_EXECUTE)  # run_example.sh: a command
add_dependencies(gdsweep gdsweep_version)  # includes the provenance header
add_dependencies(gdsweep_sweeps gdsweep_version)  # sweep.cpp too (the build a stored run was made by)
