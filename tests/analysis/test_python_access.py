"""The Python package (analysis/python/gdsweep) against the store it reads.

A tiny real sweep (20 grains, 0.2 s per run: 2 geometries x 2 U x 2 seeds on a grid, plus one
explicit point off the grid) is opened with gdsweep.open_sweep, and every cell is checked against
the store's /summary read directly with h5py: the same values, units and run ids, NaN and
'no run' where the plan has no run, every run file reachable. A run file opened with
gdsweep.open_run has the stored signals, strobe and results. The plots' rows read from the store
equal those read from the run files. The README's Python example runs as written, in a folder
that holds a sweep named `quick` as the README's first command makes.

A store behind its run files (issue 31, item 3), made deterministically: (1) a 2-run sweep whose
store is rebuilt by `gdsweep maps` while one run file is set aside, then put back (the store calls
that run pending); (2) a 1-run plan swept, its store kept, the plan swept again with a second
point and the old store put back (the store lacks the new row). open_sweep refreshes both
(runs_done equals the run files); with no gdsweep binary to be found it warns, naming how many runs
are missing, and returns the store as it is; refresh=False reads it as it is, silently; a folder
held by another process (its flock taken here) is waited for while the holder refreshes the store,
and warned about when it does not. A truncated or non-HDF5 store, and a truncated run file, give
DamagedFileError (an OSError) naming the file and the repair, not h5py's raw error; open_sweep
rebuilds a damaged store of a sweep folder when it can, and says so.

    test_python_access.py GDSWEEP_BINARY REPO_ROOT
"""
import fcntl
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings

import h5py
import numpy as np

BIN, REPO = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
sys.path.insert(0, os.path.join(REPO, "analysis", "python"))
import gdsweep  # noqa: E402

# the shared tiny sweep (tests/sweeps/tiny_set.toml) with z, zdot, F and Gamma stored
with open(os.path.join(REPO, "tests", "sweeps", "tiny_set.toml")) as _fh:
    TINY_SET = _fh.read().replace('"record.signals" = ["z", "F"]', '"record.signals" = ["z", "zdot", "F", "Gamma"]')
assert '"zdot"' in TINY_SET
PLAN = 'name = "quick"\n' + TINY_SET + """[axes]
geometry = ["flat", "obstacles"]
U_r = [0.5, 1.5]
f = [15.0]
seed = { replicates = 2 }
[[points]]
geometry = "flat"
U_r = 1.0
f = 15.0
"""

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)

