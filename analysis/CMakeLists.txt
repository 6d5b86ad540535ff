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
  run_analysis.cpp
  answer.cpp
  hysteresis.cpp)
# Users write #include "analysis/spectrum.hpp". The public headers include neither FFTW nor Eigen.
target_include_directories(gdsweep_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gdsweep_analysis
  PRIVATE FFTW3::fftw3 Eigen3::Eigen gdsweep_warnings)
target_compile_features(gdsweep_analysis PUBLIC cxx_std_20)
# run_analysis reads and writes run files through the engine's HDF5 wrapper.
target_link_libraries(gdsweep_analysis PUBLIC gdsweep_engine)

# The Python package (analysis/python/gdsweep: sweep folders as xarray Datasets, run files as
# arrays): copied into the build (PYTHONPATH=BUILD/python) and installed where Debian's python3
# finds it for the install prefix (lib/python3.X/dist-packages; /usr/local by default). pip installs
# it from analysis/python (pyproject.toml) into a venv or environment.
file(GLOB gdsweep_python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/gdsweep/*.py)
foreach(f IN LISTS gdsweep_python_files)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${PROJECT_BINARY_DIR}/python/gdsweep/${name} COPYONLY)
endforeach()
execute_process(COMMAND /usr/bin/python3 -c "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
                OUTPUT_VARIABLE gdsweep_py_version OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT gdsweep_py_version)
  set(gdsweep_py_version 3)
endif()
set(GDSWEEP_PYTHON_INSTALL_DIR "lib/python${gdsweep_py_version}/dist-packages" CACHE STRING
    "where `cmake --install` puts the gdsweep Python package, relative to the prefix")
install(FILES ${gdsweep_python_files} DESTINATION ${GDSWEEP_PYTHON_INSTALL_DIR}/gdsweep)
# The installed plot script finds that package through python_path beside it: the package's folder
# relative to share/gdsweep/plots, so that it holds for any prefix given to `cmake --install`.
if(IS_ABSOLUTE "${GDSWEEP_PYTHON_INSTALL_DIR}")
  set(gdsweep_python_path "${GDSWEEP_PYTHON_INSTALL_DIR}")
else()
  file(RELATIVE_PATH gdsweep_python_path /P/share/gdsweep/plots /P/${GDSWEEP_PYTHON_INSTALL_DIR})
endif()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/python_path CONTENT "${gdsweep_python_path}\n")
install(FILES plots/gdsweep_plot.py plots/gds_runfile.py plots/gds_movie.py plots/gds_design.py ${CMAKE_CURRENT_BINARY_DIR}/python_path
        DESTINATION share/gdsweep/plots)
# `pip install analysis/python` (pyproject.toml) takes the package's version from its __version__:
# it must be the project's.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/python/gdsweep/__init__.py gdsweep_package_version REGEX "^__version__ = ")
string(REGEX REPLACE "^__version__ = \"([^\"]*)\".*" "\\1" gdsweep_package_version "${gdsweep_package_version}")
if(NOT gdsweep_package_version STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "analysis/python/gdsweep/__init__.py has __version__ = \"${gdsweep_package_version}\", "
                      "the project ${PROJECT_VERSION} (CMakeLists.txt, project()): make them the same")
endif()
add_dependencies(gdsweep_analysis gdsweep_version)  # includes the provenance header
