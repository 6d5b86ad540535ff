#!/usr/bin/python3
"""Run time against error: the time step, the velocity estimate, the neighbour skin and the run
lengths of `gdsweep run` (issue 3, part 3).

For every (preset, U, dt, velocity estimate) the script runs >= 4 replicate seeds, each from the
same settled packing per (preset, seed), and compares the seed means of eta and m/m_p with those at
the paper's step (8.75e-8 s, half_step velocity estimate: the paper's scheme). A difference counts
as an error only when it is larger than the seed scatter (2 standard errors of the difference of
the two means) and larger than 1 % of the reference value. The energy-balance relative residual
(MODEL.md section 6) is reported as well: it needs no reference.

Then, at the recommended step, a neighbour-skin variation and a run-length variation (transient and
measured periods, against a long run at the same step) are measured.

Outputs in --out (default: this folder): runs.csv (one row per run), summary.csv, table.md,
pareto.png, recommendation.md. Runs are cached in --work (HDF5 files): a re-run of the script
only runs what is missing, so it can be interrupted and resumed.

    /usr/bin/python3 tests/bench/study/dt_study.py --gdsweep build/gdsweep            # full study
    /usr/bin/python3 tests/bench/study/dt_study.py --gdsweep build/gdsweep --quick    # smoke run (~1 min)
    /usr/bin/python3 tests/bench/study/dt_study.py --gdsweep build/gdsweep --regime dense   # dense beds

--regime dense measures the same errors in barely lifted beds (f = 10 Hz, A_G/g = 1.2-2.1, where
the packaged chaos map spends half its time), `predicted` only, without the variations: what a
larger step would cost there (issue 14: a step that follows the run's own stability bound).
Its outputs go to dense/ in this folder.

--regime rule tests time.step_rule = "impact" (MODEL.md eq. 7): in cells across the drive's impact
speeds (f = 10-20 Hz, A_G/g 1.2-3), the rule's stretched step and the fixed default 1e-6 s against
the paper's step, the same tolerance test. References already measured by the driven or dense
study are taken from their runs.csv. Outputs in rule/.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

PAPER_DT = 8.75e-8
REF_VEL = "half_step"
VELS = ["half_step", "predicted"]
HERE = os.path.dirname(os.path.abspath(__file__))


# ----------------------------------------------------------------------------------------------
# The plan
# ----------------------------------------------------------------------------------------------
def make_plan(quick):
    """List of run descriptions (dicts). 'group' is grid (dt study), skin or length."""
    runs = []
    if quick:
        seeds = [1, 2]
        base = dict(duration=0.27, transient=0.06)
        cells = [("flat", 0.75, [5e-7, 2e-6])]
    else:
        seeds = [1, 2, 3, 4]
        # 15 measured periods after a 3-period transient (see README: the budget).
        base = dict(duration=1.2, transient=0.2)
        coarse = [1e-6, 2e-6, 3e-6]
        cells = [("flat", 0.75, [5e-7] + coarse), ("flat", 0.5, coarse), ("flat", 1.0, coarse),
                 ("cone", 0.75, coarse), ("obstacles", 0.75, coarse)]
        # Intermediate steps, predicted only: is a difference at 1e-6 a step error (it shrinks
        # with dt) or scatter?
        extra = [("flat", 0.75, 2e-7), ("cone", 0.75, 2e-7), ("cone", 0.75, 5e-7), ("obstacles", 0.75, 5e-7)]
    for preset, U, dts in cells:
        for seed in seeds:
            runs.append(dict(group="grid", preset=preset, U_r=U, dt=PAPER_DT, vel=REF_VEL, seed=seed, skin_r="", **base))
            for dt in dts:
                for vel in VELS:
                    runs.append(dict(group="grid", preset=preset, U_r=U, dt=dt, vel=vel, seed=seed, skin_r="", **base))
    if not quick:
        for preset, U, dt in extra:
            for seed in seeds:
                runs.append(dict(group="grid", preset=preset, U_r=U, dt=dt, vel="predicted", seed=seed, skin_r="", **base))
    return runs, seeds, base


def make_dense_plan():
    """Barely lifted beds at f = 10 Hz (the chaos map's slowest cells), 4 seeds, the same 1.2 s /
    0.2 s runs (10 measured periods after 2), steps up to 4e-6 s with `predicted`."""
    seeds = [1, 2, 3, 4]
    base = dict(duration=1.2, transient=0.2, f=10.0)
    runs = []
    for preset, U in (("flat", 0.5), ("flat", 1.0), ("cone", 0.5)):
        for seed in seeds:
            runs.append(dict(group="grid", preset=preset, U_r=U, dt=PAPER_DT, vel=REF_VEL, seed=seed, skin_r="", **base))
            for dt in (1e-6, 2e-6, 3e-6, 4e-6):
                runs.append(dict(group="grid", preset=preset, U_r=U, dt=dt, vel="predicted", seed=seed, skin_r="", **base))
    return runs, seeds, base


RULE_CELLS = [  # (preset, U/r, f, seeds): stretch 1.3-2 (eq. 7), from a bed at rest to A_G/g ~ 3
    ("flat", 0.5, 10.0, 4), ("cone", 0.5, 10.0, 4), ("obstacles", 0.5, 10.0, 4),
    # 8 seeds: with 4 the rule's m/m_p was 0.0100 off the reference against a tolerance of
    # 0.0096 (2 se), while the dense study's steps 1e-6 to 3e-6 s were off by 0.0047, 0.008 and
    # 0.0035, no trend with dt; 4 more seeds (README, "The impact step rule")
    ("flat", 1.0, 10.0, 8), ("cone", 1.0, 10.0, 4),
    ("flat", 0.5, 12.5, 4), ("flat", 0.5, 17.5, 4), ("flat", 1.5, 17.5, 4), ("flat", 0.5, 20.0, 4), ("flat", 0.1, 15.0, 4),
    ("flat", 0.1, 10.0, 4)]  # a bed at rest (A_G/g ~ 0.2): the largest stretch, 2


def make_rule_plan():
    """Per cell and seed: the reference, the fixed default (1e-6 s) and the impact rule on the
    default (time.dt = 1e-6 s stretched), 1.2 s / 0.2 s, `predicted`. One more run at a cell
    where the rule does not stretch (flat, U = 0.75r, 15 Hz): it must equal the default's."""
    seeds = [1, 2, 3, 4]
    base = dict(duration=1.2, transient=0.2)
    runs = []
    for preset, U, f, n in RULE_CELLS:
        for seed in range(1, n + 1):
            cell = dict(group="grid", preset=preset, U_r=U, seed=seed, skin_r="", f=f, **base)
            runs.append(dict(cell, dt=PAPER_DT, vel=REF_VEL))
            runs.append(dict(cell, dt=1e-6, vel="predicted"))
            runs.append(dict(cell, dt=1e-6, vel="predicted", rule="impact"))
    for rule in ("", "impact"):
        runs.append(dict(group="unstretched", preset="flat", U_r=0.75, seed=1, skin_r="", f=15.0, dt=1e-6, vel="predicted", rule=rule, **base))
    return runs, seeds, base


def variation_plan(quick, seeds, base, dt, vel):
    """Skin and run-length variation at the chosen step (flat, U = 0.75r)."""
    runs = []
    skins = [0.1, 0.6] if quick else [0.1, 0.6, 1.0]
    lengths = ([(0.27, 0.06), (0.6, 0.2)] if quick else
               [(1.2, 0.2), (1.5, 0.5), (2.2, 0.2), (3.0, 1.0), (6.0, 2.0)])
    for seed in seeds:
        for s in skins:
            runs.append(dict(group="skin", preset="flat", U_r=0.75, dt=dt, vel=vel, seed=seed, skin_r=s, **base))
        for d, tr in lengths:
            runs.append(dict(group="length", preset="flat", U_r=0.75, dt=dt, vel=vel, seed=seed, skin_r="", duration=d, transient=tr))
    return runs


def frequency(r):
    return float(r.get("f", 15.0))


def run_id(r):
    skin = f"_skin{r['skin_r']}" if r["skin_r"] != "" else ""
    f = f"_f{frequency(r):g}" if frequency(r) != 15.0 else ""  # 15 Hz ids as before (the cache)
    rule = f"_rule-{r['rule']}" if r.get("rule") else ""
    return (f"{r['preset']}_U{r['U_r']}{f}_dt{r['dt']:.3g}_{r['vel']}{rule}_s{r['seed']}{skin}"
            f"_d{r['duration']}_t{r['transient']}")


# ----------------------------------------------------------------------------------------------
# Running
# ----------------------------------------------------------------------------------------------
def settled_path(work, preset, seed):
    return os.path.join(work, f"settled_{preset}_seed{seed}.h5")


def make_settled(gdsweep, work, preset, seed):
    """One cheap run per (preset, seed) that saves the settled packing (settle.dt automatic, which
    does not depend on U here: t_c(1 m/s)/20 is below half the stability bound for U <= 1r). Its
    short driven part is thrown away; it runs at the validated 1e-6 s (at 2e-6 s the cone's went
    unstable, exit 3, after the settled state was saved)."""
    path = settled_path(work, preset, seed)
    if os.path.exists(path):
        return
    out = os.path.join(work, f"settle_{preset}_seed{seed}.h5")
    cmd = [gdsweep, "run", preset, "-o", out, "--force", "-q", "--save-settled", path,
           "--set", f"seed={seed}", "--set", "time.dt=1e-6", "--set", "time.duration=0.14",
           "--set", "time.transient=0.06", "--set", "record.signals=\"none\""]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def command(gdsweep, work, r):
    out = os.path.join(work, run_id(r) + ".h5")
    cmd = [gdsweep, "run", r["preset"], "-o", out, "--force", "-q",
           "--settled", settled_path(work, r["preset"], r["seed"]),
           "--set", f"seed={r['seed']}",
           "--set", f"drive.amplitude_r={r['U_r']}", "--set", f"drive.frequency={frequency(r):g}",
           "--set", f"time.dt={r['dt']!r}", "--set", f"time.velocity_estimate=\"{r['vel']}\"",
           "--set", f"time.duration={r['duration']}", "--set", f"time.transient={r['transient']}",
           "--set", "record.signals=\"none\"", "--set", "record.energy_balance=true"]
    if r.get("rule"):
        cmd += ["--set", f"time.step_rule=\"{r['rule']}\""]
    if r["skin_r"] != "":
        cmd += ["--set", f"neighbor.skin_r={r['skin_r']}",
                "--set", f"neighbor.inner_skin_r={min(0.03, float(r['skin_r']))}"]
    return cmd, out


def read_result(out, rc):
    row = dict(exit_code=rc, status="", eta="", mass_ratio="", A_G_over_g="", relative_residual="",
               wall_time_s="", ns_per_particle_step="", dt_s="", steps="", failure_reason="")
    if rc == 2:
        row["status"] = "refused"
        return row
    if not os.path.exists(out):
        row["status"] = "missing"
        return row
    with h5py.File(out, "r") as f:
        st = f.attrs["status"]
        row["status"] = st.decode() if isinstance(st, bytes) else str(st)
        prov = f["provenance"].attrs
        for k in ("wall_time_s", "ns_per_particle_step", "dt_s", "steps"):
            row[k] = float(prov[k])
        if row["status"] == "unstable":
            fr = f["results"].attrs.get("failure_reason", "")
            row["failure_reason"] = fr.decode() if isinstance(fr, bytes) else str(fr)
            return row
        for k in ("eta", "mass_ratio", "A_G_over_g"):
            row[k] = float(f["results"][k][()])
        row["relative_residual"] = float(f["energy/relative_residual"][()])
    return row


def execute(gdsweep, work, runs, jobs, csv_path, other_csvs=(), borrow=lambda row: True):
    """Runs what is not in csv_path yet (longest first), appending rows as they finish. Rows of
    other_csvs (another regime's runs of the same ids) for which borrow(row) holds count as done
    and are copied over."""
    done = {}
    if os.path.exists(csv_path):
        with open(csv_path) as fh:
            for row in csv.DictReader(fh):
                done[row["id"]] = row
    wanted = {run_id(r) for r in runs}
    borrowed = []
    for path in other_csvs:
        with open(path) as fh:
            for row in csv.DictReader(fh):
                if row["id"] in wanted and row["id"] not in done and borrow(row):
                    done[row["id"]] = row
                    borrowed.append(row)
    todo = [r for r in runs if run_id(r) not in done]
    todo.sort(key=lambda r: -r["duration"] / r["dt"])
    fields = ["id", "group", "preset", "U_r", "dt", "vel", "seed", "skin_r", "duration", "transient",
              "exit_code", "status", "eta", "mass_ratio", "A_G_over_g", "relative_residual",
              "wall_time_s", "ns_per_particle_step", "dt_s", "steps", "failure_reason"]
    new_file = not os.path.exists(csv_path)
    fh = open(csv_path, "a", newline="")
    w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
    if new_file:
        w.writeheader()
    for row in borrowed:
        w.writerow(row)
    t0 = time.time()

    def one(r):
        cmd, out = command(gdsweep, work, r)
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        res = read_result(out, p.returncode)
        if p.returncode not in (0, 2, 3):
            print(f"  !! {run_id(r)}: exit {p.returncode}: {p.stderr.strip()[:300]}", file=sys.stderr)
        return r, res

    n = 0
    with ThreadPoolExecutor(max_workers=jobs) as ex:
        for r, res in ex.map(one, todo):
            n += 1
            row = dict(id=run_id(r), **{k: r[k] for k in ("group", "preset", "U_r", "dt", "vel", "seed", "skin_r", "duration", "transient")}, **res)
            w.writerow(row)
            fh.flush()
            done[row["id"]] = {k: str(v) for k, v in row.items()}
            print(f"[{n}/{len(todo)} {time.time() - t0:6.0f}s] {row['id']}: {row['status']} eta={row['eta']} "
                  f"m/mp={row['mass_ratio']} res={row['relative_residual']} wall={row['wall_time_s']}", flush=True)
    fh.close()
    return [dict(done[run_id(r)], group=r["group"], f=frequency(r), rule=r.get("rule", "")) for r in runs]


# ----------------------------------------------------------------------------------------------
# Analysis
# ----------------------------------------------------------------------------------------------
def fnum(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def mean_se(values):
    v = np.array([x for x in values if np.isfinite(x)])
    if len(v) == 0:
        return math.nan, math.nan, 0
    se = v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else math.nan
    return float(v.mean()), float(se), len(v)


def pooled_sd(groups, q):
    """Within-group standard deviation of quantity q pooled over the groups (each group: one
    setting, its replicate seeds). With 4 seeds a group's own SD is uncertain by about 40 %; the
    pooled value, over every setting of one (preset, U) cell, is the better estimate of the
    scatter of a chaotic response, on the assumption that the setting changes the mean more than
    the spread."""
    ss, dof = 0.0, 0
    for rs in groups:
        v = np.array([fnum(r[q]) for r in rs if r["status"] in ("completed", "converged_early")])
        v = v[np.isfinite(v)]
        if len(v) > 1:
            ss += float(((v - v.mean()) ** 2).sum())
            dof += len(v) - 1
    return math.sqrt(ss / dof) if dof > 0 else math.nan


def summarise(rows, key_fields, ref_of, cell_of=None):
    """Groups rows by key_fields; for each group the seed means and, against the group ref_of(key)
    returns, the differences with their standard errors. With cell_of, the standard errors use the
    seed scatter pooled over the groups with the same cell_of(key); without, each group's own."""
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in key_fields), []).append(r)
    pool = cell_of is not None
    cell_of = cell_of or (lambda k: ())
    cells = {}
    for key, rs in groups.items():
        cells.setdefault(cell_of(key), []).append(rs)
    pooled = {c: {"eta": pooled_sd(gs, "eta"), "mr": pooled_sd(gs, "mass_ratio")} for c, gs in cells.items()}
    stats = {}
    for key, rs in groups.items():
        ok = [r for r in rs if r["status"] in ("completed", "converged_early")]
        s = dict(zip(key_fields, key))
        s["runs"] = len(rs)
        s["completed"] = len(ok)
        s["unstable"] = sum(r["status"] == "unstable" for r in rs)
        s["refused"] = sum(r["status"] == "refused" for r in rs)
        s["eta"], s["eta_se"], n = mean_se([fnum(r["eta"]) for r in ok])
        s["mr"], s["mr_se"], _ = mean_se([fnum(r["mass_ratio"]) for r in ok])
        s["n"] = n
        s["eta_sd_pooled"] = pooled[cell_of(key)]["eta"]
        s["mr_sd_pooled"] = pooled[cell_of(key)]["mr"]
        s["AG"], _, _ = mean_se([fnum(r["A_G_over_g"]) for r in ok])
        s["abs_res"], _, _ = mean_se([abs(fnum(r["relative_residual"])) for r in ok])
        s["wall"], _, _ = mean_se([fnum(r["wall_time_s"]) for r in rs])
        s["ns_pps"], _, _ = mean_se([fnum(r["ns_per_particle_step"]) for r in rs])
        stats[key] = s
    for key, s in stats.items():
        ref = stats.get(ref_of(key))
        for q in ("eta", "mr"):
            if ref is None or s["completed"] < 2:
                s[f"d_{q}"] = s[f"d_{q}_se"] = s[f"d_{q}_rel"] = math.nan
                s[f"{q}_ok"] = False
                continue
            d = s[q] - ref[q]
            if pool:
                se = s[f"{q}_sd_pooled"] * math.sqrt(1.0 / s["n"] + 1.0 / ref["n"])
            else:
                se = math.hypot(s[f"{q}_se"], ref[f"{q}_se"])
            s[f"d_{q}"], s[f"d_{q}_se"] = d, se
            s[f"d_{q}_rel"] = d / abs(ref[q]) if ref[q] != 0 else math.nan
            tol = max(0.01 * abs(ref[q]), 2.0 * se)
            s[f"{q}_tol"] = tol
            s[f"{q}_ok"] = bool(abs(d) <= tol) and s["completed"] == s["runs"]
    return stats


