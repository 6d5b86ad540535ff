"""A sweep folder's store.h5 as an xarray Dataset over the plan's axes (sweeps/README.md layout)."""
import math
import os
import shlex
import shutil
import subprocess
import time
import tomllib
import warnings

import h5py
import numpy as np
import xarray as xr

from ._files import DamagedFileError, open_h5

# Columns of /summary that identify a run rather than measure it.
_META = ("id", "status", "reason")
# A continuation sweep's bookkeeping (sweeps/README.md: continuation paths): the path a run is
# on, its predecessor's run id and its place on the path. Variables over the axes, not dimensions:
# they follow from the cell (geometry, branch, the other axes), and as dimensions they would make a
# grid of empty cells. Its `branch` (up, down) is a dimension: it tells apart two runs of a point.
_BOOKKEEPING = ("path", "predecessor", "path_order")
_BRANCH_ORDER = ("up", "down")  # the order a continuation runs them
# Axis spellings of a plan and the summary column each one fills.
_AXIS_ALIASES = {"drive.amplitude": "U", "drive.amplitude_r": "U_r", "drive.frequency": "f"}
# Result columns of stores written before the columns carried a description.
_OLD_RESULTS = ("A_F", "phi_F", "A_G", "phi_G", "eta", "mass_ratio", "A_G_over_g", "periods",
                "energy_relative_residual", "chaos_verdict", "chaos_period", "chaos_K",
                "lyapunov_per_period", "wall_time_s")
# Summary statuses of runs the store does not hold yet.
_NOT_STORED = ("pending", "interrupted")
# How long a live sweep (the folder locked: `gdsweep maps` exits 6) is given to refresh the store
# itself (it does so at most 2 s after a run is stored), and how long `gdsweep maps` may take.
_LIVE_SWEEP_WAIT_S = 3.0
_MAPS_TIMEOUT_S = 600.0
_EXIT_BUSY = 6


class StaleStoreWarning(UserWarning):
    """open_sweep returns a store that is behind its folder's run files (it could not refresh it)."""


def _store_path(path, must_exist=True):
    p = os.fspath(path)
    if os.path.isdir(p):
        p = os.path.join(p, "store.h5")
    if must_exist and not os.path.exists(p):
        raise FileNotFoundError(f"{p}: no such file (a sweep folder holds store.h5; run "
                                f"`gdsweep maps {_folder_arg(p)}` to rebuild it)")
    return p


def _folder_arg(store):
    """The store's folder as a shell word, for the commands the messages give."""
    return shlex.quote(os.path.dirname(os.fspath(store)) or ".")


def _open_store(store):
    return open_h5(store, "the sweep store",
                   f"run `gdsweep maps {_folder_arg(store)}` to rebuild it from the run files")


def _text(v):
    return v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)


def _column(ds):
    v = ds[()]
    if v.dtype.kind in "SO":
        return np.array([_text(x) for x in v], dtype=object)
    return np.asarray(v, dtype=float)


def _axes_of_plan(plan):
    try:
        axes = list(tomllib.loads(plan).get("axes", {}))
    except tomllib.TOMLDecodeError:
        axes = []
    return [_AXIS_ALIASES.get(a, a) for a in axes]


def axes_of(store):
    """The plan's axes as summary column names, in plan order (geometry, U_r, f, ...)."""
    store = _store_path(store)
    with _open_store(store) as f:
        plan = _text(f.attrs.get("plan", b""))
    return _axes_of_plan(plan)


def _read_store(store):
    """The store's summary columns, their units and descriptions, and its root attributes."""
    with _open_store(store) as f:
        try:
            if _text(f.attrs.get("format", b"")) != "gdsweep-sweep":
                raise ValueError(f"{store}: not a gdsweep sweep store (format attribute)")
            s = f["summary"]
            cols = {k: _column(s[k]) for k in s}
            units = {k: _text(s[k].attrs["unit"]) for k in s if "unit" in s[k].attrs}
            desc = {k: _text(s[k].attrs["description"]) for k in s if "description" in s[k].attrs}
            attrs = {k: (_text(v) if isinstance(v, (bytes, np.bytes_)) else v.item() if hasattr(v, "item") else v)
                     for k, v in f.attrs.items()}
            if "id" not in cols or "status" not in cols or "reason" not in cols:
                raise KeyError("the summary lacks its id, status or reason column")
        except (OSError, KeyError) as e:  # the file opens, but its objects do not read back
            raise DamagedFileError(store, f"{store}: the sweep store is damaged ({e}); run "
                                   f"`gdsweep maps {_folder_arg(store)}` to rebuild it from the run files") from e
    return {"cols": cols, "units": units, "desc": desc, "attrs": attrs}


