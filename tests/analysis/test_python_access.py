"""The Python package (analysis/python/gdsweep) against the store it reads.

A tiny real sweep (20 grains, 0.2 s per run: 2 geometries x 2 U x 2 seeds on a grid, plus one
explicit point off the grid) is opened with gdsweep.open_sweep, and every cell is checked against
the store's /summary read directly with h5py: the same values, units and run ids, NaN and
'no run' where the plan has no run, every run file reachable. A run file opened with
gdsweep.open_run has the stored signals, strobe and results. The plots' rows read from the store
equal those read from the run files. Finally the README's Python example
runs as written, in a folder that holds a sweep named `quick` as the README's first command makes.

    test_python_access.py GDSWEEP_BINARY REPO_ROOT
"""
import math
import os
import re
import subprocess
import sys
import tempfile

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

print(f"{'FAILED' if failures else 'ok'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
