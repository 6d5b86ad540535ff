"""One run file (engine/output/run_output.cpp layout, README "The run file") as arrays."""
import os
import shlex

import h5py
import numpy as np
import xarray as xr

from ._files import DamagedFileError, open_h5


def _text(v):
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _text(v[()])
    return v.item() if hasattr(v, "item") and getattr(v, "shape", None) == () else v


_BARE_DIMENSION = "This is a netCDF dimension but not a netCDF variable"


def _bare_dimension(ds):
    """A dataset that only names an axis (netCDF-4's marker in its NAME attribute)."""
    name = ds.attrs.get("NAME")
    return name is not None and str(_text(name)).startswith(_BARE_DIMENSION)


def _attrs(obj):
    return {k: _text(v) for k, v in obj.attrs.items()}


def _scalars(group):
    """{name: value} of a group's scalar datasets (strings decoded) and its attributes."""
    out = _attrs(group)
    for k, d in group.items():
        if isinstance(d, h5py.Dataset) and d.shape == ():
            out[k] = _text(d[()])
    return out


def _series(group, dim, index):
    """The 1-D datasets of a group that share the length of `index` as a Dataset over `dim`."""
    idx = group[index][()]
    data = {}
    for k, d in group.items():
        if k == index or not isinstance(d, h5py.Dataset) or d.shape[:1] != idx.shape:
            continue
        a = {"units": _text(d.attrs["unit"])} if "unit" in d.attrs else {}
        dims = (dim,) + tuple(f"{k}_{i}" for i in range(1, d.ndim))
        data[k] = (dims, d[()], a)
    a = {"units": _text(group[index].attrs["unit"])} if "unit" in group[index].attrs else {}
    return xr.Dataset(data, coords={dim: (dim, idx, a)}, attrs=_attrs(group))


def _repair_advice(path):
    """What repairs a damaged run file: a sweep folder's runs/<id>.h5 is run again by the sweep."""
    folder = os.path.dirname(os.path.dirname(os.path.abspath(path)))
    if os.path.basename(os.path.dirname(os.path.abspath(path))) == "runs" and os.path.exists(os.path.join(folder, "sweep.toml")):
        return f"rerun the sweep (`gdsweep sweep PLAN.toml -o {shlex.quote(folder)}`) to run it again"
    return "write it again (`gdsweep run SCENE -o FILE`)"


def _open(path):
    if os.path.basename(path) == "store.h5":  # open_run("DIR/store.h5", "/runs/<id>")
        folder = shlex.quote(os.path.dirname(path) or ".")
        return open_h5(path, "the sweep store", f"run `gdsweep maps {folder}` to rebuild it from the run files")
    return open_h5(path, "the run file", _repair_advice(path))


def _root(f, path, group):
    """f[group]; through the store's external link /runs/<id>, a missing or damaged run file is named."""
    if group in ("/", ""):
        return f["/"]
    link = f.get(group, getlink=True)
    if link is None:
        raise KeyError(f"{path}: no group {group}")
    if isinstance(link, h5py.ExternalLink):
        target = os.path.join(os.path.dirname(os.path.abspath(path)), link.filename)
        if not os.path.exists(target):
            raise FileNotFoundError(f"{path}: {group} links to {target}, which does not exist")
        _open(target).close()  # a damaged run file raises DamagedFileError naming it
    try:
        return f[group]
    except (OSError, KeyError) as e:
        raise DamagedFileError(path, f"{path}: {group} cannot be opened ({e})") from e


