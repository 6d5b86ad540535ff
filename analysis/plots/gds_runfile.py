"""Reading gdsweep run files (engine/output/run_output.cpp layout) and sweep folders for the plots.

Every missing file, group or dataset raises DataError with a message that names it; the plotting
command turns that into exit code 2.
"""
import csv
import glob
import math
import os
import re

import h5py
import numpy as np


class DataError(Exception):
    """Input data missing or unusable; the message names the file and the dataset."""


def _text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _text(v[()])
    return str(v)


class Run:
    """One run: a run file's root, or a per-run group of a sweep store."""

    def __init__(self, path, group="/"):
        if not os.path.exists(path):
            raise DataError(f"{path}: no such file")
        try:
            self._file = h5py.File(path, "r")
        except OSError as e:
            raise DataError(f"{path}: not an HDF5 file ({e})") from None
        self.path = path
        self.root = self._file[group]
        self._params = None

    def close(self):
        self._file.close()

    # -- generic access --------------------------------------------------------------------
    def where(self, name):
        return f"{self.path}: missing dataset {name}"

    def has(self, name):
        return name.lstrip("/") in self.root

    def dataset(self, name, hint=""):
        key = name.lstrip("/")
        if key not in self.root:
            raise DataError(self.where("/" + key) + (f" ({hint})" if hint else ""))
        return self.root[key][()]

    def attr(self, name, default=None):
        return _text(self.root.attrs[name]) if name in self.root.attrs else default

    # -- scene ------------------------------------------------------------------------------
    def param(self, key):
        name = "scene/parameters/" + key
        if name not in self.root:
            raise DataError(self.where("/" + name))
        return float(self.root[name][()])

    @property
    def name(self):
        """Geometry: a sweep's /sweep attribute `geometry`, else the scene's name (preset or label)."""
        if "sweep" in self.root and "geometry" in self.root["sweep"].attrs:
            return _text(self.root["sweep"].attrs["geometry"])
        if "geometry" in self.root.attrs:
            return _text(self.root.attrs["geometry"])
        if "scene" in self.root and "name" in self.root["scene"].attrs:
            return _text(self.root["scene"].attrs["name"])
        return os.path.splitext(os.path.basename(self.path))[0]

    @property
    def status(self):
        return self.attr("status", "unknown")

    @property
    def f(self):
        return self.param("drive.frequency")

    @property
    def T(self):
        return 1.0 / self.f

    @property
    def U(self):
        return self.param("drive.amplitude")

    @property
    def r(self):
        return self.param("particles.radius")

    @property
    def U_r(self):
        return self.U / self.r

    @property
    def measure_window(self):
        """(t_start, t_end) of the measured whole periods, as the engine's recorder sets them."""
        T = self.T

        def periods_or(key, seconds_key):  # time.periods / time.transient_periods > 0 count periods
            n = float(self.root["scene/parameters/" + key][()]) if "scene/parameters/" + key in self.root else 0.0
            return n * T if n > 0 else self.param(seconds_key)
        first = math.ceil(periods_or("time.transient_periods", "time.transient") / T - 1e-9)
        last = math.floor(periods_or("time.periods", "time.duration") / T + 1e-9)
        if "results/periods" in self.root:
            p = int(round(float(self.root["results/periods"][()])))
            if p > 0:
                last = min(last, first + p)
        return first * T, last * T

    def label(self, with_f=False):
        s = f"{self.name}, $U$ = {self.U_r:.3g}$\\,r$"
        if with_f:
            s += f", $f$ = {self.f:.3g} Hz"
        return s

    # -- signals, strobe, results, analysis ----------------------------------------------------
    def signal(self, name):
        hint = (f"record it: --set 'record.signals=[..., \"{name}\"]'" if name != "t" else
                "the run stored no time series (record.signals is empty)")
        x = np.asarray(self.dataset("signals/" + name, hint), dtype=float)
        return x

    def time(self):
        return self.signal("t")

    def measured_slice(self, t):
        """Index range of the samples inside the measured window."""
        a, b = self.measure_window
        eps = 1e-6 * (t[1] - t[0]) if len(t) > 1 else 0.0
        i0 = int(np.searchsorted(t, a - eps))
        i1 = int(np.searchsorted(t, b + eps, side="right"))
        if i1 - i0 < 2:
            raise DataError(f"{self.path}: /signals hold no samples in the measured window "
                            f"[{a:.4g}, {b:.4g}] s")
        return slice(i0, i1)

    def strobe(self, measured_only=True):
        for n in ("t", "z", "zdot", "measured"):
            if "strobe/" + n not in self.root:
                raise DataError(self.where("/strobe/" + n) + " (set record.strobe = true)")
        t = np.asarray(self.root["strobe/t"][()], float)
        z = np.asarray(self.root["strobe/z"][()], float)
        zd = np.asarray(self.root["strobe/zdot"][()], float)
        m = np.asarray(self.root["strobe/measured"][()]).astype(bool)
        if measured_only:
            t, z, zd = t[m], z[m], zd[m]
        return t, z, zd

    def result(self, key):
        name = "results/" + key
        if name not in self.root:
            st = self.status
            why = f" (run status {st})" if st not in ("completed", "converged_early") else ""
            raise DataError(self.where("/" + name) + why)
        return float(self.root[name][()])

    @property
    def ok(self):
        return self.status in ("completed", "converged_early") and "results/eta" in self.root

    def verdict(self):
        """(verdict, period) from /analysis, or None when the run was not analysed."""
        if "analysis/verdict" not in self.root:
            return None
        v = _text(self.root["analysis/verdict"][()])
        k = int(round(float(self.root["analysis/period"][()]))) if "analysis/period" in self.root else 0
        return v, k

    def verdict_text(self):
        v = self.verdict()
        if v is None:
            return None
        name, k = v
        if name == "periodic":
            return f"period {k}"
        if name == "quasi_periodic":
            return "quasi-periodic"
        if name == "undetermined":
            reason = self.attr_of("analysis", "reason", "")
            return "undetermined" + (f" ({reason.replace('_', ' ')})" if reason else "")
        return name

    def attr_of(self, group, name, default=None):
        if group in self.root and name in self.root[group].attrs:
            return _text(self.root[group].attrs[name])
        return default