def recommend(grid):
    """Per velocity estimate, the largest dt that is measured in every (preset, U) cell and passes
    in each (all runs completed, eta and m/m_p within tolerance); then the larger of the two.
    Smaller steps are not required to pass as well: with ~40 comparisons at 2 standard errors a
    few fail by chance, and a difference that does not shrink with dt is scatter, not step error
    (see README)."""
    best = {}
    cells = {(k[0], k[1]) for k in grid}
    for vel in VELS:
        chosen = PAPER_DT
        for dt in sorted({float(k[2]) for k in grid if k[3] == vel and float(k[2]) != PAPER_DT}):
            keys = [k for k in grid if k[3] == vel and float(k[2]) == dt]
            if {(k[0], k[1]) for k in keys} == cells and all(grid[k]["eta_ok"] and grid[k]["mr_ok"] for k in keys):
                chosen = dt
        best[vel] = chosen
    vel = max(VELS, key=lambda v: (best[v], v == "predicted"))
    return best[vel], vel, best


def fmt(x, p=4):
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{p}g}"


# The columns every step table shares after its key columns: one setting's runs against the
# reference of its cell (summarise), and whether it is within tolerance.
STAT_HEADER = ("ok/runs | wall (s) | ns/p-step | mean abs rel. residual | A_G/g | eta (mean ± se) | Δeta (± se) | "
               "m/m_p (mean ± se) | Δm/m_p (± se) | within tol.")
