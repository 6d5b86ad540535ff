#!/usr/bin/python3
"""Design search (issue 37): gdsweep design on a synthetic response with a known constrained
optimum (design_fake_gdsweep.py stands in for `gdsweep sweep`), and one tiny real search.

    /usr/bin/python3 tests/sweeps/test_design.py BUILD/gdsweep [--only NAME] [--seed S]

Cases: optimum (TPE finds the constrained optimum, which a constraint moved away from the
unconstrained one, within its budget), seeded (a rerun from scratch makes the same choices; another
seed other ones), kill_resume (SIGKILL at moments drawn from --seed, resume: every run stored once,
the same designs as an uninterrupted search, a rerun of a finished search runs nothing),
undetermined (undetermined verdicts are counted as the plan says, and a search resting on many
says so), bad_plans (exit 2 naming key, value and rule; nothing written), real (the C++ `gdsweep
design` on tiny DEM runs: the store's columns, the report, the figures).
"""
import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.dirname(os.path.dirname(HERE))
FAKE = os.path.join(HERE, "design_fake_gdsweep.py")
PY = "/usr/bin/python3"

SYNTH = """
name = "synthetic"
base = "flat"
[set]
"time.dt" = 1e-6
[design]
seed = {seed}
sampler = "{sampler}"
batch = {batch}
startup_trials = 10
presets = {presets}
[design.params]
x = {{ range = [0.0, 1.0], step = 0.05 }}
n = {{ range = [1, 6] }}
c = {{ choices = ["a", "b"] }}
[design.band]
U_r = [0.5, 1.0]
f = [15.0]
seeds = {{ replicates = 2 }}
[design.constraints]
no_chaotic = true
undetermined = "{undetermined}"
max_undetermined_fraction = 0.25
{bounds}
[design.budget]
{budget}
"""

failures = []


def check(cond, what):
    print(("  ok   " if cond else "  FAIL ") + what)
    if not cond:
        failures.append(what)


def write_plan(folder, **kw):
    opts = dict(seed=7, sampler="tpe", batch=4, presets="[]", undetermined="infeasible", bounds="", evaluations=48)
    opts.update(kw)
    opts.setdefault("budget", f"evaluations = {opts['evaluations']}")
    path = os.path.join(folder, f"plan-{opts['seed']}-{opts['sampler']}-{opts['evaluations']}-{len(os.listdir(folder))}.toml")
    with open(path, "w") as fh:
        fh.write(SYNTH.format(**opts))
    return path


def design(plan, out, env_extra=None, binary=FAKE, wait=True, extra=()):
    env = dict(os.environ, PYTHONPATH=os.path.join(SRC, "analysis", "python"))
    env.update(env_extra or {})
    cmd = [PY, "-m", "gdsweep.design", plan, "-o", out, "--binary", binary, "--no-plot", "--progress", "none"] + list(extra)
    if not wait:
        return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)


def report(out):
    with open(os.path.join(out, "report.json")) as fh:
        return json.load(fh)


def choices(rep):
    return [(d["trial"], d["name"], json.dumps(d["params"], sort_keys=True)) for d in rep["designs"]]


def log_lines(path):
    return open(path).read().split() if os.path.exists(path) else []


def case_optimum(tmp, a):
    exact = 0
    seeds = [int(x) for x in a.optimum_seeds.split(",")]
    for seed in seeds:
        out = os.path.join(tmp, f"opt-{seed}")
        r = design(write_plan(tmp, seed=seed), out)
        check(r.returncode == 0, f"seed {seed}: the search ends with exit 0 (got {r.returncode}: {r.stderr[-300:]})")
        rep = report(out)
        best = rep["best"]
        check(rep["evaluations"] == 48 and best is not None, f"seed {seed}: 48 evaluations, as budgeted, and a best feasible design")
        if best is None:
            continue
        p = best["params"]
        exact += p == {"x": 0.5, "n": 4, "c": "b"}
        # the constrained optimum's objective: 1 - 0.09 + 0.1 + 0.0075 = 1.0175; x 0.45 or n 3/5 cost >= 0.0325
        check(best["result"]["feasible"] and p["x"] <= 0.5 and abs(best["result"]["objective"] - 1.0175) < 0.035,
              f"seed {seed}: the best is feasible and within one grid step of the constrained optimum (got {p})")
        # the constraint mattered: every design better than the best was cut off by its chaotic runs
        beyond = [d for d in rep["designs"] if d["result"]["objective"] is not None and d["result"]["objective"] > best["result"]["objective"]]
        check(beyond and all(not d["result"]["feasible"] and d["result"]["chaotic"] > 0 for d in beyond),
              f"seed {seed}: every design better than the best is infeasible for its chaotic runs ({len(beyond)} of them)")
        check(len(best["band"]) == 2 and all(c["eta_std"] is not None and c["eta_std"] > 0 for c in best["band"]),
              f"seed {seed}: the best design's band table has both cells with their seed scatter")
        check(best["name"] in rep["front"] and len(rep["front"]) >= 2,
              f"seed {seed}: the front holds the best design and a better, infeasible one ({len(rep['front'])} designs)")
    need = (2 * len(seeds) + 2) // 3
    check(exact >= need, f"the exact constrained optimum x 0.5, n 4, c b found with {exact} of {len(seeds)} seeds (>= {need})")
    # the random sampler with the same budget: the comparison the README states
    out_r = os.path.join(tmp, "opt-random")
    design(write_plan(tmp, sampler="random", seed=seeds[0]), out_r)
    rr = report(out_r)
    print(f"  note: random sampler, seed {seeds[0]}, same budget: best feasible {rr['best']['params'] if rr['best'] else None} "
          f"objective {rr['best']['result']['objective'] if rr['best'] else float('nan'):.4f}")


