# Tests of the sweep layer: plans, scheduler, store, resume, maps, the sweep commands.
gdsweep_add_test(test_sweeps test_plan.cpp test_sweep.cpp test_continuation.cpp)
target_link_libraries(test_sweeps PRIVATE gdsweep_sweeps)

# Refinement ([refine]) on a synthetic response (SweepOptions::synthetic: no DEM).
gdsweep_add_test(test_refine test_refine.cpp)
target_link_libraries(test_refine PRIVATE gdsweep_sweeps)
# ... and killed: SIGKILL at random moments, resumed, same digest, no stored point run again.
add_executable(refine_driver refine_driver.cpp)
target_link_libraries(refine_driver PRIVATE gdsweep_sweeps gdsweep_warnings)
add_test(NAME sweep_refine_kill COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_refine_kill.py $<TARGET_FILE:gdsweep> $<TARGET_FILE:refine_driver> --kills 6)
set_tests_properties(sweep_refine_kill PROPERTIES TIMEOUT 120)

gdsweep_add_test(test_sweep_cli test_sweep_cli.cpp)
target_link_libraries(test_sweep_cli PRIVATE gdsweep_sweeps)
target_compile_definitions(test_sweep_cli PRIVATE GDSWEEP_BINARY="$<TARGET_FILE:gdsweep>")
add_dependencies(test_sweep_cli gdsweep)

if(GDSWEEP_MPI)
  add_test(NAME sweep_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh $<TARGET_FILE:gdsweep>)
  set_tests_properties(sweep_mpi PROPERTIES TIMEOUT 300)
endif()

# Crash safety: SIGKILL at moments drawn from a seed, resume, every file readable, same digest.
# The seed is pinned so that a red CI can be replayed (-DGDSWEEP_KILL_SEED=S; the script prints
# it); other schedules by hand: /usr/bin/python3 tests/sweeps/test_kill_resume.py build/gdsweep --kills 100
set(GDSWEEP_KILL_SEED 20261215 CACHE STRING "seed of the kill schedule of sweep_kill_resume")
add_test(NAME sweep_kill_resume COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_kill_resume.py $<TARGET_FILE:gdsweep> --kills 12 --seed ${GDSWEEP_KILL_SEED})
set_tests_properties(sweep_kill_resume PROPERTIES TIMEOUT 300)

# Bad-input corpus (issue 6): every case refused with its documented exit code and a message
# naming the problem, nothing good overwritten or left half-written. By hand (one case: add part
# of its name): /usr/bin/python3 tests/sweeps/bad_inputs/run_corpus.py build/gdsweep
add_test(NAME bad_input_corpus COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run_corpus.py $<TARGET_FILE:gdsweep>)
set_tests_properties(bad_input_corpus PROPERTIES TIMEOUT 300)

# Reliability and security (issue 31): shell-free figures, foreign run files set aside, a store
# never more than ~2 s old, closed pipes, damaged manifests, every catchable stop checkpoints, and
# the smaller ones. By hand (one case): /usr/bin/python3 tests/sweeps/test_reliability.py build/gdsweep --only NAME
add_test(NAME sweep_reliability COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_reliability.py $<TARGET_FILE:gdsweep>)
set_tests_properties(sweep_reliability PROPERTIES TIMEOUT 300)

# Disk full: a small tmpfs (unshare -m, or mount), else RLIMIT_FSIZE; exit 4, last good state kept,
# resume once there is space. By hand: bash tests/sweeps/test_disk_full.sh build/gdsweep --mechanism all
add_test(NAME sweep_disk_full COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_disk_full.sh $<TARGET_FILE:gdsweep>)
set_tests_properties(sweep_disk_full PROPERTIES TIMEOUT 300)
# netCDF-4/CF (issue 36): every group of a tiny sweep's store and of one of its run files opens with
# xarray's h5netcdf engine (dimensions, coordinates, units, flags, Conventions), and `ncdump -h`
# reads both (needs Debian's /usr/bin/python3 with python3-xarray and python3-h5netcdf, and netcdf-bin).
add_test(NAME sweep_netcdf_access COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_netcdf_access.py $<TARGET_FILE:gdsweep>)
set_tests_properties(sweep_netcdf_access PROPERTIES TIMEOUT 120)
# Provenance: the binary's commit is the source tree's present one (rewritten at every build).
add_test(NAME provenance_commit COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_provenance_commit.sh $<TARGET_FILE:gdsweep> ${PROJECT_SOURCE_DIR})
set_tests_properties(provenance_commit PROPERTIES TIMEOUT 30)
# Design search (issue 37): a synthetic response with a known constrained optimum stands in for the
# sweep (design_fake_gdsweep.py): the optimum found, seeded choices, SIGKILL and resume with no run
# stored twice, undetermined verdicts, bad plans; and one tiny real search through `gdsweep design`.
# Needs Debian's python3-optuna. By hand (one case): /usr/bin/python3 tests/sweeps/test_design.py build/gdsweep --only NAME
add_test(NAME sweep_design COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_design.py $<TARGET_FILE:gdsweep>)
set_tests_properties(sweep_design PROPERTIES TIMEOUT 600)
