"""Python access to gdsweep results, the way the field reads them: xarray.

    import gdsweep
    ds = gdsweep.open_sweep("quick")                  # a sweep folder (or its store.h5)
    ds.eta.sel(geometry="flat", f=15.0)               # loss factor against U_r (and seed)
    run = gdsweep.open_run(ds.run_path.sel(geometry="flat", U_r=0.75, f=15.0, seed=1).item())
    run.signals.z.plot()                              # a run's signals over t

`open_sweep` gives one Dataset over every axis of the plan (geometry, U_r or U, f, seed and any
other scene key swept), with every result column of the store's summary as a variable (its unit
and description as attributes, as the store records them: sweeps/run_columns.hpp), the run id and
run file of each cell, and NaN / empty where a cell has no run. `open_run` gives a run file's
scene, results, signals, stroboscopic samples, twin runs and analysis as arrays.

open_sweep refreshes a store that is behind its folder's run files (a sweep killed before it
stored them) with `gdsweep maps DIR --no-plot`, and warns (StaleStoreWarning) when it cannot; a
damaged store or run file raises DamagedFileError (an OSError) saying how to repair it.

`open_design` reads a design search folder's report (`gdsweep design`, module gdsweep.design:
the best feasible design with its band table, the front, every evaluation, the presets).

Needs numpy, h5py and xarray (the design search also Optuna: python3-optuna) (Debian: python3-numpy python3-h5py python3-xarray). Installed with
`pip install analysis/python` (pyproject.toml there) or by `cmake --install`.
"""
# The project's version (CMakeLists.txt project(VERSION)): pyproject.toml reads it from here, and the
# CMake configure step stops if the two differ.
__version__ = "0.1.0"

from ._files import DamagedFileError
from ._sweep import open_sweep, axes_of, StaleStoreWarning
from ._run import open_run, RunFile


def open_design(path):
    """The report of a design search folder (DIR/report.json, `gdsweep design`) as a dict: see
    gdsweep.design.open_design (imported on call, so that `python3 -m gdsweep.design` runs the module once)."""
    from .design import open_design as _open
    return _open(path)


__all__ = ["open_sweep", "open_run", "RunFile", "axes_of", "DamagedFileError", "StaleStoreWarning", "open_design"]