def case_seeded(tmp, _a):
    plan = write_plan(tmp, evaluations=16)
    a, b = os.path.join(tmp, "seed-a"), os.path.join(tmp, "seed-b")
    design(plan, a)
    design(plan, b)
    check(choices(report(a)) == choices(report(b)) and len(choices(report(a))) == 16,
          "the same plan and seed in two fresh folders: the same 16 designs in the same order")
    c = os.path.join(tmp, "seed-c")
    design(write_plan(tmp, seed=8, evaluations=16), c)
    check(choices(report(c)) != choices(report(a)), "another seed: other designs")


def case_kill_resume(tmp, a):
    plan = write_plan(tmp, evaluations=24)
    ref = os.path.join(tmp, "kill-ref")
    design(plan, ref)
    out = os.path.join(tmp, "kill")
    logf = os.path.join(tmp, "kill.log")
    env = {"FAKE_LOG": logf, "FAKE_DELAY": "0.02"}
    rng = random.Random(a.seed)
    kills = 0
    for _ in range(a.kills):
        p = design(plan, out, env, wait=False)
        time.sleep(rng.uniform(0.3, 2.5))
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            kills += 1
        p.wait()
        time.sleep(0.3)  # the fake sweep gets its SIGTERM (PR_SET_PDEATHSIG) and exits
    r = design(plan, out, env)
    check(kills >= 3, f"the search was killed mid-way {kills} times (seed {a.seed})")
    check(r.returncode == 0, f"the resumed search ends with exit 0 (got {r.returncode}: {r.stderr[-300:]})")
    words = log_lines(logf)
    stored = [w for k, w in zip(words[::2], words[1::2]) if k == "stored"]
    check(len(stored) == len(set(stored)), f"no run was stored twice ({len(stored)} stores, {len(set(stored))} runs)")
    check(choices(report(out)) == choices(report(ref)), "the killed and resumed search made the same 24 choices as an uninterrupted one")
    ref_runs = set(os.listdir(os.path.join(ref, "sweep", "runs")))
    check(set(os.listdir(os.path.join(out, "sweep", "runs"))) == ref_runs,
          f"and holds the same {len(ref_runs)} runs, no more")
    # a second search on the folder while one runs: refused with exit 6, the first goes on
    p = design(write_plan(tmp, evaluations=28), out, dict(env, FAKE_DELAY="0.5"), wait=False)  # 4 designs more: 8 s of runs
    time.sleep(1.5)
    r2 = design(plan, out, env)
    p.wait()
    check(r2.returncode == 6 and "in use by another gdsweep design" in r2.stderr and p.returncode == 0,
          f"a second search on the folder is refused with exit 6 while the first runs ({r2.returncode}, {r2.stderr.strip()[-120:]})")
    before = len(log_lines(logf))
    r = design(plan, out, env)
    check(r.returncode == 0 and len(log_lines(logf)) == before and choices(report(out)) == choices(report(ref)),
          "a rerun of the finished search runs nothing and reports the same designs")
    # a larger budget goes on from the stored designs (replay), running only the new ones
    more = write_plan(tmp, evaluations=32)
    r = design(more, out, env)
    words = log_lines(logf)[before:]
    new = [w for k, w in zip(words[::2], words[1::2]) if k == "stored"]
    rep = report(out)
    check(r.returncode == 0 and rep["evaluations"] == 32 and choices(rep)[:24] == choices(report(ref)),
          "raising the budget to 32 replays the first 24 designs and adds 8")
    check(len(new) <= 8 * 4 and not (set(new) & ref_runs), f"and runs only new points ({len(new)} runs, none stored before)")