def sweep(work, name, axes):
    """A tiny sweep `name` with these axes into work/name; returns the folder."""
    plan = os.path.join(work, name + ".toml")
    with open(plan, "w") as fh:
        fh.write(f'name = "{name}"\n' + TINY_SET + axes)
    folder = os.path.join(work, name)
    subprocess.run([BIN, "sweep", plan, "-o", folder, "--threads", "1", "--progress", "none"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return folder


def run_files(folder):
    return sorted(f for f in os.listdir(os.path.join(folder, "runs")) if f.endswith(".h5"))


def opened(*args, **kw):
    """(the Dataset or the exception, [warning messages]) of gdsweep.open_sweep(*args, **kw);
    every warning must be a gdsweep.StaleStoreWarning."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            ds = gdsweep.open_sweep(*args, **kw)
        except Exception as e:  # noqa: BLE001 - the test looks at which
            ds = e
    category = getattr(gdsweep, "StaleStoreWarning", None)
    check(all(category and issubclass(x.category, category) for x in w),
          f"warnings of category gdsweep.StaleStoreWarning: {[x.category.__name__ for x in w]}")
    return ds, [str(x.message) for x in w]


class Env:
    """os.environ with GDSWEEP_BINARY set (None: removed) and, with no_binary, PATH without any gdsweep."""

    def __init__(self, binary, no_binary=False):
        self.binary, self.no_binary = binary, no_binary

    def __enter__(self):
        self.saved = dict(os.environ)
        if self.binary is None:
            os.environ.pop("GDSWEEP_BINARY", None)
        else:
            os.environ["GDSWEEP_BINARY"] = self.binary
        if self.no_binary:
            os.environ["PATH"] = os.pathsep.join(d for d in os.environ.get("PATH", "").split(os.pathsep)
                                                 if not os.access(os.path.join(d, "gdsweep"), os.X_OK))
        return self

    def __exit__(self, *exc):
        os.environ.clear()
        os.environ.update(self.saved)


def is_damaged_error(e, path, advice):
    """A clear error: an OSError that is not h5py's raw one, naming the file, 'damaged' and the repair."""
    text = str(e)
    return (isinstance(e, OSError) and type(e).__name__ == "DamagedFileError" and path in text and "damaged" in text
            and advice in text and not text.startswith("Unable to open file"))


def expect_damaged(label, path, hint, calls):
    """Each (what, call) raises the clear error for the damaged file `path`, naming `hint`."""
    for what, call in calls:
        try:
            call()
            check(False, f"{label}, {what}: no error")
        except Exception as e:  # noqa: BLE001
            check(is_damaged_error(e, path, hint), f"{label}, {what}: a clear error, got {type(e).__name__}: {e}")


def stale_and_damaged(work):
    nowhere = os.path.join(work, "no-such-dir", "gdsweep")

    # (1) the store calls a run pending whose run file is complete
    one = sweep(work, "behind", "[axes]\nU_r = [0.5, 1.0]\nf = [15.0]\n")
    files = run_files(one)
    check(len(files) == 2, f"behind: {len(files)} run files, 2 planned")
    aside = os.path.join(work, "aside.h5")
    os.rename(os.path.join(one, "runs", files[1]), aside)
    subprocess.run([BIN, "maps", one, "--no-plot"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.rename(aside, os.path.join(one, "runs", files[1]))
    with h5py.File(os.path.join(one, "store.h5"), "r") as f:
        check(int(f.attrs["runs_done"]) == 1, "behind: the constructed store holds 1 run")
    stale_copy = os.path.join(work, "behind-store.h5")
    shutil.copy(os.path.join(one, "store.h5"), stale_copy)

    ds, w = opened(one, refresh=False)
    check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 1 and not w,
          f"behind, refresh=False: the store as it is, no warning ({w})")
    with Env(nowhere, no_binary=True):
        check(shutil.which("gdsweep") is None, "no gdsweep on PATH for the no-binary case")
        ds, w = opened(one)
    check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 1, f"behind, no binary: the stale store returned ({ds!r:.200})")
    check(len(w) == 1 and "1 run(s)" in w[0] and "gdsweep maps" in w[0] and nowhere in w[0],
          f"behind, no binary: one warning naming 1 missing run, the binary tried and `gdsweep maps`: {w}")
    with Env(BIN):
        ds, w = opened(one)
    check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 2 == len(run_files(one)),
          f"behind: refreshed, runs_done {getattr(ds, 'attrs', {}).get('runs_done')} == 2 run files")
    check(not isinstance(ds, Exception) and set(ds.status.values.ravel()) == {"completed"}, "behind: every status completed")
    check(not w, f"behind: refreshed without a warning: {w}")
    with h5py.File(os.path.join(one, "store.h5"), "r") as f:
        check(int(f.attrs["runs_done"]) == 2, "behind: store.h5 itself refreshed")

    # (2) a changed plan's store put back: the store lacks the new point's row
    two = sweep(work, "grown", "[axes]\nU_r = [0.5]\nf = [15.0]\n")
    old = os.path.join(work, "grown-store.h5")
    shutil.copy(os.path.join(two, "store.h5"), old)
    sweep(work, "grown", "[axes]\nU_r = [0.5, 1.0]\nf = [15.0]\n")
    shutil.copy(old, os.path.join(two, "store.h5"))
    with Env(nowhere, no_binary=True):
        ds, w = opened(two)
    check(not isinstance(ds, Exception) and ds.attrs["runs_total"] == 1 and len(w) == 1 and "1 run(s)" in w[0],
          f"grown, no binary: the old store and one warning: {w}")
    with Env(BIN):
        ds, w = opened(two)
    check(not isinstance(ds, Exception) and ds.attrs["runs_total"] == 2 and ds.attrs["runs_done"] == 2 == len(run_files(two)) and not w,
          f"grown: refreshed to the plan of sweep.toml ({getattr(ds, 'attrs', {})}, {w})")

    # (3) the folder held by another process (a live sweep, `gdsweep maps` exits 6): it refreshes
    # the store itself (here a thread puts the up-to-date store in place after 1 s), else a warning
    fresh = os.path.join(work, "fresh-store.h5")
    shutil.copy(os.path.join(one, "store.h5"), fresh)
    for holder_refreshes in (True, False):
        shutil.copy(stale_copy, os.path.join(one, "store.h5"))
        fd = os.open(os.path.join(one, ".gdsweep.lock"), os.O_RDWR | os.O_CREAT)
        fcntl.flock(fd, fcntl.LOCK_EX)
        holder = threading.Timer(1.0, lambda: (shutil.copy(fresh, os.path.join(one, "store.h5.tmp.test")),
                                               os.replace(os.path.join(one, "store.h5.tmp.test"), os.path.join(one, "store.h5"))))
        if holder_refreshes:
            holder.start()
        t0 = time.monotonic()
        with Env(BIN):
            ds, w = opened(one)
        waited = time.monotonic() - t0
        holder.join() if holder_refreshes else None
        os.close(fd)
        if holder_refreshes:
            check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 2 and not w and waited < 3.0,
                  f"busy folder, refreshed by its holder: runs_done 2 after {waited:.1f} s, no warning ({w})")
        else:
            check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 1 and len(w) == 1 and "another gdsweep process" in w[0]
                  and "1 run(s)" in w[0] and 2.5 < waited < 10, f"busy folder, not refreshed: warned after {waited:.1f} s: {w}")

    # (4) a damaged store: truncated, or not HDF5 at all
    good = os.path.join(one, "store.h5")
    shutil.copy(fresh, good)
    size = os.path.getsize(good)
    for kind in ("truncated", "not HDF5"):
        shutil.copy(fresh, good)
        if kind == "truncated":
            os.truncate(good, size // 2)
        else:
            with open(good, "w") as fh:
                fh.write("runs_done = 2\n")
        expect_damaged(f"{kind} store", good, "gdsweep maps",
                       (("open_sweep(refresh=False)", lambda: gdsweep.open_sweep(one, refresh=False)),
                        ("axes_of", lambda: gdsweep.axes_of(one)),
                        ("open_run through the store", lambda: gdsweep.open_run(good, "/runs/" + files[0][:-3]))))
        with Env(nowhere, no_binary=True):
            ds, w = opened(one)
        check(is_damaged_error(ds, good, "gdsweep maps"), f"{kind} store, no binary: a clear error, got {ds!r:.300}")
        with Env(BIN):
            ds, w = opened(one)
        check(not isinstance(ds, Exception) and ds.attrs["runs_done"] == 2 and len(w) == 1 and "rebuilt" in w[0],
              f"{kind} store: rebuilt from the run files, with a warning saying so ({ds!r:.200}, {w})")

    # (5) a truncated run file: the error names it
    run = os.path.join(one, "runs", files[0])
    os.truncate(run, os.path.getsize(run) // 2)
    expect_damaged("truncated run file", run, "gdsweep sweep",
                   (("open_run", lambda: gdsweep.open_run(run)),
                    ("open_run through the store", lambda: gdsweep.open_run(good, "/runs/" + files[0][:-3]))))


with tempfile.TemporaryDirectory() as work:
    with open(os.path.join(work, "plan.toml"), "w") as fh:
        fh.write(PLAN)
    folder = os.path.join(work, "quick")
    subprocess.run([BIN, "sweep", os.path.join(work, "plan.toml"), "-o", folder, "--threads", "2", "--progress", "none"],
                   check=True, stdout=subprocess.DEVNULL)

    ds = gdsweep.open_sweep(folder)
    check(list(ds.sizes) == ["geometry", "U_r", "f", "seed"], f"dimensions {dict(ds.sizes)}")
    check(ds.sizes["U_r"] == 3 and ds.sizes["geometry"] == 2 and ds.sizes["seed"] == 2, f"sizes {dict(ds.sizes)}")
    check(ds.seed.dtype.kind == "i", f"seed coordinate dtype {ds.seed.dtype}")

    with h5py.File(os.path.join(folder, "store.h5"), "r") as f:
        s = f["summary"]
        n = len(s["id"])
        check(n == 9, f"{n} runs in the store, planned 9")
        dec = lambda v: v.decode() if isinstance(v, bytes) else v  # noqa: E731
        cells = set()
        for i in range(n):
            where = dict(geometry=dec(s["geometry"][i]), U_r=float(s["U_r"][i]), f=float(s["f"][i]), seed=int(s["seed"][i]))
            cell = ds.sel(where)
            cells.add(tuple(where.values()))
            check(cell.run_id.item() == dec(s["id"][i]), f"run id at {where}")
            check(cell.status.item() == dec(s["status"][i]), f"status at {where}")
            for col in ("eta", "mass_ratio", "A_G_over_g", "A_F", "phi_G", "periods", "energy_relative_residual", "U"):
                a, b = float(cell[col]), float(s[col][i])
                check(a == b or (math.isnan(a) and math.isnan(b)), f"{col} at {where}: {a} vs store {b}")
            check(os.path.exists(cell.run_path.item()), f"run file of {where}")
        for col in ("eta", "mass_ratio", "A_G_over_g", "U"):  # units and descriptions as the store has them
            check(ds[col].attrs.get("units") == dec(s[col].attrs["unit"]), f"units of {col}: {ds[col].attrs}")
        check("eq. (5)" in ds.eta.attrs.get("description", ""), f"description of eta: {ds.eta.attrs}")
    # cells without a run: NaN and 'no run' (the obstacles cavity has no U = 1r point, nor the second seed there)
    empty = ds.sel(geometry="obstacles", U_r=1.0, f=15.0, seed=1)
    check(math.isnan(float(empty.eta)) and empty.status.item() == "no run" and empty.run_path.item() == "", "empty cell")
    check(int((ds.status != "no run").sum()) == 9, f"{int((ds.status != 'no run').sum())} cells with a run, 9 runs")
    check(ds.attrs.get("runs_total") == 9 and ds.attrs.get("name") == "quick", f"attributes {ds.attrs}")

    # one run file: signals over t, strobe over period, results
    cell = ds.sel(geometry="flat", U_r=0.5, f=15.0, seed=1)
    run = gdsweep.open_run(cell.run_path.item())
    check(run.ok and run.status == "completed", f"run status {run.status}")
    check(run.results["eta"] == float(cell.eta), "run eta equals the store's")
    with h5py.File(cell.run_path.item(), "r") as f:
        z = f["signals/z"][()]
        check(np.array_equal(run.signals.z.values, z), "signals/z as stored")
        check(run.signals.t.attrs.get("units") == "s" and run.signals.z.attrs.get("units") == "m", "signal units")
        check(np.array_equal(run.strobe.zdot.values, f["strobe/zdot"][()]), "strobe/zdot as stored")
    check(run.scene.get("particles.count") == 20, f"scene parameter particles.count = {run.scene.get('particles.count')}")
    check(run.twins is None, "no twins in a run without twin runs")

    # the plots' rows (analysis/plots/gds_runfile.py): from the store's /summary by its column
    # names, the same as read from the run files one by one
    sys.path.insert(0, os.path.join(REPO, "analysis", "plots"))
    import gds_runfile  # noqa: E402
    from_store = gds_runfile.load_rows([folder], print)
    from_runs = gds_runfile.rows_from_runs(gds_runfile.expand_inputs([folder]), print)
    # U_r to 12 digits: the store holds the plan's value, a run file's U/r is recomputed
    plotted = lambda r: (r["geometry"], round(r["U_r"], 12), r["f"], r["eta"], r["mass_ratio"],  # noqa: E731
                         r["A_G_over_g"], r["chaos_verdict"], r["chaos_period"])
    check(len(from_store) == 9 and "energy_relative_residual" in from_store[0], f"{len(from_store)} rows from the store")
    check(sorted(map(plotted, from_store), key=str) == sorted(map(plotted, from_runs), key=str),
          "plot rows: store equals run files")

    # the README's Python example, as written, next to the `quick` folder
    readme = open(os.path.join(REPO, "README.md")).read()
    m = re.search(r"## Python access.*?```python\n(.*?)```", readme, re.S)
    check(m is not None, "README has a Python example under '## Python access'")
    if m:
        env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "analysis", "python"))
        r = subprocess.run([sys.executable, "-c", m.group(1)], cwd=work, env=env, capture_output=True, text=True)
        check(r.returncode == 0, f"README example: exit {r.returncode}\n{r.stderr}")
        print("README example printed:\n" + r.stdout)

    stale_and_damaged(work)

print(f"{'FAILED' if failures else 'ok'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
