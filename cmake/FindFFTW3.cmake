# FFTW3 ships only a pkg-config file on Debian (libfftw3-dev); wrap it as FFTW3::fftw3.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PC_FFTW3 QUIET IMPORTED_TARGET fftw3)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(FFTW3 REQUIRED_VARS PC_FFTW3_FOUND PC_FFTW3_LIBRARIES VERSION_VAR PC_FFTW3_VERSION)
if(FFTW3_FOUND AND NOT TARGET FFTW3::fftw3)
  add_library(FFTW3::fftw3 ALIAS PkgConfig::PC_FFTW3)
endif()