class RunFile:
    """A run file, read whole on opening (run files are small).

    status: completed, converged_early or unstable; scene: {key: value} of every resolved scene
    parameter (SI units; units in scene_units) and scene_toml, the scene as a file;
    results: eta, mass_ratio, A_G_over_g, ... (and failure_reason for a failed run);
    signals: Dataset over t (s) of the stored signals (None if none were stored);
    strobe: Dataset over period of the stroboscopic samples t, z, zdot, measured;
    twins: Dataset over (pair, n) of the twin runs' separations dz, dzdot (None without twins);
    analysis: {name: value} of /analysis scalars, analysis_arrays: {path: array} of the rest;
    energy, provenance, sweep: {name: value}.
    """

    def __init__(self, path, group="/"):
        self.path = os.fspath(path)
        with _open(self.path) as f:
            root = _root(f, self.path, group)
            try:
                self._read(root)
            except (OSError, KeyError) as e:  # the file opens, but its objects do not read back
                where = self.path if group in ("/", "") else f"{self.path} (group {group})"
                raise DamagedFileError(self.path, f"{where}: the run file is damaged ({e}); {_repair_advice(self.path)}") from e

    def _read(self, root):
        if _text(root.attrs.get("format", b"")) != "gdsweep-run":
            raise ValueError(f"{self.path}: not a gdsweep run file (format attribute)")
        self.status = _text(root.attrs["status"])
        sc = root["scene"]
        self.scene_toml = _text(sc.attrs["toml"])
        self.scene, self.scene_units = {}, {}
        if "parameters" in sc:
            for k, d in sc["parameters"].items():
                self.scene[k] = _text(d[()])
                if "unit" in d.attrs:
                    self.scene_units[k] = _text(d.attrs["unit"])
        self.results = _scalars(root["results"]) if "results" in root else {}
        self.energy = _scalars(root["energy"]) if "energy" in root else {}
        self.provenance = _attrs(root["provenance"]) if "provenance" in root else {}
        self.sweep = _attrs(root["sweep"]) if "sweep" in root else {}
        self.signals = _series(root["signals"], "t", "t") if "signals" in root and "t" in root["signals"] else None
        self.strobe = _series(root["strobe"], "period", "period") if "strobe" in root and "period" in root["strobe"] else None
        self.twins = self._twins(root["twins"]) if "twins" in root else None
        self.analysis, self.analysis_arrays = {}, {}
        if "analysis" in root:
            self.analysis = _scalars(root["analysis"])

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and _bare_dimension(obj):
                    return  # a netCDF dimension without values (an axis of the arrays), not data
                if isinstance(obj, h5py.Dataset) and obj.shape != ():
                    self.analysis_arrays[name] = obj[()]
                elif isinstance(obj, h5py.Dataset) and "/" in name:
                    self.analysis[name] = _text(obj[()])
            root["analysis"].visititems(visit)

    @staticmethod
    def _twins(g):
        data = {}
        for k in ("dz", "dzdot"):
            if k in g:
                a = {"units": _text(g[k].attrs["unit"])} if "unit" in g[k].attrs else {}
                data[k] = (("pair", "n"), g[k][()], a)
        per_pair = {}
        for k in ("start_period", "delta_zdot", "status", "epsilon_pair"):  # (epsilon_pair: a ladder of kicks)
            if k in g:
                v = g[k][()]
                if v.dtype.kind in "SO":
                    v = np.array([_text(x) for x in v], dtype=object)
                per_pair[k] = ("pair", v)
        n = data["dz"][1].shape[1] if "dz" in data else 0
        return xr.Dataset({**data, **per_pair}, coords={"n": ("n", np.arange(n), {"description": "periods after the perturbation"})},
                          attrs=_attrs(g))

    @property
    def ok(self):
        return self.status in ("completed", "converged_early")

    def __repr__(self):
        r = self.results
        core = ", ".join(f"{k} = {r[k]:.4g}" for k in ("eta", "mass_ratio", "A_G_over_g") if isinstance(r.get(k), float))
        return f"<gdsweep run {os.path.basename(self.path)}: {self.status}{', ' + core if core else ''}>"


def open_run(path, group="/"):
    """Open one run file (or a run inside a sweep store: open_run('DIR/store.h5', '/runs/<id>'))."""
    return RunFile(path, group)