GEOMETRY_ORDER = {"flat": 0, "cone": 1, "obstacles": 2}


def open_runs(paths):
    """Run files (sweep folders expanded), ordered by geometry, then f, then U."""
    runs = [Run(p) for p in expand_inputs(paths)]
    if not runs:
        raise DataError("no run files given")

    def key(r):
        try:
            return (GEOMETRY_ORDER.get(r.name, 9), r.name, r.f, r.U)
        except DataError:
            return (9, r.name, 0.0, 0.0)
    return sorted(runs, key=key)


# -- sweeps: run files of a sweep folder, CSV tables ---------------------------------------------
def expand_inputs(inputs):
    """Run files from a mix of run files and sweep folders (DIR/runs/*.h5, else DIR/*.h5)."""
    files = []
    for p in inputs:
        if os.path.isdir(p):
            found = sorted(glob.glob(os.path.join(p, "runs", "*.h5"))) or sorted(
                f for f in glob.glob(os.path.join(p, "*.h5")) if os.path.basename(f) != "store.h5")
            if not found:
                raise DataError(f"{p}: no run files (looked for {p}/runs/*.h5 and {p}/*.h5)")
            files += found
        elif not os.path.exists(p):
            raise DataError(f"{p}: no such file or folder")
        else:
            files.append(p)
    return files


# A row: one run, the plan's axes and the result columns by the names the store's /summary
# records (sweeps/run_columns.hpp): the response figure's points from run files and CSV tables
# (geometry, U_r, f, eta, mass_ratio, A_G_over_g). Seed means and verdicts per cell are the
# store's maps (store_maps below), never recomputed from rows.
_OK = ("completed", "converged_early")
_PLOTTED = ("eta", "mass_ratio", "A_G_over_g")


def _tidy(row):
    """chaos_verdict None when not analysed, chaos_period an int (0 when none)."""
    row["chaos_verdict"] = row.get("chaos_verdict") or None
    k = row.get("chaos_period", math.nan)
    row["chaos_period"] = 0 if k is None or math.isnan(k) else int(round(k))
    return row


def _no_rows(what):
    raise DataError(f"no successful runs among {what}")


