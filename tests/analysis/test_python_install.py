"""The Python package installed as a researcher installs it, and an installed prefix (issue 36).

(1) pip: a fresh venv (`python3 -m venv --system-site-packages`: Debian's numpy, h5py, xarray and
setuptools), `pip install --no-build-isolation --no-deps` of analysis/python with no package index
(PIP_NO_INDEX: offline, as CI is). The package is copied first, as it is in the source tree, since
setuptools builds in place (build/, *.egg-info beside pyproject.toml). Then the venv's python3,
first on PATH, in a folder outside the source tree and with PYTHONPATH unset, imports gdsweep from
the venv, with the project's version (`gdsweep --version`) and numpy, h5py, xarray as its
requirements, and runs the README's Python example verbatim next to a tiny sweep named `quick`.
(2) `cmake --install BUILD --prefix P` to a temporary prefix: `P/bin/gdsweep plot twins RUN -o OUT`
from another folder writes OUT.png, and the installed plot script takes the gdsweep package
installed under P; P/share/gdsweep/examples/run_example.sh is executable and runs (an unknown
plan: exit 2, not 126).
(3) gdsweep.open_sweep, in the venv, of a continuation sweep (the tiny base of
tests/sweeps/tiny_set.toml, U_r up and down over 3 values, 2 seeds): dimensions exactly geometry,
branch (up, down), U_r, f, seed, every cell holding a run; path, predecessor and path_order are
variables over them, each point's predecessor the run before it on its branch.

    test_python_install.py BUILD_DIR SOURCE_DIR [CMAKE]
"""
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import time

BUILD, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
CMAKE = sys.argv[3] if len(sys.argv) > 3 else "cmake"

failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)
    return cond


# Nothing from the caller's environment may point at the source tree or a build: PYTHONPATH unset,
# no GDSWEEP_* override, no active venv; offline pip.
ENV = {k: v for k, v in os.environ.items()
       if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV", "GDSWEEP_BINARY",
                    "GDSWEEP_PLOT_SCRIPT", "GDSWEEP_PYTHON", "GDSWEEP")}
ENV.update(PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_CACHE_DIR="1", MPLBACKEND="Agg")


def sh(cmd, cwd, env=ENV, timeout=120):
    """subprocess.run with output captured; the command resolved on env's PATH."""
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def tail(r):
    return (r.stdout + r.stderr).strip()[-1500:]


with open(os.path.join(SRC, "tests", "sweeps", "tiny_set.toml")) as _fh:
    TINY_SET = _fh.read().replace('"record.signals" = ["z", "F"]', '"record.signals" = ["z", "zdot", "F"]')
assert '"zdot"' in TINY_SET

# Run in the venv's python3 (argv: the continuation sweep's folder): the installed package's
# origin, version and requirements, and open_sweep of the continuation sweep, as JSON.
IN_VENV = r'''
import json, sys, importlib.metadata as md
import gdsweep
out = {"file": gdsweep.__file__, "version": getattr(gdsweep, "__version__", None),
       "dist_version": md.version("gdsweep"), "requires": md.requires("gdsweep") or []}
ds = gdsweep.open_sweep(sys.argv[1])
out["dims"] = list(ds.sizes)
out["sizes"] = dict(ds.sizes)
out["cells"], out["empty"] = int(ds.status.size), int((ds.status == "no run").sum())
out["branch"] = [str(b) for b in ds.branch.values] if "branch" in ds.coords else []
out["bookkeeping"] = {k: list(ds[k].dims) for k in ("path", "predecessor", "path_order") if k in ds.data_vars}
chain = []  # each point's predecessor: the run before it on its branch; path_order counts along it
if out["dims"] == ["geometry", "branch", "U_r", "f", "seed"]:
    for b in ("up", "down"):
        for seed in ds.seed.values:
            c = ds.sel(branch=b, seed=seed).isel(geometry=0, f=0)
            ids = list(c.run_id.values if b == "up" else c.run_id.values[::-1])
            pre = list(c.predecessor.values if b == "up" else c.predecessor.values[::-1])
            order = [float(x) for x in (c.path_order.values if b == "up" else c.path_order.values[::-1])]
            chain.append({"branch": b, "seed": int(seed), "ok": pre == [""] + ids[:-1] and order == list(map(float, range(len(ids)))),
                          "paths": sorted(set(map(str, c.path.values)))})
out["chain"] = chain
print(json.dumps(out))
'''