# ---- a store behind its run files: found, and refreshed with `gdsweep maps DIR` -------------

def _run_file_complete(path, run_id):
    """Whether runs/<id>.h5 is a complete run file of that id (what `gdsweep maps` would store)."""
    if not os.path.exists(path):
        return False
    try:
        with h5py.File(path, "r") as f:
            if "status" not in f.attrs or "results" not in f:
                return False
            filed = f["sweep"].attrs.get("run_id") if "sweep" in f else None
            return filed is None or _text(filed) == run_id  # a foreign run file is not this run
    except (OSError, KeyError):  # damaged: the sweep runs it again
        return False


def _manifest_ids(folder):
    """The run ids of DIR/sweep.toml (the plan last given), or None if it cannot be read."""
    try:
        with open(os.path.join(folder, "sweep.toml"), "rb") as fh:
            runs = tomllib.load(fh).get("runs")
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(runs, list):
        return None
    return [r["id"] for r in runs if isinstance(r, dict) and isinstance(r.get("id"), str)]


def _behind(folder, data):
    """(ids, off_plan): the runs whose complete run file is in DIR/runs while the store does not
    hold them (it says pending or interrupted, or lacks their row), and how many runs of
    DIR/sweep.toml's plan the store has no row for or rows the plan no longer holds."""
    ids, status = data["cols"]["id"], data["cols"]["status"]
    candidates = [i for i, s in zip(ids, status) if s in _NOT_STORED]
    manifest = _manifest_ids(folder)
    off_plan = 0
    if manifest is not None:
        rows, planned = set(ids), set(manifest)
        candidates += [i for i in manifest if i not in rows]
        off_plan = len(planned ^ rows)
    runs = os.path.join(folder, "runs")
    return [i for i in candidates if _run_file_complete(os.path.join(runs, i + ".h5"), i)], off_plan


def _executable(p):
    return os.path.isfile(p) and os.access(p, os.X_OK)


def _find_binary():
    """(the gdsweep binary, "") or (None, why none was found). Looked for in this order: the
    environment's GDSWEEP_BINARY; the build tree this package was copied to (BUILD/python/gdsweep
    -> BUILD/gdsweep); the prefix it was installed to (PREFIX/lib/python3.X/dist-packages/gdsweep
    -> PREFIX/bin/gdsweep); `gdsweep` on PATH."""
    env = os.environ.get("GDSWEEP_BINARY")
    if env and _executable(env):
        return env, ""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the folder holding the package
    candidates = []
    if os.path.basename(here) == "python":
        candidates.append(os.path.join(os.path.dirname(here), "gdsweep"))
    if os.path.basename(here) in ("dist-packages", "site-packages"):
        candidates.append(os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(here))), "bin", "gdsweep"))
    for c in candidates + [shutil.which("gdsweep")]:
        if c and _executable(c):
            return c, ""
    return None, ("no gdsweep binary: " + (f"GDSWEEP_BINARY = {env} is not an executable file, and " if env else "")
                  + "none in this package's build tree or install prefix, nor on PATH (set GDSWEEP_BINARY to it)")