def rows_from_runs(files, warn):
    """One dict per successful run file (engine/output/run_output.cpp layout); failed runs go to warn()."""
    rows, failed = [], []
    for p in files:
        r = Run(p)
        try:
            if not r.ok:
                failed.append(f"{os.path.basename(p)} ({r.status})")
                continue
            v = r.verdict()
            rows.append(_tidy(dict({k: r.result(k) for k in _PLOTTED}, geometry=r.name, U=r.U, U_r=r.U_r, f=r.f,
                                   chaos_verdict=v[0] if v else None, chaos_period=v[1] if v else 0, path=p)))
        finally:
            r.close()
    _warn_failed(failed, warn)
    if not rows:
        _no_rows(", ".join(files[:3]) + (" ..." if len(files) > 3 else ""))
    return rows


def _warn_failed(failed, warn):
    if failed:
        warn(f"skipped {len(failed)} run(s) without results: " + ", ".join(failed[:5]) +
             (" ..." if len(failed) > 5 else ""))


def _open_store(path, hint=""):
    """A sweep's store.h5 for reading; a DataError naming it if it is not readable HDF5."""
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise DataError(f"{path}: not a readable HDF5 store ({e}){hint}") from None


def summary_columns(store):
    """A store's /summary as {name: values}: every column the store records, text decoded."""
    with _open_store(store) as f:
        if "summary" not in f:
            return None
        s = f["summary"]
        return {k: [_text(x) for x in s[k][()]] if s[k].dtype.kind in "SO" else np.asarray(s[k][()], float).tolist()
                for k in s}


def rows_from_store(sweep_dir, warn):
    """One dict per successful run of DIR/store.h5's /summary; None if the folder has no store."""
    path = os.path.join(sweep_dir, "store.h5")
    cols = summary_columns(path) if os.path.isfile(path) else None
    if cols is None:
        return None
    rows, failed = [], []
    for i, status in enumerate(cols["status"]):
        row = {k: v[i] for k, v in cols.items()}
        if status in _OK and not any(math.isnan(row[k]) for k in _PLOTTED):
            rows.append(_tidy(row))
        elif status not in ("pending", "interrupted"):
            failed.append(f"{row['id']} ({status})")
    _warn_failed(failed, warn)
    if not rows:
        _no_rows(path)
    return rows


def _csv_key(name, known):
    """A CSV column's row key: its name, or for `<name>_<unit>` (U_m, f_Hz of `gdsweep maps`) <name>."""
    if name in known:
        return name
    head, _, unit = name.rpartition("_")
    return head if head in known and unit in _CSV_UNITS else None


_CSV_UNITS = ("m", "Hz", "s", "N", "rad")
_CSV_KEYS = ("geometry", "U", "U_r", "f", "status", "chaos_verdict", "chaos_period") + _PLOTTED