work = tempfile.mkdtemp(prefix="gdsweep_py_install.")
t0 = time.monotonic()
try:
    # ---- (2) cmake --install of this build to a temporary prefix ---------------------------------
    P = os.path.join(work, "prefix")
    r = sh([CMAKE, "--install", BUILD, "--prefix", P], cwd=work)
    check(r.returncode == 0, f"cmake --install {BUILD} --prefix {P}: exit {r.returncode}" + ("" if r.returncode == 0 else "\n" + tail(r)))
    BIN = os.path.join(P, "bin", "gdsweep")
    if not check(os.access(BIN, os.X_OK), f"{BIN} installed"):
        BIN = os.path.join(BUILD, "gdsweep")  # the rest still runs
    version = re.match(r"gdsweep (\S+)", sh([BIN, "--version"], cwd=work).stdout)
    version = version.group(1) if version else None

    def sweep(name, axes):
        folder = os.path.join(work, "sweeps", name)
        os.makedirs(os.path.dirname(folder), exist_ok=True)
        plan = folder + ".toml"
        with open(plan, "w") as fh:
            fh.write(f'name = "{name}"\n' + TINY_SET + axes)
        r = sh([BIN, "sweep", plan, "-o", folder, "--threads", "2", "--progress", "none"], cwd=work)
        check(r.returncode == 0, f"sweep {name}: exit {r.returncode}" + ("" if r.returncode == 0 else "\n" + tail(r)))
        return folder

    # the twins plot from another folder, by the installed binary and plot script
    run = os.path.join(work, "runs", "twins.h5")
    os.makedirs(os.path.dirname(run))
    r = sh([BIN, "run", "flat", "-o", run, "--set", "particles.count=20", "--set", "time.dt=5e-7",
            "--set", "time.periods=8", "--set", "time.transient_periods=2", "--set", "twins.pairs=2",
            "--set", "twins.periods=3", "--set", 'record.signals=["z", "zdot"]', "-q"], cwd=work)
    check(r.returncode == 0, f"a run with twins: exit {r.returncode}" + ("" if r.returncode == 0 else "\n" + tail(r)))
    elsewhere = os.path.join(work, "elsewhere")
    os.makedirs(elsewhere)
    r = sh([BIN, "plot", "twins", run, "-o", "twins"], cwd=elsewhere)
    png = os.path.join(elsewhere, "twins.png")
    check(r.returncode == 0 and os.path.exists(png) and os.path.getsize(png) > 0,
          f"installed `gdsweep plot twins RUN -o twins` from another folder: exit {r.returncode}, twins.png "
          f"{'written' if os.path.exists(png) else 'missing'}" + ("" if r.returncode == 0 else "\n" + tail(r)))
    script = os.path.join(P, "share", "gdsweep", "plots", "gdsweep_plot.py")
    r = sh(["/usr/bin/python3", "-c", "import runpy, sys; runpy.run_path(sys.argv[1], run_name='loaded'); "
            "import gdsweep; print(gdsweep.__file__)", script], cwd=elsewhere)
    pkg = r.stdout.strip()
    check(r.returncode == 0 and pkg.startswith(os.path.join(P, "lib") + os.sep),
          f"the installed plot script imports the gdsweep installed under the prefix: {pkg or tail(r)}")

    # the installed run_example.sh is a command
    example = os.path.join(P, "share", "gdsweep", "examples", "run_example.sh")
    mode = os.stat(example).st_mode if os.path.exists(example) else 0
    check(mode & stat.S_IXUSR and mode & stat.S_IXOTH, f"installed run_example.sh executable (mode {oct(mode & 0o777)})")
    r = sh([example, "no-such-plan"], cwd=elsewhere) if mode & stat.S_IXUSR else None
    check(r is not None and r.returncode == 2 and "no plan" in r.stderr,
          f"installed run_example.sh runs: exit {r.returncode if r else 126} ({(r.stderr.strip() if r else 'not executable')[:200]})")

    # ---- (1) pip install into a fresh venv, offline --------------------------------------------
    venv = os.path.join(work, "venv")
    r = sh([sys.executable, "-m", "venv", "--system-site-packages", venv], cwd=work)
    check(r.returncode == 0, f"{sys.executable} -m venv --system-site-packages: exit {r.returncode}" + ("" if r.returncode == 0 else "\n" + tail(r)))
    src = os.path.join(work, "src", "python")  # analysis/python as it is in the source tree
    shutil.copytree(os.path.join(SRC, "analysis", "python"), src,
                    ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    r = sh([os.path.join(venv, "bin", "pip"), "install", "--no-build-isolation", "--no-deps", src], cwd=work, timeout=300)
    check(r.returncode == 0, f"pip install --no-build-isolation --no-deps analysis/python: exit {r.returncode}"
          + ("" if r.returncode == 0 else "\n" + tail(r)))
    venv_env = dict(ENV, PATH=os.path.join(venv, "bin") + os.pathsep + ENV.get("PATH", ""))
    check(shutil.which("python3", path=venv_env["PATH"]) == os.path.join(venv, "bin", "python3"), "the venv's python3 first on PATH")

    # ---- (3) a continuation sweep, read in the venv --------------------------------------------
    cont = sweep("cont", '[axes]\nU_r = [0.5, 0.75, 1.0]\nf = [15.0]\nseed = { replicates = 2 }\n'
                         '[continuation]\naxis = "U_r"\ndirection = "both"\ntransient_periods = 1\n')
    r = sh(["python3", "-c", IN_VENV, cont], cwd=work, env=venv_env)
    got = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 and r.stdout.strip() else None
    if check(got is not None, f"the venv's python3 imports gdsweep and opens the continuation sweep" + ("" if got else "\n" + tail(r))):
        check(got["file"].startswith(os.path.join(venv, "lib") + os.sep), f"gdsweep imported from the venv: {got['file']}")
        check(version is not None and got["version"] == got["dist_version"] == version,
              f"versions: gdsweep.__version__ {got['version']}, installed {got['dist_version']}, gdsweep --version {version}")
        req = sorted(re.split(r"[ ;<>=!~\[]", x)[0].lower() for x in got["requires"])
        check(req == ["h5py", "numpy", "xarray"], f"declared requirements {got['requires']}")
        check(got["dims"] == ["geometry", "branch", "U_r", "f", "seed"], f"continuation dims {got['sizes']}")
        check(got["sizes"] == {"geometry": 1, "branch": 2, "U_r": 3, "f": 1, "seed": 2} and got["empty"] == 0,
              f"continuation: {got['cells']} cells, {got['empty']} without a run (12 runs)")
        check(got["branch"] == ["up", "down"], f"branch coordinate {got['branch']}")
        check(got["bookkeeping"] == {k: got["dims"] for k in ("path", "predecessor", "path_order")},
              f"path, predecessor, path_order are variables over the dims: {got['bookkeeping']}")
        check(len(got["chain"]) == 4 and all(c["ok"] and len(c["paths"]) == 1 for c in got["chain"]),
              f"each branch and seed one path, each point continued from the one before it: {got['chain']}")

    # ---- (1, end) the README's Python example, verbatim, next to a sweep named quick ------------
    readme = open(os.path.join(SRC, "README.md")).read()
    m = re.search(r"## Python access.*?```python\n(.*?)```", readme, re.S)
    if check(m is not None, "README has a Python example under '## Python access'"):
        sweep("quick", "[axes]\ngeometry = [\"flat\"]\nU_r = [0.5, 1.0]\nf = [15.0]\nseed = { replicates = 2 }\n")
        r = sh(["python3", "-c", m.group(1)], cwd=os.path.join(work, "sweeps"), env=venv_env)
        check(r.returncode == 0 and r.stdout.strip(), f"README example in the venv: exit {r.returncode}\n" + (r.stdout if r.returncode == 0 else tail(r)))
finally:
    print(f"{time.monotonic() - t0:.1f} s")
    if failures:
        print(f"work dir kept: {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)

print(f"{'FAILED' if failures else 'ok'}: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
