#!/usr/bin/python3
"""Stress test of numerical stability of `gdsweep run` (issue 3, part 4).

Sweeps the time step up to 20x the default, accelerations up to 100 g (prescribed cavity motion
with Z w^2 up to 100 g, and large platform amplitudes), extreme materials and parameters (mu = 0
and 1, no damping, very soft and very hard grains), and grain counts 0, 1 and 2000, with short
runs. Every run must end in exactly one of:

  completed   exit 0, status completed/converged_early, finite eta, m/m_p, A_G/g and energy
              residual, |relative residual| <= --max-residual
  unstable    exit 3, status unstable, with a failure_reason and a failure_step
  refused     exit 2 (invalid input: for example a dt above the scene's stability bound), and no
              output file written

Anything else is a failure of the test: a crash (killed by a signal, any other exit code), garbage
(a completed run with non-finite values or a residual above the bound, an unstable run without a
reason, a refused run that left an output file), or an unrecorded failure (exit 3 with the reason
only on stderr and no output file). The script prints one line per run, a
tally and exits 1 on any failure.

    /usr/bin/python3 tests/bench/stress/stress.py --gdsweep build/gdsweep [--jobs 2] [--default-dt 1e-6]
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import h5py

G0 = 9.8
W15 = 2 * math.pi * 15.0


def cases(D):
    """(name, scene, overrides, reuse_settled). Short runs: 0.2 s, 2 measured periods."""
    short = {"time.duration": 0.2, "time.transient": 0.06, "record.signals": '"none"'}
    out = []

    def add(name, scene="flat", reuse=False, **kv):
        o = dict(short)
        o.update({k.replace("__", "."): v for k, v in kv.items()})
        out.append((name, scene, o, reuse))

    # 1. dt up to 20x the default, three drive levels, both velocity estimates.
    for U in (0.5, 1.0, 2.0):
        for m in (1, 2, 3, 5, 10, 20):
            for vel in ("half_step", "predicted"):
                add(f"dt {m}x U={U}r {vel}", reuse=True, drive__amplitude_r=U, time__dt=m * D,
                    time__velocity_estimate=f'"{vel}"')
    # 2. Accelerations up to 100 g: prescribed cavity motion Z cos wt with Z w^2 = a, and large U.
    for scene in ("flat", "cone", "obstacles"):
        for a in (10, 30, 100):
            for dt in (D, D / 4):
                add(f"{scene} prescribed {a} g dt={dt:.3g}", scene, reuse=True, drive__mode='"prescribed"',
                    drive__amplitude=a * G0 / W15 ** 2, time__dt=dt)
    for U in (3.0, 5.0):
        add(f"flat U={U}r", reuse=True, drive__amplitude_r=U, time__dt=D)
        add(f"flat U={U}r dt=D/4", reuse=True, drive__amplitude_r=U, time__dt=D / 4)
    # 3. Extreme materials and parameters (each settles its own packing).
    add("mu=0", contact__mu=0.0, time__dt=D)
    add("mu=1", contact__mu=1.0, time__dt=D)
    add("mu=1 U=1r", contact__mu=1.0, drive__amplitude_r=1.0, time__dt=D)
    add("no damping", contact__gamma_n=0.0, contact__gamma_t=0.0, time__dt=D)
    add("no damping mu=0", contact__gamma_n=0.0, contact__gamma_t=0.0, contact__mu=0.0, time__dt=D)
    add("no damping 10x dt", contact__gamma_n=0.0, contact__gamma_t=0.0, time__dt=10 * D)
    add("soft E=1e7", particles__youngs_modulus=1e7, time__dt=D)
    add("soft E=1e7 walls too", particles__youngs_modulus=1e7, walls__youngs_modulus=1e7, time__dt=D)
    add("soft E=1e7 20x dt", particles__youngs_modulus=1e7, time__dt=20 * D)
    add("hard E=1e13 dt=D", particles__youngs_modulus=1e13, time__dt=D)
    add("hard E=1e13 dt=D/10", particles__youngs_modulus=1e13, walls__youngs_modulus=1e13, time__dt=D / 10)
    add("hard E=1e13 U=1r dt=D/10", particles__youngs_modulus=1e13, walls__youngs_modulus=1e13,
        drive__amplitude_r=1.0, time__dt=D / 10)
    # 4. Grain counts.
    add("no grains", particles__count=0, time__dt=D)
    add("one grain", particles__count=1, time__dt=D)
    add("one grain U=2r", particles__count=1, drive__amplitude_r=2.0, time__dt=D)
    add("one grain prescribed 100 g", particles__count=1, drive__mode='"prescribed"',
        drive__amplitude=100 * G0 / W15 ** 2, time__dt=D)
    add("2000 grains (box 150r)", particles__count=2000, box__height_r=150, time__dt=D)
    # 5. Invalid input, which must be refused (exit 2).
    add("dt = nan", time__dt="nan")
    add("negative count", particles__count=-5)
    add("2000 grains in the paper box", particles__count=2000, time__dt=D)
    add("dt above T/20", time__dt=5e-3)
    return out


def classify(rc, out, max_residual):
    """Returns (outcome, detail, ok)."""
    if rc < 0 or rc >= 128:
        return "crash", f"killed by signal {-rc if rc < 0 else rc - 128}", False
    if rc == 2:
        if os.path.exists(out):
            return "garbage", "refused but wrote an output file", False
        return "refused", "", True
    if rc not in (0, 3):
        return "crash", f"exit code {rc}", False
    if not os.path.exists(out):
        # Exit 3 with the reason only on stderr (e.g. a failure while settling): not stored.
        return "unrecorded", f"exit {rc} without an output file", False
    try:
        with h5py.File(out, "r") as f:
            st = f.attrs["status"]
            st = st.decode() if isinstance(st, bytes) else str(st)
            if rc == 3:
                ra = f["results"].attrs
                reason = ra.get("failure_reason", b"")
                reason = reason.decode() if isinstance(reason, bytes) else str(reason)
                if st != "unstable" or not reason or "failure_step" not in ra:
                    return "garbage", f"exit 3 but status {st!r}, reason {reason!r}", False
                return "unstable", f"step {int(ra['failure_step'])}: {reason}", True
            if st not in ("completed", "converged_early"):
                return "garbage", f"exit 0 but status {st!r}", False
            vals = {k: float(f["results"][k][()]) for k in ("eta", "mass_ratio", "A_G_over_g")}
            vals["rel_res"] = float(f["energy/relative_residual"][()])
            bad = [k for k, v in vals.items() if not math.isfinite(v)]
            if bad:
                return "garbage", "non-finite " + ", ".join(bad), False
            if abs(vals["rel_res"]) > max_residual:
                return "garbage", f"relative residual {vals['rel_res']:.3g} above {max_residual}", False
            return "completed", (f"eta={vals['eta']:.4g} m/mp={vals['mass_ratio']:.4g} A_G/g={vals['A_G_over_g']:.4g} "
                                 f"res={vals['rel_res']:.2g}"), True
    except Exception as e:  # unreadable file = garbage
        return "garbage", f"unreadable output: {e}", False


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gdsweep", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../build/gdsweep"))
    ap.add_argument("--default-dt", type=float, default=1e-6, help="the default step the sweep multiplies (default 1e-6 s, the study's recommendation)")
    ap.add_argument("--max-residual", type=float, default=0.2, help="bound on |relative energy residual| of a completed run")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work", default=None)
    ap.add_argument("--filter", default="", help="only cases whose name contains this")
    a = ap.parse_args()
    g = os.path.abspath(a.gdsweep)
    work = a.work or tempfile.mkdtemp(prefix="gdsweep-stress-")
    os.makedirs(work, exist_ok=True)
    todo = [c for c in cases(a.default_dt) if a.filter in c[0]]

    # Shared settled packings for the cases that change only the drive or the step.
    settled = {}
    for scene in sorted({c[1] for c in todo if c[3]}):
        path = os.path.join(work, f"settled_{scene}.h5")
        if not os.path.exists(path):
            subprocess.run([g, "run", scene, "-o", os.path.join(work, f"settle_{scene}.h5"), "--force", "-q", "--save-settled", path,
                            "--set", "time.dt=1e-6", "--set", "time.duration=0.14", "--set", "time.transient=0.06",
                            "--set", 'record.signals="none"'], check=True, stdout=subprocess.DEVNULL)
        settled[scene] = path

    def one(i_case):
        i, (name, scene, over, reuse) = i_case
        out = os.path.join(work, f"case{i:03d}.h5")
        if os.path.exists(out):
            os.remove(out)
        cmd = [g, "run", scene, "-o", out, "-q"]
        if reuse:
            cmd += ["--settled", settled[scene]]
        for k, v in over.items():
            cmd += ["--set", f"{k}={v}"]
        t = time.time()
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        outcome, detail, ok = classify(p.returncode, out, a.max_residual)
        if outcome in ("refused", "unrecorded"):
            detail += (": " if detail else "") + (p.stderr.strip().splitlines()[0][:160] if p.stderr.strip() else "")
        return i, name, outcome, detail, ok, time.time() - t, " ".join(cmd)

    tally = {"runs": 0, "completed": 0, "unstable": 0, "refused": 0, "crash": 0, "garbage": 0, "unrecorded": 0}
    t0 = time.time()
    failures = []
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        for i, name, outcome, detail, ok, wall, cmd in ex.map(one, enumerate(todo)):
            tally["runs"] += 1
            tally[outcome] += 1
            print(f"{'ok  ' if ok else 'FAIL'} {outcome:9s} {wall:6.1f}s  {name}: {detail}", flush=True)
            if not ok:
                failures.append((name, cmd))
    print()
    print("tally: " + ", ".join(f"{k} {v}" for k, v in tally.items()) + f"  ({time.time() - t0:.0f} s, work {work})")
    for name, cmd in failures:
        print(f"FAILED: {name}\n  {cmd}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
