# Provenance: the version and the git commit of the source tree, written into every result.
execute_process(COMMAND git -C "${CMAKE_SOURCE_DIR}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE GDSWEEP_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git -C "${CMAKE_SOURCE_DIR}" status --porcelain --untracked-files=no
                OUTPUT_VARIABLE _gds_dirty OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GDSWEEP_GIT_COMMIT)
  set(GDSWEEP_GIT_COMMIT "unknown")
elseif(_gds_dirty)
  string(APPEND GDSWEEP_GIT_COMMIT "-dirty")
endif()
configure_file(${CMAKE_SOURCE_DIR}/cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/gdsweep/version.hpp @ONLY)
