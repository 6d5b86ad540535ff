# Validation tests of the analysis library (known results: Fourier identities, logistic map,
# forced Duffing oscillator, Lorenz system, noise). One executable, one test per case.
gdsweep_add_test(test_analysis
  test_fundamentals.cpp
  test_spectrum.cpp
  test_zero_one_test.cpp
  test_lyapunov.cpp
  test_poincare.cpp
  test_chaos_verdict.cpp
  test_run_analysis.cpp
  test_twins.cpp
  test_twin_ladder.cpp
  test_answer.cpp)
target_link_libraries(test_analysis PRIVATE gdsweep_analysis)
target_include_directories(test_analysis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(test_analysis PRIVATE Threads::Threads)

# Every `gdsweep plot` kind renders PNG + PDF from small real runs; missing data gives exit 2.
# Needs Debian's /usr/bin/python3 with matplotlib, h5py and numpy.
add_test(NAME analysis_plots COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plots.sh $<TARGET_FILE:gdsweep>)
set_tests_properties(analysis_plots PROPERTIES TIMEOUT 180)

# The Python package: a tiny real sweep read through gdsweep.open_sweep / open_run against the store
# read with h5py, the README's Python example as written, and stores behind their run files or
# damaged: refreshed with `gdsweep maps`, else a warning or a clear error (needs python3-xarray).
add_test(NAME analysis_python_access COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_python_access.py $<TARGET_FILE:gdsweep> ${PROJECT_SOURCE_DIR})
set_tests_properties(analysis_python_access PROPERTIES TIMEOUT 180)

# The package installed as a researcher installs it: pyproject.toml into a fresh venv with pip,
# offline (--system-site-packages, --no-build-isolation: Debian's numpy, h5py, xarray, setuptools),
# and the README's Python example in it; `cmake --install` of this build to a temporary prefix,
# whose `gdsweep plot twins` (from another folder) and run_example.sh work; open_sweep of a
# continuation sweep over the plan's axes and branch (needs python3-venv, python3-wheel).
add_test(NAME analysis_python_install
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_python_install.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND})
set_tests_properties(analysis_python_install PROPERTIES TIMEOUT 180)

# Grain frames (record.particles) read back with VTK's own reader (python3-vtk9), one rendered off
# screen (xvfb-run without a display), results bit-identical with frames on or off, an interrupted
# and resumed series equal to an uninterrupted one, and `gdsweep plot movie` (a GIF, its frames).
add_test(NAME analysis_vtk_frames COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_vtk_frames.py $<TARGET_FILE:gdsweep>)
set_tests_properties(analysis_vtk_frames PROPERTIES TIMEOUT 300)