def case_budget(tmp, _a):
    # the fake's runs take wall_time_s = 1: the flat preset costs 4 CPU s, a design 4
    out = os.path.join(tmp, "cpu")
    r = design(write_plan(tmp, presets='["flat"]', batch=2, budget="cpu_s = 30"), out)
    rep = report(out)
    last = rep["designs"][-2:]
    before = rep["cpu_s_runs"] - sum(d["result"]["cpu_s"] for d in last if d["name"] not in {e["name"] for e in rep["designs"][:-2]})
    check(r.returncode == 0 and rep["cpu_s_runs"] >= 30 and before < 30,
          f"cpu_s = 30: batches go on while the runs' CPU (presets included) is below it ({before:g} s before the last batch, "
          f"{rep['cpu_s_runs']:g} s after it, {rep['evaluations']} evaluations)")
    check(rep["presets"] and rep["presets"][0]["result"]["objective"] is not None, "the preset is evaluated on the band")


def case_undetermined(tmp, _a):
    env = {"FAKE_UNDETERMINED": "1"}
    out = os.path.join(tmp, "und-feasible")
    design(write_plan(tmp, undetermined="feasible", evaluations=24), out, env)
    rep = report(out)
    und = [d for d in rep["designs"] if d["params"]["x"] < 0.3 and d["result"]["objective"] is not None]
    check(und and all(not d["result"]["verified"] for d in und),
          f"undetermined counted as feasible: the {len(und)} designs resting on undetermined runs are unverified")
    check(rep["best"] is None or rep["best"]["params"]["x"] >= 0.3, "and none of them is the best feasible design")
    out2 = os.path.join(tmp, "und-infeasible")
    design(write_plan(tmp, undetermined="infeasible", evaluations=24), out2, env)
    rep2 = report(out2)
    und2 = [d for d in rep2["designs"] if d["params"]["x"] < 0.3 and d["result"]["objective"] is not None]
    check(und2 and all(not d["result"]["feasible"] for d in und2), "undetermined counted as infeasible: those designs are infeasible")
    # a search whose constraint is mostly undetermined says so
    plan3 = write_plan(tmp, undetermined="feasible", evaluations=8).replace(".toml", "")
    text = open(plan3 + ".toml").read().replace("x = { range = [0.0, 1.0], step = 0.05 }", "x = { range = [0.0, 0.25], step = 0.05 }")
    open(plan3 + "-low.toml", "w").write(text)
    out3 = os.path.join(tmp, "und-many")
    r = design(plan3 + "-low.toml", out3, env)
    rep3 = report(out3)
    check(any("undetermined" in w and "unverified" in w for w in rep3["warnings"]) and rep3["best"] is None
          and "WARNING" in r.stdout, f"all runs undetermined: the report warns and names no best feasible design ({rep3['warnings']})")


BAD = [
    ("no [design]", "name = 'x'\n", "design", "(missing)"),
    ("unknown design key", "[design]\nbudgt = 1\n", "design.budgt", "did you mean budget"),
    ("axes", "[axes]\nU_r = [1.0]\n[design]\n", "axes", "no [axes]"),
    ("empty range", "[design.params]\nx = { range = [1.0, 1.0] }\n[design.band]\nU_r = [1.0]\nf = [15.0]\n[design.budget]\nevaluations = 2\n",
     "design.params.x.range", "low < high"),
    ("band key as param", "[design.params]\nU_r = { range = [0.5, 1.0] }\n", "design.params.U_r", "the band sets"),
    ("bad quantity", "[design.params]\nx = { range = [0.0, 1.0] }\n[design.band]\nU_r = [1.0]\nf = [15.0]\n[design.objective]\nquantity = \"etta\"\n",
     "design.objective.quantity", "did you mean eta"),
    ("no budget", "[design.params]\nx = { range = [0.0, 1.0] }\n[design.band]\nU_r = [1.0]\nf = [15.0]\n", "design.budget", "(missing)"),
    ("unknown scene key (the binary's rule)", "[design.params]\nzz = { range = [0.0, 1.0] }\n[design.band]\nU_r = [1.0]\nf = [15.0]\n[design.budget]\nevaluations = 2\n",
     "zz", "unknown key"),
    ("bad step", "[design.params]\nx = { range = [0.0, 1.0], step = 0.3 }\n", "design.params.x.step", "whole steps"),
]