STAT_COLUMNS = STAT_HEADER.count("|") + 1


def stat_cells(s, ref):
    """The STAT_HEADER cells of one summarised setting (ref: the cell's reference, no deltas)."""
    verdict = "reference" if ref else ("yes" if s["eta_ok"] and s["mr_ok"] else
                                       ("unstable/refused" if s["completed"] < s["runs"] else
                                        "no (" + ", ".join(n for n, q in (("eta", "eta_ok"), ("m/m_p", "mr_ok")) if not s[q]) + ")"))
    return (f"{s['completed']}/{s['runs']} | {fmt(s['wall'], 3)} | {fmt(s['ns_pps'], 3)} | "
            f"{fmt(s['abs_res'], 2)} | {fmt(s['AG'], 3)} | {fmt(s['eta'])} ± {fmt(s['eta_se'], 2)} | "
            + ("" if ref else f"{fmt(s['d_eta'], 2)} ± {fmt(s['d_eta_se'], 2)}") + f" | {fmt(s['mr'])} ± {fmt(s['mr_se'], 2)} | "
            + ("" if ref else f"{fmt(s['d_mr'], 2)} ± {fmt(s['d_mr_se'], 2)}") + f" | {verdict}")


def step_table(key_header, rows):
    """A markdown table: the key columns (key_header, "a | b"), then STAT_HEADER; rows are
    (key cells, summarised setting, is the reference)."""
    n = key_header.count("|") + 1 + STAT_COLUMNS
    L = [f"| {key_header} | {STAT_HEADER} |", "|" + "---|" * n]
    for cells, s, ref in rows:
        L.append(f"| {cells} | {stat_cells(s, ref)} |")
    return L


