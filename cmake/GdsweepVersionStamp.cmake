# Script (cmake -P), run by cmake/GdsweepVersion.cmake: writes the provenance header from the
# source tree's present commit; "-dirty" when tracked files differ from it.
execute_process(COMMAND git -C "${GDS_SOURCE_DIR}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE GDS_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git -C "${GDS_SOURCE_DIR}" status --porcelain --untracked-files=no
                OUTPUT_VARIABLE _gds_dirty OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GDS_GIT_COMMIT)
  set(GDS_GIT_COMMIT "unknown")
elseif(_gds_dirty)
  string(APPEND GDS_GIT_COMMIT "-dirty")
endif()
configure_file(${GDS_SOURCE_DIR}/cmake/version.hpp.in ${GDS_HEADER} @ONLY)