def rows_from_csv(path, warn):
    """Rows of a summary or map CSV; columns named as the store's /summary names them."""
    with open(path, newline="") as fh:
        lines = [ln for ln in fh if not ln.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    pick = {}
    for c in reader.fieldnames or []:
        key = _csv_key(c.strip(), _CSV_KEYS)
        if key and key not in pick:
            pick[key] = c
    missing = [k for k in _PLOTTED + ("f",) if k not in pick]
    if missing:
        raise DataError(f"{path}: missing column(s) {', '.join(missing)} "
                        f"(have: {', '.join(reader.fieldnames or []) or 'none'})")
    rows, bad = [], 0
    for rec in reader:
        def num(k):
            try:
                return float(rec[pick[k]]) if k in pick and rec[pick[k]] not in ("", None) else math.nan
            except ValueError:
                return math.nan
        if "status" in pick and rec[pick["status"]] not in _OK:
            bad += 1
            continue
        row = dict({k: num(k) for k in ("U", "U_r", "f", "chaos_period") + _PLOTTED},
                   geometry=rec[pick["geometry"]] if "geometry" in pick else "run",
                   chaos_verdict=rec[pick["chaos_verdict"]] if "chaos_verdict" in pick else None)
        if any(math.isnan(row[k]) for k in _PLOTTED):
            bad += 1
            continue
        rows.append(_tidy(row))
    if bad:
        warn(f"{path}: skipped {bad} row(s) without results")
    if not rows:
        raise DataError(f"{path}: no rows with results")
    return rows


def load_rows(inputs, warn):
    """Rows from CSV tables, sweep folders (their store's /summary) and run files."""
    rows, files = [], []
    for p in inputs:
        if p.lower().endswith(".csv"):
            if not os.path.exists(p):
                raise DataError(f"{p}: no such file")
            rows += rows_from_csv(p, warn)
        elif os.path.isdir(p) and (from_store := rows_from_store(p, warn)) is not None:
            rows += from_store
        else:
            files.append(p)
    if files:
        rows += rows_from_runs(expand_inputs(files), warn)
    return rows


def _words(v):
    return _text(v).split() if v is not None else []


def _verdict_legend(ds):
    """[(code, flag word, legend text)] of a verdict map: its CF flag_values / flag_meanings, the
    words of its `legend` attribute ("0 periodic (period 1), 1 ...") where it has them."""
    codes = [float(c) for c in np.atleast_1d(ds.attrs.get("flag_values", []))]
    flags = _words(ds.attrs.get("flag_meanings"))
    texts = {}
    if "legend" in ds.attrs:
        for m in re.finditer(r"(-?\d+(?:\.\d+)?) (.+?)(?=, -?\d+(?:\.\d+)? |$)", _text(ds.attrs["legend"])):
            texts[float(m.group(1))] = m.group(2)
    return [(c, w, texts.get(c, w.replace("_", " "))) for c, w in zip(codes, flags)]


def store_maps(sweep_dir):
    """The maps DIR/store.h5 holds (/maps/<name>, written by sweeps/maps.cpp), or None if none.

    Each map: name, geometry, fixed (the other axes' values), U_r, f, warning, `quantities` and
    `verdict`. The quantities are what the store maps, in its order: every floating-point 2-D map
    without CF flags that no other map names in its `ancillary_variables` (a mapped run column's
    seed mean, sweeps/run_columns.hpp), each with key, long_name, units, mean and std (the map its
    ancillary_variables names, None without). The verdict (None if no run was analysed): codes,
    legend [(code, flag, text)] from its CF flags, and the maps it names (period, seed counts).
    `counts`: the integer maps (runs, failed, ...) by name."""
    path = os.path.join(sweep_dir, "store.h5")
    if not os.path.isfile(path):
        return None
    out = []
    with _open_store(path, f"; `gdsweep maps {sweep_dir}` rebuilds it") as f:
        if "maps" not in f:
            return None
        for name, g in f["maps"].items():
            if not isinstance(g, h5py.Group) or "f" not in g or not ("U_r" in g or "U" in g):
                continue
            U_r = np.asarray(g["U_r" if "U_r" in g else "U"][()], float)
            fs = np.asarray(g["f"][()], float)
            geometry = _text(g.attrs["geometry"]) if "geometry" in g.attrs else name
            fixed = {k: _text(v) for k, v in g.attrs.items() if k not in ("geometry", "warning")}
            m = dict(name=name, geometry=geometry, fixed=fixed, U_r=U_r, f=fs, quantities=[], verdict=None, counts={})
            if "warning" in g.attrs:  # runs shorter or coarser than the run-time/error study validated
                m["warning"] = _text(g.attrs["warning"])
            grids = {k: d for k, d in g.items() if isinstance(d, h5py.Dataset) and d.ndim == 2}
            named = {w for d in grids.values() for w in _words(d.attrs.get("ancillary_variables"))}

            def grid(k):
                return np.asarray(grids[k][()], float).reshape(len(U_r), len(fs))
            for k, d in grids.items():
                if "flag_values" in d.attrs:
                    codes = grid(k)
                    if np.all(np.isnan(codes)):
                        continue  # no run of the map was analysed
                    extra = {w: grid(w) for w in _words(d.attrs.get("ancillary_variables")) if w in grids}
                    m["verdict"] = dict(key=k, codes=codes, legend=_verdict_legend(d), extra=extra)
                elif d.dtype.kind in "iu":  # runs, failed, ... per cell
                    m["counts"][k] = grid(k)
                elif d.dtype.kind == "f" and k not in named:
                    std = [w for w in _words(d.attrs.get("ancillary_variables")) if w in grids]
                    m["quantities"].append(dict(
                        key=k, long_name=_text(d.attrs.get("long_name", k)),
                        units=_text(d.attrs.get("units", d.attrs.get("unit", ""))),
                        mean=grid(k), std=grid(std[0]) if std else None))
            if m["quantities"]:
                out.append(m)
    return out or None