def case_bad_plans(tmp, _a):
    for what, text, key, rule in BAD:
        plan = os.path.join(tmp, "bad.toml")
        open(plan, "w").write(text)
        out = os.path.join(tmp, "bad-out")
        r = design(plan, out)
        msg = r.stderr.strip()
        check(r.returncode == 2 and key in msg and rule in msg and not os.path.exists(out),
              f"{what}: exit 2, names {key!r} and the rule, writes nothing (got {r.returncode}: {msg[-200:]})")


REAL = """
name = "tiny-design"
base = "obstacles"
[set]
"particles.count" = 20
"time.dt" = 5e-7
"time.duration" = 0.2
"time.transient" = 0.05
"record.signals" = ["z"]
"record.sample_rate" = 500.0
[design]
seed = 3
batch = 2
startup_trials = 2
presets = ["flat"]
[design.params]
"obstacles.radius_r" = { range = [0.2, 0.5], step = 0.05 }
"obstacles.layers" = { range = [1, 3] }
[design.band]
U_r = [1.0]
f = [15.0]
[design.constraints]
no_chaotic = false
[[design.constraints.bounds]]
quantity = "mass_ratio"
max = 5.0
[design.budget]
evaluations = 3
"""


def case_real(tmp, a):
    import h5py
    plan = os.path.join(tmp, "real.toml")
    open(plan, "w").write(REAL)
    out = os.path.join(tmp, "real")
    r = subprocess.run([a.binary, "design", plan, "-o", out, "--threads", "1", "--progress", "none"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"gdsweep design (the C++ command) ends with exit 0 (got {r.returncode}: {r.stderr[-400:]})")
    if r.returncode != 0:
        return
    sys.path.insert(0, os.path.join(SRC, "analysis", "python"))
    from gdsweep import design as d
    with h5py.File(os.path.join(out, "sweep", "store.h5"), "r") as f:
        cols = set(f["summary"])
        n = len(f["summary/id"])
    missing = [c for c in d.RESULT_COLUMNS if c not in cols]
    check(not missing, f"every quantity a design may name is a column of the real store (missing: {missing})")
    rep = d.open_design(out)
    check(rep["evaluations"] == 3 and rep["best"] is not None and rep["presets"] and rep["presets"][0]["name"] == "flat",
          "the report holds 3 evaluations, a best design and the preset")
    names = {x["name"] for x in rep["designs"]}
    check(n == len(names) + 1, f"the store holds one run per distinct design and the preset ({n} rows, {len(names)} designs)")
    with h5py.File(os.path.join(out, "sweep", "store.h5"), "r") as f:
        radius = dict(zip([v.decode() for v in f["summary/name"][:]], f["summary/obstacles.radius_r"][:]))
    best = rep["best"]
    check(abs(radius[best["name"]] - best["params"]["obstacles.radius_r"]) < 1e-9,
          "the store's obstacles.radius_r of the best design's run is the design's")
    for fig in ("design_front.png", "design_cavities.png"):
        check(os.path.getsize(os.path.join(out, fig)) > 1000 if os.path.exists(os.path.join(out, fig)) else False, f"{fig} written")
    r = subprocess.run([a.binary, "design", plan, "-o", out, "--threads", "1", "--progress", "none", "--no-plot"],
                       capture_output=True, text=True, timeout=120)
    check(r.returncode == 0 and "batch" not in r.stderr, "a rerun spawns no sweep: every design is in the store")


CASES = {"optimum": case_optimum, "seeded": case_seeded, "kill_resume": case_kill_resume,
         "budget": case_budget, "undetermined": case_undetermined, "bad_plans": case_bad_plans, "real": case_real}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--only", default="")
    ap.add_argument("--seed", type=int, default=37)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--optimum-seeds", default="1,2,3", help="sampler seeds of the optimum case (exact optimum in >= 2/3 of them)")
    a = ap.parse_args()
    a.binary = os.path.abspath(a.binary)
    tmp = tempfile.mkdtemp(prefix="gdsweep-test-design-")
    try:
        for name, fn in CASES.items():
            if a.only and a.only not in name:
                continue
            print(name)
            sub = os.path.join(tmp, name)
            os.makedirs(sub)
            fn(sub, a)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(failures)} failure(s)" if failures else "all passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