def _refresh(folder, settled):
    """Rebuilds DIR/store.h5 from the run files with `gdsweep maps DIR --no-plot` (under the
    folder lock; the binary is spawned with an argument list, no shell). When a live sweep holds
    the folder (exit 6) it refreshes the store itself: settled() is polled for a few seconds.
    Returns "" on success (settled() true), else why not."""
    binary, why = _find_binary()
    if binary is None:
        return why
    cmd = [binary, "maps", os.path.abspath(folder), "--no-plot"]
    try:
        r = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=_MAPS_TIMEOUT_S)
    except (OSError, subprocess.SubprocessError) as e:
        return f"{binary} maps could not be run: {e}"
    if r.returncode == _EXIT_BUSY:
        end = time.monotonic() + _LIVE_SWEEP_WAIT_S
        while time.monotonic() < end:
            if settled():
                return ""
            time.sleep(0.2)
        return (f"another gdsweep process holds the folder and has not refreshed the store within "
                f"{_LIVE_SWEEP_WAIT_S:g} s")
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or r.stdout.strip().splitlines() or [""])[-1]
        return f"`{binary} maps` exited with code {r.returncode}" + (f": {last}" if last else "")
    return "" if settled() else f"`{binary} maps` ran but the store is still behind"


def _quietly(f):
    """f() with any reading error taken as False (a store being replaced, damaged, ...)."""
    try:
        return f()
    except (OSError, ValueError, KeyError):
        return False


def _load(store, folder, refresh):
    """The store's data, refreshed from the run files when it is behind them, damaged or missing
    (refresh=True and the folder is a sweep folder); a warning says what was done or why not."""
    rebuildable = refresh and os.path.exists(os.path.join(folder, "sweep.toml"))
    try:
        data = _read_store(_store_path(store))
    except (FileNotFoundError, DamagedFileError) as e:
        if not rebuildable:
            raise
        why = _refresh(folder, lambda: _quietly(lambda: bool(_read_store(store))))
        if why:
            if isinstance(e, DamagedFileError):
                raise DamagedFileError(store, f"{e} (not rebuilt here: {why})") from e
            raise FileNotFoundError(f"{e} (not rebuilt here: {why})") from e
        warnings.warn(f"{store} was {'damaged' if isinstance(e, DamagedFileError) else 'missing'}: rebuilt it from the "
                      f"run files with `gdsweep maps {_folder_arg(store)}`", StaleStoreWarning, stacklevel=3)
        return _read_store(store)
    if not rebuildable:
        return data
    missing, off_plan = _behind(folder, data)
    if not missing and not off_plan:
        return data

    def settled():  # every run found missing is in the store now, and the store is of the folder's plan
        still, off = _behind(folder, _read_store(store))
        return not (set(still) & set(missing)) and not off

    why = _refresh(folder, lambda: _quietly(settled))
    try:
        data = _read_store(store)
    except (OSError, ValueError):
        pass  # keep the store as first read
    still, off = _behind(folder, data) if why else ([], 0)
    if still or off:
        what = []
        if still:
            what.append(f"{len(still)} run(s) whose run file is in {os.path.join(folder, 'runs')} are missing from it")
        if off:
            what.append(f"it is of another plan than sweep.toml ({off} run(s) differ)")
        warnings.warn(f"{store} is behind its sweep folder: {'; '.join(what)}. It could not be refreshed ({why}): "
                      f"run `gdsweep maps {_folder_arg(store)}` to rebuild it. Returning the store as it is.",
                      StaleStoreWarning, stacklevel=3)
    return data


