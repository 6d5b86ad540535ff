# Provenance: the version and the git commit of the source tree, written into every result.
# The header is written at configure time and again by every build (target gdsweep_version), so
# that a rebuild after a pull, a commit or an edit stamps its results with what it was built from;
# configure_file leaves an unchanged header alone, so then nothing is recompiled.
set(_gds_version_header ${CMAKE_BINARY_DIR}/generated/gdsweep/version.hpp)
set(_gds_stamp ${CMAKE_COMMAND} -DGDS_SOURCE_DIR=${CMAKE_SOURCE_DIR} -DGDS_HEADER=${_gds_version_header}
    -DGDS_VERSION=${PROJECT_VERSION} -DGDS_BUILD_TYPE=${CMAKE_BUILD_TYPE}
    "-DGDS_COMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}" -P ${CMAKE_CURRENT_LIST_DIR}/GdsweepVersionStamp.cmake)
execute_process(COMMAND ${_gds_stamp} COMMAND_ERROR_IS_FATAL ANY)
add_custom_target(gdsweep_version ALL COMMAND ${_gds_stamp} BYPRODUCTS ${_gds_version_header} VERBATIM)
