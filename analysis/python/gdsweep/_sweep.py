"""A sweep folder's store.h5 as an xarray Dataset over the plan's axes (sweeps/README.md layout)."""
import math
import os
import tomllib

import h5py
import numpy as np
import xarray as xr

# Columns of /summary that identify a run rather than measure it.
_META = ("id", "status", "reason")
# Axis spellings of a plan and the summary column each one fills.
_AXIS_ALIASES = {"drive.amplitude": "U", "drive.amplitude_r": "U_r", "drive.frequency": "f"}
# Result columns of stores written before the columns carried a description.
_OLD_RESULTS = ("A_F", "phi_F", "A_G", "phi_G", "eta", "mass_ratio", "A_G_over_g", "periods",
                "energy_relative_residual", "chaos_verdict", "chaos_period", "chaos_K",
                "lyapunov_per_period", "wall_time_s")


def _store_path(path):
    p = os.fspath(path)
    if os.path.isdir(p):
        p = os.path.join(p, "store.h5")
    if not os.path.exists(p):
        raise FileNotFoundError(f"{p}: no such file (a sweep folder holds store.h5; run `gdsweep maps DIR` to rebuild it)")
    return p


def _text(v):
    return v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)


def _column(ds):
    v = ds[()]
    if v.dtype.kind in "SO":
        return np.array([_text(x) for x in v], dtype=object)
    return np.asarray(v, dtype=float)


def axes_of(store):
    """The plan's axes as summary column names, in plan order (geometry, U_r, f, ...)."""
    with h5py.File(_store_path(store), "r") as f:
        plan = _text(f.attrs.get("plan", b""))
    try:
        axes = list(tomllib.loads(plan).get("axes", {}))
    except tomllib.TOMLDecodeError:
        axes = []
    return [_AXIS_ALIASES.get(a, a) for a in axes]


def open_sweep(path, *, dims=None):
    """Open a sweep folder (or its store.h5) as an xarray.Dataset.

    Dimensions: geometry, then any text axis, U_r (or U when the plan sweeps U in metres), f, any
    other numeric axis, and seed; each holds the distinct values of the plan's runs (explicit
    [[points]] included, so a cell without a run is NaN). `dims` overrides the choice. Variables:
    every result column of the summary (attributes `units` and `description`), `status`, `reason`,
    `run_id`, `run_path` (the run file, "" where none), and U or U_r, whichever is not a dimension.
    Dataset attributes: the sweep's name, its plan text, runs_total / runs_done / runs_failed.
    """
    store = _store_path(path)
    folder = os.path.dirname(os.path.abspath(store))
    with h5py.File(store, "r") as f:
        if _text(f.attrs.get("format", b"")) != "gdsweep-sweep":
            raise ValueError(f"{store}: not a gdsweep sweep store (format attribute)")
        s = f["summary"]
        cols = {k: _column(s[k]) for k in s}
        units = {k: _text(s[k].attrs["unit"]) for k in s if "unit" in s[k].attrs}
        desc = {k: _text(s[k].attrs["description"]) for k in s if "description" in s[k].attrs}
        attrs = {k: (_text(v) if isinstance(v, (bytes, np.bytes_)) else v.item() if hasattr(v, "item") else v)
                 for k, v in f.attrs.items()}
    results = [k for k in cols if k in desc] if desc else [k for k in _OLD_RESULTS if k in cols]
    coords = [k for k in cols if k not in results and k not in _META]
    if dims is None:
        axes = axes_of(store)
        amplitude = "U" if "U" in axes else "U_r"
        text = [k for k in coords if cols[k].dtype == object and k != "geometry"]
        numeric = [k for k in coords if cols[k].dtype != object and k not in ("U", "U_r", "f", "seed")]
        dims = ["geometry"] + text + [amplitude, "f"] + numeric + ["seed"]
    dims = [d for d in dims if d in cols]
    n = len(cols["id"])
    index_values = {}
    for d in dims:
        v = cols[d]
        uniq = sorted(set(v.tolist()), key=lambda x: (isinstance(x, float) and math.isnan(x), x))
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
