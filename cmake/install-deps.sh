#!/usr/bin/env bash
# Installs every build, test and plotting dependency of gdsweep from Debian packages.
# clang, libclang-rt-dev (libFuzzer and clang's sanitizer runtimes) and libomp-dev (OpenMP for clang)
# build the fuzz targets (tests/fuzz). python3-venv, python3-setuptools and python3-wheel install the
# Python package into a venv offline (pip install --no-build-isolation analysis/python). netcdf-bin
# (ncdump) reads the store and the run files as netCDF-4 (tests/sweeps/test_netcdf_access.py).
# python3-vtk9 reads the grain frames back with VTK's own reader and renders one off screen, which
# Debian's VTK does through X: xvfb and xauth (xvfb-run) give it a display where there is none
# (tests/analysis/test_vtk_frames.py). ffmpeg is left out (86 packages, 156 MB on bookworm):
# `gdsweep plot movie` writes a GIF without it (Pillow: python3-pil) and an MP4 where it is installed.
# python3-optuna: the design search (gdsweep design; analysis/python/gdsweep/design.py, Optuna's TPE with constraints);
# python3-typing-extensions, which it only recommends, named so that --no-install-recommends cannot leave it out.
set -euo pipefail
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake pkg-config git \
  libeigen3-dev libhdf5-dev hdf5-tools netcdf-bin libfftw3-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libtomlplusplus-dev libcli11-dev \
  python3 python3-numpy python3-matplotlib python3-h5py python3-xarray python3-h5netcdf libopenmpi-dev openmpi-bin \
  python3-venv python3-setuptools python3-wheel python3-vtk9 python3-pil xvfb xauth python3-optuna python3-typing-extensions \
  clang libclang-rt-dev libomp-dev