def grid_table(grid, keys):
    """The markdown table of the step grid: each setting against the reference of its cell."""
    return "\n".join(step_table("preset | U/r | dt (s) | velocity estimate",
                                [(f"{k[0]} | {k[1]} | {float(k[2]):.3g} | {k[3]}", grid[k], float(k[2]) == PAPER_DT and k[3] == REF_VEL)
                                 for k in keys]))


def write_outputs(out, grid, var_skin, var_len, rows, rec, lengths_ref, converged):
    dt_rec, vel_rec, best = rec
    keys = sorted(grid, key=lambda k: (k[0], float(k[1]), k[3] != REF_VEL, float(k[2])))
    fields = ["preset", "U_r", "dt", "vel", "runs", "completed", "unstable", "refused", "wall", "ns_pps",
              "abs_res", "AG", "eta", "eta_se", "d_eta", "d_eta_se", "d_eta_rel", "eta_ok", "mr", "mr_se",
              "d_mr", "d_mr_se", "d_mr_rel", "mr_ok"]
    with open(os.path.join(out, "summary.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["group"] + fields)
        for k in keys:
            w.writerow(["grid"] + [grid[k].get(f, "") for f in fields])
        for name, st in (("skin", var_skin), ("length", var_len)):
            for k in sorted(st):
                w.writerow([name] + [st[k].get(f, "") for f in fields] + [k])

    table = grid_table(grid, keys)

    V = []
    V.append("| variation | value | ok/runs | wall (s) | ns/p-step | mean abs rel. residual | eta (mean ± se) | Δeta (± se) | m/m_p (mean ± se) | Δm/m_p (± se) | within tol. |")
    V.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, st, label in (("skin", var_skin, "skin_r = {}"), ("length", var_len, "duration {} s, transient {} s")):
        for k in sorted(st, key=lambda k: tuple(fnum(x) if x != "default" else -1.0 for x in k)):
            s = st[k]
            V.append(f"| {name} | {label.format(*k)} | {s['completed']}/{s['runs']} | {fmt(s['wall'], 3)} | {fmt(s['ns_pps'], 3)} | {fmt(s['abs_res'], 2)} | "
                     f"{fmt(s['eta'])} ± {fmt(s['eta_se'], 2)} | {fmt(s['d_eta'], 2)} ± {fmt(s['d_eta_se'], 2)} | "
                     f"{fmt(s['mr'])} ± {fmt(s['mr_se'], 2)} | {fmt(s['d_mr'], 2)} ± {fmt(s['d_mr_se'], 2)} | "
                     f"{'yes' if s['eta_ok'] and s['mr_ok'] else 'no'} |")
    vtable = "\n".join(V)
    with open(os.path.join(out, "table.md"), "w") as fh:
        fh.write("## Time step and velocity estimate (against dt = 8.75e-8 s, half_step)\n\n" + table + "\n\n")
        fh.write(f"## Skin and run lengths (flat, U = 0.75r, dt = {dt_rec:.3g} s, {vel_rec}; "
                 f"skin against the default skin, lengths against duration {lengths_ref[0]} s / transient {lengths_ref[1]} s)\n\n" + vtable + "\n")

    with open(os.path.join(out, "recommendation.md"), "w") as fh:
        fh.write(f"largest passing dt per velocity estimate: " + ", ".join(f"{v}: {best[v]:.3g} s" for v in VELS) + "\n\n")
        fh.write(f"recommended: dt = {dt_rec:.3g} s, velocity_estimate = {vel_rec}\n\n")
        if converged:
            fh.write(converged + "\n")

    plot(out, grid, keys)
    return table, vtable


def write_dense_outputs(out, grid, base):
    """table.md: the grid at f = 10 Hz; per cell the largest step whose every run completed and
    whose eta and m/m_p are within tolerance of the reference (no claim for the other cells)."""
    keys = sorted(grid, key=lambda k: (k[0], float(k[1]), k[3] != REF_VEL, float(k[2])))
    table = grid_table(grid, keys)
    lines = []
    for cell in sorted({(k[0], float(k[1])) for k in keys}):
        passing = [float(k[2]) for k in keys if (k[0], float(k[1])) == cell and k[3] == "predicted"
                   and grid[k]["eta_ok"] and grid[k]["mr_ok"]]
        lines.append(f"- {cell[0]}, U = {cell[1]:g}r: largest passing dt (predicted) "
                     + (f"{max(passing):.3g} s" if passing else "none"))
    with open(os.path.join(out, "table.md"), "w") as fh:
        fh.write(f"## Time step in barely lifted beds (f = {base['f']:g} Hz, duration {base['duration']} s, transient "
                 f"{base['transient']} s; against dt = 8.75e-8 s, half_step)\n\n" + table + "\n\n" + "\n".join(lines) + "\n")
    print(table)
    print("\n".join(lines))


def rule_study(gdsweep, work, out, jobs):
    """--regime rule: the impact rule against the paper's step and against the fixed default."""
    runs, seeds, base = make_rule_plan()
    pairs = sorted({(r["preset"], r["seed"]) for r in runs})
    with ThreadPoolExecutor(max_workers=jobs) as ex:
        list(ex.map(lambda p: make_settled(gdsweep, work, *p), pairs))
    # Only the references (hours of the paper's step) are taken over; every other run is run here,
    # so that the wall times compared were measured in one run of the study.
    others = [os.path.join(HERE, "runs.csv"), os.path.join(HERE, "dense", "runs.csv")]
    rows = execute(gdsweep, work, runs, jobs, os.path.join(out, "runs.csv"), others,
                   borrow=lambda row: float(row["dt"]) == PAPER_DT)
    # The settled packings are made again whenever the work folder is new: the fixed-step runs the
    # dense study holds too must come out the same to the last digit, or its references would not
    # be of the same packings.
    cached = {}
    with open(os.path.join(HERE, "dense", "runs.csv")) as fh:
        for row in csv.DictReader(fh):
            cached[row["id"]] = row
    same = [(r["id"], r["eta"] == cached[r["id"]]["eta"] and r["mass_ratio"] == cached[r["id"]]["mass_ratio"])
            for r in rows if r["id"] in cached and float(r["dt"]) != PAPER_DT]
    for r in rows:
        r["setting"] = "reference" if float(r["dt"]) == PAPER_DT else ("impact rule" if r["rule"] else "fixed 1e-6 s")
        r["f"] = str(r["f"])
    grid = summarise([r for r in rows if r["group"] == "grid"], ("preset", "U_r", "f", "setting"),
                     lambda k: (k[0], k[1], k[2], "reference"), lambda k: (k[0], k[1], k[2]))
    dts = {}
    for r in rows:
        if r["group"] == "grid" and r["status"] in ("completed", "converged_early"):
            dts.setdefault((r["preset"], r["U_r"], r["f"], r["setting"]), set()).add(float(r["dt_s"]))
    order = {"reference": 0, "fixed 1e-6 s": 1, "impact rule": 2}
    keys = sorted(grid, key=lambda k: (float(k[2]), k[0], float(k[1]), order[k[3]]))
    L = step_table("preset | U/r | f (Hz) | step | dt (s)",
                   [(f"{k[0]} | {k[1]} | {float(k[2]):g} | {k[3]} | " + "/".join(f"{d:.4g}" for d in sorted(dts.get(k, []))),
                     grid[k], k[3] == "reference") for k in keys])
    lines = []
    for cell in sorted({k[:3] for k in keys}, key=lambda c: (float(c[2]), c[0], float(c[1]))):
        fx, rl = grid.get(cell + ("fixed 1e-6 s",)), grid.get(cell + ("impact rule",))
        if fx and rl:
            lines.append(f"- {cell[0]}, U = {float(cell[1]):g}r, {float(cell[2]):g} Hz: rule "
                         + ("within tolerance" if rl["eta_ok"] and rl["mr_ok"] else "OUTSIDE tolerance or unstable")
                         + f", fixed 1e-6 s " + ("within" if fx["eta_ok"] and fx["mr_ok"] else "outside")
                         + f"; wall time fixed / rule = {fx['wall'] / rl['wall']:.2f}")
    un = sorted((r for r in rows if r["group"] == "unstretched"), key=lambda r: r["rule"])
    if len(un) == 2:
        equal = un[0]["eta"] == un[1]["eta"] and un[0]["mass_ratio"] == un[1]["mass_ratio"]
        lines.append(f"- flat, U = 0.75r, 15 Hz (drive impact speed above the reference: no stretch): rule dt = {fnum(un[1]['dt_s']):.6g} s; "
                     f"eta and m/m_p {'equal to' if equal else 'DIFFERENT FROM'} the fixed step's to the last digit ({un[1]['eta']}, {un[1]['mass_ratio']})")
    if same:
        lines.append(f"- fixed-step runs equal to the dense study's to the last digit (same packings as its references): "
                     f"{sum(ok for _, ok in same)} of {len(same)}")
    with open(os.path.join(out, "table.md"), "w") as fh:
        fh.write(f"## The impact step rule (time.step_rule = \"impact\", time.dt = 1e-6 s, predicted; duration {base['duration']} s, "
                 f"transient {base['transient']} s; against dt = 8.75e-8 s, half_step)\n\n" + "\n".join(L) + "\n\n" + "\n".join(lines) + "\n")
    print("\n".join(L))
    print("\n".join(lines))


def plot(out, grid, keys):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    markers = {"flat": "o", "cone": "^", "obstacles": "s"}
    colours = {0.5: "tab:blue", 0.75: "tab:orange", 1.0: "tab:green"}
    for (preset, U, vel) in sorted({(k[0], float(k[1]), k[3]) for k in keys}):
        ks = sorted([k for k in keys if k[0] == preset and float(k[1]) == U and (k[3] == vel or float(k[2]) == PAPER_DT)],
                    key=lambda k: float(k[2]))
        ks = [k for k in ks if grid[k]["completed"] == grid[k]["runs"] and grid[k]["completed"] > 0]
        if not ks:
            continue
        wall = [grid[k]["wall"] for k in ks]
        ls = "-" if vel == "predicted" else "--"
        kw = dict(marker=markers.get(preset, "x"), color=colours.get(U, "k"), ls=ls, mfc="none" if vel == "half_step" else None,
                  label=f"{preset} U={U}r {vel}")
        axes[0].plot(wall, [grid[k]["abs_res"] for k in ks], **kw)
        for ax, q in ((axes[1], "eta"), (axes[2], "mr")):
            kk = [k for k in ks if float(k[2]) != PAPER_DT]
            if not kk:
                continue
            ax.errorbar([grid[k]["wall"] for k in kk], [abs(grid[k][f"d_{q}"]) for k in kk],
                        yerr=[2 * grid[k][f"d_{q}_se"] for k in kk], capsize=2, **kw)
    axes[0].set_ylabel("mean |energy-balance relative residual|")
    axes[1].set_ylabel("|Δeta| vs paper dt (bars: 2 se of the difference)")
    axes[2].set_ylabel("|Δ m/m_p| vs paper dt (bars: 2 se)")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title("energy residual (no reference needed)")
    axes[1].set_title("loss factor")
    axes[2].set_title("apparent mass")
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle("gdsweep: wall time against error (points: dt; solid: predicted, dashed/open: half_step)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pareto.png"), dpi=110)


# ----------------------------------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gdsweep", default=os.path.join(HERE, "../../../build/gdsweep"))
    ap.add_argument("--quick", action="store_true", help="smoke run: flat only, 2 seeds, short runs")
    ap.add_argument("--jobs", type=int, default=2, help="processes at once (default 2)")
    ap.add_argument("--work", default=None, help="folder for the run files (default: /tmp/gdsweep-dt-study[-quick])")
    ap.add_argument("--out", default=None, help="folder for the outputs (default: this folder, dense/ for --regime dense; --quick: the work folder)")
    ap.add_argument("--regime", choices=["driven", "dense", "rule"], default="driven",
                    help="driven: the presets at 15 Hz with the variations (default); dense: barely lifted beds at 10 Hz; "
                         "rule: time.step_rule = impact across impact speeds")
    a = ap.parse_args()
    gdsweep = os.path.abspath(a.gdsweep)
    work = a.work or ("/tmp/gdsweep-dt-study" + ("-quick" if a.quick else ""))
    out = a.out or (work if a.quick else (os.path.join(HERE, a.regime) if a.regime != "driven" else HERE))
    os.makedirs(work, exist_ok=True)
    os.makedirs(out, exist_ok=True)
    csv_path = os.path.join(out, "runs.csv")
    t0 = time.time()
    if a.regime == "rule":
        rule_study(gdsweep, work, out, a.jobs)
        print(f"total wall time of the study: {time.time() - t0:.0f} s")
        return

    runs, seeds, base = make_dense_plan() if a.regime == "dense" else make_plan(a.quick)
    pairs = sorted({(r["preset"], r["seed"]) for r in runs})
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        list(ex.map(lambda p: make_settled(gdsweep, work, *p), pairs))
    rows = execute(gdsweep, work, runs, a.jobs, csv_path)

    # Normalise dt strings so that the reference key matches.
    for r in rows:
        r["dt"] = str(float(r["dt"]))
    grid = summarise(rows, ("preset", "U_r", "dt", "vel"), lambda k: (k[0], k[1], str(PAPER_DT), REF_VEL), lambda k: (k[0], k[1]))
    if a.regime == "dense":
        write_dense_outputs(out, grid, base)
        print(f"total wall time of the study: {time.time() - t0:.0f} s")
        return
    rec = recommend(grid)
    dt_rec, vel_rec, _ = rec
    print(f"recommended: dt = {dt_rec:.3g} s, {vel_rec}", flush=True)

    if dt_rec == PAPER_DT:
        sys.exit("no step above the paper's passes; the variations would cost paper-dt runs: stopping")
    vruns = variation_plan(a.quick, seeds, base, dt_rec, vel_rec)
    vrows = execute(gdsweep, work, vruns, a.jobs, csv_path)
    for r in vrows:
        r["dt"] = str(float(r["dt"]))
    # The default-skin runs of the grid at the recommended step are the skin reference.
    skin_rows = [r for r in vrows if r["group"] == "skin"]
    base_rows = [dict(r, skin_r="default") for r in rows if r["preset"] == "flat" and float(r["U_r"]) == 0.75
                 and float(r["dt"]) == dt_rec and r["vel"] == vel_rec]
    var_skin = summarise(skin_rows + base_rows, ("skin_r",), lambda k: ("default",))
    len_rows = [r for r in vrows if r["group"] == "length"]
    lengths = sorted({(float(r["duration"]), float(r["transient"])) for r in len_rows})
    lref = max(lengths)
    var_len = summarise(len_rows, ("duration", "transient"), lambda k: (str(lref[0]), str(lref[1])))
    # Keys are strings as read back; map the reference key format.
    if (str(lref[0]), str(lref[1])) not in var_len:
        var_len = summarise([dict(r, duration=str(float(r["duration"])), transient=str(float(r["transient"]))) for r in len_rows],
                            ("duration", "transient"), lambda k: (str(lref[0]), str(lref[1])))

    # One converged response point at the default: flat, U = 0.75r, 15 Hz, the recommended lengths.
    conv = [r for r in rows if r["preset"] == "flat" and float(r["U_r"]) == 0.75 and float(r["dt"]) == dt_rec and r["vel"] == vel_rec]
    conv_ref = [r for r in rows if r["preset"] == "flat" and float(r["U_r"]) == 0.75 and float(r["dt"]) == PAPER_DT]
    converged = ""
    if conv:
        w = [fnum(r["wall_time_s"]) for r in conv]
        wr = [fnum(r["wall_time_s"]) for r in conv_ref]
        converged = (f"one response point (flat, U = 0.75r, 15 Hz, duration {base['duration']} s, transient {base['transient']} s): "
                     f"{np.mean(w):.2f} s wall at the default (settled state reused; mean of {len(w)} seeds), "
                     f"{np.mean(wr):.1f} s at the paper's dt" if wr else "")
    table, vtable = write_outputs(out, grid, var_skin, var_len, rows, rec, lref, converged)
    print(table)
    print()
    print(vtable)
    print(converged)
    print(f"total wall time of the study: {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
