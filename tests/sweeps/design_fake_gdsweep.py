#!/usr/bin/python3
"""A stand-in for `gdsweep sweep` in the design-search tests: a synthetic response with a known
constrained optimum instead of DEM runs, written as a sweep store that gdsweep.open_sweep reads.

    design_fake_gdsweep.py sweep PLAN -o DIR [--threads N] [--progress P] [--dry-run]

The free keys are x (float in [0, 1]), n (integer) and c ("a" or "b"); a point also has name,
U_r, f and seed (and geometry for a preset). Response of one run:
    eta = 1 - (x - 0.8)^2 - 0.05 (n - 4)^2 + (0.1 if c == "b") + 0.002 (seed - 1.5) + 0.01 U_r
    mass_ratio = 1 + x
    chaos_verdict = chaotic when x > 0.5 and U_r >= 1; undetermined when FAKE_UNDETERMINED is set
                    and x < 0.3; else periodic
So the unconstrained optimum (x = 0.8, n = 4, c = b) is cut off by the no-chaos constraint, and
the constrained one is x = 0.5, n = 4, c = b. A preset point (geometry = ...) gets x = 0.1, n = 1, c = a.

Like the real sweep, each run is stored once (DIR/runs/<id>.json, temporary file + rename), a
stored run is never run again, and the store is rewritten (temporary file + rename) after every
run. FAKE_LOG names a file where "start ID" and "stored ID" lines are appended; FAKE_DELAY is the
seconds a run takes (default 0). SIGTERM/SIGINT: exit 5 at once (the run in progress is not stored).
"""
import hashlib
import json
import os
import signal
import sys
import time
import tomllib

import h5py
import numpy as np

FREE = {"x": float, "n": int, "c": str}
KNOWN = set(FREE) | {"name", "U_r", "f", "seed", "geometry"}
RESULTS = {"eta": "loss factor", "mass_ratio": "effective mass ratio", "wall_time_s": "wall time",
           "chaos_verdict": "verdict"}


def response(p):
    if "geometry" in p:
        x, n, c = 0.1, 1, "a"
    else:
        x, n, c = float(p["x"]), int(p["n"]), p["c"]
    u = float(p["U_r"])
    eta = 1 - (x - 0.8) ** 2 - 0.05 * (n - 4) ** 2 + (0.1 if c == "b" else 0.0) + 0.002 * (int(p["seed"]) - 1.5) + 0.01 * u
    if x > 0.5 and u >= 1.0:
        verdict = "chaotic"
    elif os.environ.get("FAKE_UNDETERMINED") and x < 0.3:
        verdict = "undetermined"
    else:
        verdict = "periodic"
    return {"eta": eta, "mass_ratio": 1 + x, "chaos_verdict": verdict, "wall_time_s": 1.0}


def run_id(p):
    return hashlib.sha1(json.dumps(p, sort_keys=True).encode()).hexdigest()[:16]


def log(line):
    path = os.environ.get("FAKE_LOG")
    if path:
        with open(path, "a") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())


def write_store(folder, plan_text, points):
    rows = []
    for p in points:
        rid = run_id(p)
        f = os.path.join(folder, "runs", rid + ".json")
        res = json.load(open(f)) if os.path.exists(f) else None
        rows.append((rid, p, res))
    tmp = os.path.join(folder, "store.h5.tmp")
    with h5py.File(tmp, "w") as h:
        h.attrs["format"] = "gdsweep-sweep"
        h.attrs["plan"] = plan_text
        h.attrs["name"] = "fake"
        s = h.create_group("summary")

        def text(name, vals):
            s.create_dataset(name, data=np.array([v.encode() for v in vals], dtype="S64"))

        text("id", [r[0] for r in rows])
        text("status", ["completed" if r[2] else "pending" for r in rows])
        text("reason", ["" for _ in rows])
        text("name", [r[1].get("name", "") for r in rows])
        text("geometry", [r[1].get("geometry", "base") for r in rows])
        text("c", [str(r[1].get("c", "")) for r in rows])
        for k in ("U_r", "f", "seed", "x", "n"):
            s.create_dataset(k, data=np.array([float(r[1].get(k, np.nan)) for r in rows]))
        for k, d in RESULTS.items():
            if k == "chaos_verdict":
                text(k, [r[2][k] if r[2] else "" for r in rows])
            else:
                s.create_dataset(k, data=np.array([r[2][k] if r[2] else np.nan for r in rows]))
            s[k].attrs["description"] = d
    os.replace(tmp, os.path.join(folder, "store.h5"))


def main(argv):
    if len(argv) < 2 or argv[0] != "sweep":
        print(f"fake gdsweep: only `sweep` ({argv})", file=sys.stderr)
        return 2
    plan_path, folder, dry = argv[1], None, "--dry-run" in argv
    if "-o" in argv:
        folder = argv[argv.index("-o") + 1]
    text = open(plan_path).read()
    plan = tomllib.loads(text)
    points = plan.get("points", [])
    for i, p in enumerate(points):
        for k, v in p.items():
            if k not in KNOWN:
                print(f"gdsweep: error: points[{i}].{k} = {v}: unknown key", file=sys.stderr)
                return 2
    if dry:
        print(f"{len(points)} runs")
        return 0
    signal.signal(signal.SIGTERM, lambda *_: os._exit(5))
    signal.signal(signal.SIGINT, lambda *_: os._exit(5))
    os.makedirs(os.path.join(folder, "runs"), exist_ok=True)
    write_store(folder, text, points)
    delay = float(os.environ.get("FAKE_DELAY", "0"))
    for p in points:
        rid = run_id(p)
        f = os.path.join(folder, "runs", rid + ".json")
        if os.path.exists(f):
            continue
        log(f"start {rid}")
        if delay:
            time.sleep(delay)
        with open(f + ".tmp", "w") as fh:
            json.dump(response(p), fh)
        os.replace(f + ".tmp", f)
        log(f"stored {rid}")
        write_store(folder, text, points)
    write_store(folder, text, points)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