def open_sweep(path, *, dims=None, refresh=True):
    """Open a sweep folder (or its store.h5) as an xarray.Dataset.

    Dimensions: geometry, then any text axis (for a continuation sweep its `branch`, up and
    down), U_r (or U when the plan sweeps U in metres), f, any other numeric axis, and seed; each
    holds the distinct values of the plan's runs (explicit [[points]] included, so a cell without a
    run is NaN). `dims` overrides the choice. Variables: every result column of the summary
    (attributes `units` and `description`), `status`, `reason`, `run_id`, `run_path` (the run file,
    "" where none), U or U_r, whichever is not a dimension, and for a continuation sweep its
    bookkeeping: `path` (the path's label), `predecessor` (the run id a point was continued from,
    "" at a path's start) and `path_order` (0 at the start).
    Dataset attributes: the sweep's name, its plan text, runs_total / runs_done / runs_failed.

    The store is checked against the folder: if it calls a run pending or interrupted whose run
    file is complete in DIR/runs (a sweep killed before it refreshed the store), lacks runs of
    DIR/sweep.toml, is damaged or missing, it is rebuilt from the run files with `gdsweep maps DIR
    --no-plot` (the binary: $GDSWEEP_BINARY, the package's build tree or install prefix, or PATH;
    a live sweep holding the folder refreshes it itself within seconds). If that cannot be done, a
    StaleStoreWarning says how many runs are missing and the store is returned as it is (a damaged
    one raises DamagedFileError, an OSError that says to run `gdsweep maps DIR`). refresh=False
    reads the store as it is, without any check.
    """
    store = _store_path(path, must_exist=False)
    folder = os.path.dirname(os.path.abspath(store))
    data = _load(store, folder, refresh)
    cols, units, desc, attrs = data["cols"], data["units"], data["desc"], data["attrs"]
    results = [k for k in cols if k in desc] if desc else [k for k in _OLD_RESULTS if k in cols]
    coords = [k for k in cols if k not in results and k not in _META]
    if dims is None:
        axes = _axes_of_plan(_text(attrs.get("plan", "")))
        amplitude = "U" if "U" in axes else "U_r"
        text = [k for k in coords if cols[k].dtype == object and k not in ("geometry",) + _BOOKKEEPING]
        numeric = [k for k in coords if cols[k].dtype != object and k not in ("U", "U_r", "f", "seed") + _BOOKKEEPING]
        dims = ["geometry"] + text + [amplitude, "f"] + numeric + ["seed"]
    dims = [d for d in dims if d in cols]
    n = len(cols["id"])
    index_values = {}
    for d in dims:
        v = cols[d]
        if d == "branch":  # up before down, then any other (the "" of explicit points off the paths)
            order = lambda x: (_BRANCH_ORDER.index(x) if x in _BRANCH_ORDER else len(_BRANCH_ORDER), x)  # noqa: E731
        else:
            order = lambda x: (isinstance(x, float) and math.isnan(x), x)  # noqa: E731
        uniq = sorted(set(v.tolist()), key=order)
        index_values[d] = np.array(uniq, dtype=object if v.dtype == object else float)
        if d == "seed" and np.all(np.isfinite(index_values[d])) and np.all(index_values[d] == np.round(index_values[d])):
            index_values[d] = index_values[d].astype(np.int64)  # seeds are integers
    shape = tuple(len(index_values[d]) for d in dims)
    where = []
    for i in range(n):  # the cell of each run
        where.append(tuple(int(np.flatnonzero(index_values[d] == cols[d][i])[0]) for d in dims))
    if len(set(where)) != len(where):
        raise ValueError(f"{store}: two runs share one cell of {dims}; pass dims= with the axis that tells them apart")

    def grid(values, fill):
        a = np.full(shape, fill, dtype=object if values.dtype == object else float)
        for i, w in enumerate(where):
            a[w] = values[i]
        return a

    data = {}
    for k in results + [c for c in coords if c not in dims]:
        v = grid(cols[k], "" if cols[k].dtype == object else math.nan)
        a = {"units": units[k]} if k in units else {}
        if k in desc:
            a["description"] = desc[k]
        data[k] = (dims, v, a)
    for k, what in (("path", "the continuation path the run is on; '' off the paths"),
                    ("predecessor", "run id of the point it was continued from; '' at a path's start"),
                    ("path_order", "place on its path, 0 at the start")):
        if k in data:
            data[k][2].setdefault("description", what)
    data["status"] = (dims, grid(cols["status"], "no run"), {"description": "run status; 'no run' where the plan has no run in the cell"})
    data["reason"] = (dims, grid(cols["reason"], ""), {"description": "why a run failed"})
    data["run_id"] = (dims, grid(cols["id"], ""), {"description": "run id (sweeps/README.md: run identity)"})
    paths = np.array([os.path.join(folder, "runs", i + ".h5") if os.path.exists(os.path.join(folder, "runs", i + ".h5")) else ""
                      for i in cols["id"]], dtype=object)
    data["run_path"] = (dims, grid(paths, ""), {"description": "the run file (open it with gdsweep.open_run)"})
    coord_vars = {d: (d, index_values[d], {"units": units[d]} if d in units else {}) for d in dims}
    ds = xr.Dataset(data, coords=coord_vars)
    ds.attrs.update({k: attrs[k] for k in ("name", "plan", "runs_total", "runs_done", "runs_failed", "complete") if k in attrs})
    ds.attrs["store"] = store
    return ds
