#!/usr/bin/python3
"""Reliability and security (issue 31): the nine failures, each driven as a user would.

One case per item of issue 31; each checks the promise that item broke:

  injection         1. No user text reaches a shell: `gdsweep maps DIR` (and `gdsweep plot maps
                       DIR -o OUT`) on folders named with `'`, `;`, `$()` and a newline draws the
                       figures and runs nothing the name spells.
  foreign_run       2. A run file filed under another id (planted from another plan) is never
                       reused: `status` does not count it done, a resume sets it aside (with a note,
                       into DIR/set_aside/) and reruns it; the digest equals a clean sweep's.
  store_age         3. The store is readable at any time and at most ~2 s behind the run files
                       (sampled during a sweep), and after a SIGKILL `status` counts the run files
                       and brings the store up to them; the resume completes.
  closed_pipe       4. A closed stdout/stderr pipe is not fatal: the sweep finishes (exit 0) and the
                       store is complete.
  damaged_manifest  5. A truncated sweep.toml is an error that names the way out (--force), and
                       --force repairs it keeping every run; an empty or unknown-version manifest is
                       an error that says so.
  signals           6. Every catchable stop (SIGINT, SIGTERM, SIGHUP) of `gdsweep run --checkpoint`
                       writes a checkpoint and exits 5, and the rerun equals an uninterrupted run bit
                       for bit; a sweep stopped by SIGHUP or SIGTERM exits 5 and resumes to the
                       uninterrupted digest; a checkpoint path in a missing folder is refused (exit
                       2) before the run starts.
  threads           7. `--threads 100000` is refused (exit 2, naming the option), not a segfault;
                       more threads than runs work.
  stale_tmp         8. A `store.h5.tmp.<pid>` left by a killed process is removed by `maps`.
  smaller           9. `status` during a live sweep says "running", not "interrupted
                       (checkpointed)"; an error leaves .gdsweep.lock as it was; a symlink-loop or
                       over-long -o is a bad-input error naming -o; U = 0 gets a note that the
                       results are meaningless.

Every case runs (a failed check does not stop the others); the failures are printed at the end and
the exit code is 1 if any. Each case builds its sweeps from tests/sweeps/tiny_set.toml in its own
temporary folder, removed at the end (--keep keeps them).

Usage: test_reliability.py GDSWEEP [--only NAME ...] [--keep]
Needs /usr/bin/python3 with h5py and numpy (Debian: python3-h5py), matplotlib for case 1. Linux.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(HERE, "tiny_set.toml")) as _fh:
    TINY_SET = _fh.read()  # the shared tiny sweep's base and [set]
TMP = re.compile(r"\.tmp\.(\d+)")  # the code's temporary files: `<file>.tmp.<pid>`
EXIT_BAD_INPUT, EXIT_INTERRUPTED = 2, 5

GDSWEEP = None  # the binary under test (absolute path), set by main()
KEEP = False
SPAWNED = []  # every process spawn() started: a case that stops early has its own killed


class Failure(Exception):
    pass


# ---- helpers ------------------------------------------------------------------------------------

class Result:
    """What a finished (or timed-out) command gave: code (None on timeout), out, err."""

    def __init__(self, args, code, out, err, wall):
        self.args, self.code, self.out, self.err, self.wall = args, code, out, err, wall

    @property
    def both(self):
        return self.out + self.err

    def show(self):
        shown = " ".join(repr(a) if (not a or any(c in a for c in " '\"\n$;")) else a for a in self.args)
        code = "timed out" if self.code is None else f"exit {self.code}"
        tail = lambda s: s if len(s) < 1500 else "..." + s[-1500:]  # noqa: E731
        return f"`{shown}`: {code}\n  stdout: {tail(self.out).rstrip()}\n  stderr: {tail(self.err).rstrip()}"


def gd(*args, cwd=None, timeout=120):
    """Runs gdsweep with an argument vector (never a shell); returns a Result."""
    cmd = [GDSWEEP, *map(str, args)]
    t0 = time.monotonic()
    try:
        r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, errors="replace", timeout=timeout)
        return Result(cmd, r.returncode, r.stdout, r.stderr, time.monotonic() - t0)
    except subprocess.TimeoutExpired as e:  # subprocess.run has killed it
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
        return Result(cmd, None, out, err, time.monotonic() - t0)


def spawn(*args, cwd=None, **kw):
    """Starts gdsweep (argument vector) with stdout and stderr to pipes unless told otherwise."""
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    proc = subprocess.Popen([GDSWEEP, *map(str, args)], cwd=cwd, text=True, errors="replace", **kw)
    SPAWNED.append(proc)
    return proc


def finish(proc, timeout=120):
    """Waits for a spawned gdsweep; returns a Result (killed and code None after `timeout`)."""
    try:
        out, err = proc.communicate(timeout=timeout)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        code = None
    return Result(proc.args, code, out or "", err or "", 0.0)


def tiny_plan(path, name, axes, overrides=None, tail=""):
    """Writes a plan: `name`, the tiny set (keys of `overrides` replaced or added in [set]), [axes]
    with the lines `axes`, then `tail` (e.g. a [checkpoint] table)."""
    overrides = dict(overrides or {})
    lines = []
    for line in TINY_SET.splitlines():
        m = re.match(r'\s*"([^"]+)"\s*=', line)
        if m and m.group(1) in overrides:
            line = f'"{m.group(1)}" = {overrides.pop(m.group(1))}'
        lines.append(line)
    lines += [f'"{k}" = {v}' for k, v in overrides.items()]  # [set] is the tiny set's last table
    text = f'name = "{name}"\n' + "\n".join(lines) + "\n[axes]\n" + axes.strip() + "\n" + tail
    with open(path, "w") as fh:
        fh.write(text)
    return path


def run_files(d):
    """The stored run files of sweep folder d (ids), temporaries left out."""
    runs = os.path.join(d, "runs")
    if not os.path.isdir(runs):
        return []
    return sorted(n[:-3] for n in os.listdir(runs) if n.endswith(".h5") and not TMP.search(n))


def h5open(path):
    try:
        return h5py.File(path, "r", locking=False)  # never get in the writer's way
    except TypeError:  # an h5py without the locking option
        return h5py.File(path, "r")


def store_attrs(d):
    with h5open(os.path.join(d, "store.h5")) as f:
        return {k: f.attrs[k] for k in f.attrs}


def run_u_r(d, rid):
    with h5open(os.path.join(d, "runs", rid + ".h5")) as f:
        return float(f["sweep"].attrs["U_r"])


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def counts(status_out):
    """The count before each word of `gdsweep status` ("2 done, 0 failed, ... 0 pending")."""
    return {w: int(n) for n, w in re.findall(r"(\d+) (done|failed|interrupted|pending|running)\b", status_out)}


def digest(d, cwd=None):
    r = gd("status", d, "--digest", cwd=cwd)
    m = re.search(r"^result digest: (\S+)$", r.out, re.M)
    if r.code != 0 or not m:
        raise Failure(f"no digest: {r.show()}")
    return m.group(1)


def sweep_ok(plan, d, *extra, cwd=None, timeout=120):
    r = gd("sweep", plan, "-o", d, "--progress", "none", *extra, cwd=cwd, timeout=timeout)
    if r.code != 0:
        raise Failure(f"sweep failed: {r.show()}")
    return r


def datasets(f, group):
    """{path: (dtype, shape, raw bytes)} of every dataset under `group` (recursively)."""
    out = {}

    def one(name, obj):
        if isinstance(obj, h5py.Dataset):
            a = np.asarray(obj[()])
            out[name] = (a.dtype.str, a.shape, a.tobytes())
    if group in f:
        f[group].visititems(one)
    return out


def same_run_results(a, b):
    """None if the run files a and b hold the same /results and /signals bit for bit, else why not."""
    with h5open(a) as fa, h5open(b) as fb:
        for g in ("results", "signals"):
            da, db = datasets(fa, g), datasets(fb, g)
            if not da:
                return f"{a}: no /{g} datasets"
            if da.keys() != db.keys():
                return f"/{g}: datasets {sorted(da)} vs {sorted(db)}"
            for k in da:
                if da[k] != db[k]:
                    return f"/{g}/{k} differs ({da[k][0]} {da[k][1]} vs {db[k][0]} {db[k][1]})"
    return None


def wait_until(cond, timeout, proc=None, step=0.05):
    """Polls cond() until true (returns True), the timeout passes or proc exits (False)."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if cond():
            return True
        if proc is not None and proc.poll() is not None:
            return cond()
        time.sleep(step)
    return False


class Case:
    """One case's checks: `check` records a failure and goes on, `need` stops the case."""

    def __init__(self, name):
        self.name, self.failures = name, []
        self.work = tempfile.mkdtemp(prefix=f"gdsweep_rel_{name}.")

    def check(self, ok, msg):
        if not ok:
            self.failures.append(msg)
        return ok

    def need(self, ok, msg):
        if not ok:
            raise Failure(msg)

    def path(self, *p):
        return os.path.join(self.work, *p)


# ---- the cases ----------------------------------------------------------------------------------

def case_injection(c):
    """Issue 31 item 1 (shell injection in `gdsweep maps`): folder names carrying `'`, `;`, `$()`
    and a newline; `gdsweep maps DIR` exits 0, draws DIR/maps/maps.png, says nothing of figures not
    drawn, and creates no file the name spells; `gdsweep plot maps DIR -o OUT` works too."""
    plan = tiny_plan(c.path("plan.toml"), "inj", "U_r = [0.5, 1.0]")
    cwd = c.path("cwd")
    os.mkdir(cwd)
    names = ["inj';touch INJECTED;'x", "Bob's", "a$(touch INJ2)b", "new\nline"]

    def planted():
        """What the names would create if run by a shell (removed, so that each name is judged alone)."""
        found = [os.path.join(d, n) for d, ds, fs in os.walk(c.work) for n in fs + ds if n in ("INJECTED", "INJ2")]
        for p in found:
            shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)
        return [os.path.relpath(p, c.work) for p in found]
    for d in names:
        try:
            sweep_ok(plan, d, "--threads", "2", cwd=cwd)
        except Failure as e:
            c.check(False, f"folder {d!r}: {e}")
            continue
        r = gd("maps", d, cwd=cwd)
        c.check(r.code == 0, f"maps on {d!r}: {r.show()}")
        c.check(os.path.isfile(os.path.join(cwd, d, "maps", "maps.png")), f"maps on {d!r}: no {d!r}/maps/maps.png")
        c.check("figures not drawn" not in r.err, f"maps on {d!r}: says figures not drawn: {r.err.strip()[-400:]}")
        made = planted()
        c.check(not made, f"maps on {d!r}: the folder name was run by a shell, it created {made}")
        out = os.path.join(d, "fig")
        r = gd("plot", "maps", d, "-o", out, cwd=cwd)
        c.check(r.code == 0 and os.path.isfile(os.path.join(cwd, out + ".png")), f"plot maps on {d!r} -o {out!r} (expects {out!r}.png): {r.show()}")
        made = planted()
        c.check(not made, f"plot maps on {d!r} -o {out!r}: the name was run by a shell, it created {made}")


def case_foreign_run(c):
    """Issue 31 item 2 (a run file under the wrong id is reused): a run file of plan B copied over
    the one of U_r 0.5 of plan A; `status --runs` does not show it done, the resume sets it aside
    (note "set aside", file moved to DIR/set_aside/) and reruns it; the digest equals a clean one's."""
    pa = tiny_plan(c.path("a.toml"), "planA", "U_r = [0.5, 1.0]")
    pb = tiny_plan(c.path("b.toml"), "planB", "U_r = [0.75, 1.25]")
    d1, d2, d3 = c.path("D1"), c.path("D2"), c.path("D3")
    sweep_ok(pa, d1, "--threads", "2")
    sweep_ok(pb, d2, "--threads", "2")
    sweep_ok(pa, d3, "--threads", "2")
    clean = digest(d3)
    victim = [rid for rid in run_files(d1) if run_u_r(d1, rid) == 0.5]
    foreign = [rid for rid in run_files(d2) if run_u_r(d2, rid) == 1.25]
    c.need(len(victim) == 1 and len(foreign) == 1, f"ids not found: D1 {run_files(d1)}, D2 {run_files(d2)}")
    victim, foreign = victim[0], foreign[0]
    target = os.path.join(d1, "runs", victim + ".h5")
    shutil.copyfile(os.path.join(d2, "runs", foreign + ".h5"), target)
    with open(target, "rb") as fh:
        planted = fh.read()

    r = gd("status", d1, "--runs")
    c.check(r.code == 0, f"status --runs: {r.show()}")
    row = next((l for l in r.out.splitlines() if l.startswith(victim)), "")
    c.check("pending" in row or counts(r.out).get("pending") == 1,
            f"status --runs shows the planted run {victim} (a U_r 1.25 run of plan B) as done: row {row.strip()!r}; {r.out.splitlines()[-3:]}")

    r = gd("sweep", pa, "-o", d1, "--progress", "none")
    c.check(r.code == 0, f"resume over the planted file: {r.show()}")
    c.check("set aside" in r.both, f"resume over the planted file: no note \"set aside\": {r.show()}")
    if os.path.isfile(target):
        with h5open(target) as f:
            rid, u_r = text(f.attrs.get("run_id")), float(f["sweep"].attrs["U_r"])
        c.check(rid == victim and u_r == 0.5, f"runs/{victim}.h5 still holds run {rid} (U_r {u_r}) after the resume")
    else:
        c.check(False, f"runs/{victim}.h5 missing after the resume")
    aside = os.path.join(d1, "set_aside")
    moved = [os.path.join(p, n) for p, _, fs in os.walk(aside) for n in fs]
    c.check(any(open(m, "rb").read() == planted for m in moved), f"the planted file is not in D1/set_aside/ (there: {moved})")
    dg = digest(d1)
    c.check(dg == clean, f"digest after the resume {dg} != a clean sweep's {clean}")


def case_store_age(c):
    """Issue 31 item 3 (the store lags behind): store.h5's runs_done sampled every 0.2 s during a
    sweep is never behind the run files seen 3 s before (at most ~2 s old, plus rebuild time);
    after a SIGKILL `status` counts the run files as done and rebuilds the store up to them; the
    resume completes. The plan: 4 short runs and one long one on 2 threads, so that the short runs
    are stored within the first 2 s and the next run only several seconds later (a store refreshed
    only when a run is stored stays behind all that time)."""
    plan = tiny_plan(c.path("plan.toml"), "age", 'U_r = [0.75]\n"time.duration" = [0.2, 0.25, 0.3, 0.35, 16.0]')
    d = c.path("D")
    proc = spawn("sweep", plan, "-o", d, "--threads", "2", "--progress", "none", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    samples = []  # (t, runs_done or None, run files)
    while True:
        alive = proc.poll() is None
        t = time.monotonic() - t0
        files = len(run_files(d))
        done = None
        try:
            done = int(store_attrs(d)["runs_done"])
        except Exception:  # not there yet, or replaced while read: skip the sample
            pass
        samples.append((t, done, files))
        if not alive or t > 120:
            break
        time.sleep(0.2)
    r = finish(proc, timeout=10)
    c.need(r.code == 0, f"sweep: exit {r.code}")
    c.check(samples[-1][2] == 5, f"sweep ended with {samples[-1][2]} run files, expected 5")
    bad = None
    for t, done, _ in samples:
        if done is None:
            continue
        before = [f for ts, _, f in samples if ts <= t - 3.0]
        if before and done < before[-1]:
            bad = (t, done, before[-1])
            break
    c.check(bad is None, "store.h5 behind: at %.1f s runs_done = %s while %s run files existed 3 s earlier" % bad if bad else "")
    print(f"  store_age: {len(samples)} samples over {samples[-1][0]:.1f} s, (t, runs_done, files): "
          + " ".join(f"({t:.1f},{dn},{f})" for t, dn, f in samples[::max(1, len(samples) // 12)]), flush=True)

    # after a SIGKILL (the same short runs, a shorter long one: the resume has less to do)
    plan = tiny_plan(c.path("kill.toml"), "age", 'U_r = [0.75]\n"time.duration" = [0.2, 0.25, 0.3, 0.35, 5.0]')
    d = c.path("K")
    cmd = ("sweep", plan, "-o", d, "--threads", "2", "--progress", "none")
    proc = spawn(*cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    got = wait_until(lambda: len(run_files(d)) >= 2, 60, proc, step=0.02)
    alive = proc.poll() is None
    if alive:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    c.need(got and alive, f"the sweep did not reach 2 run files before its end (files {run_files(d)}, exit {proc.returncode})")
    n = len(run_files(d))
    r = gd("status", d)
    c.check(r.code == 0, f"status after SIGKILL: {r.show()}")
    c.check(counts(r.out).get("done") == n, f"status after SIGKILL with {n} run files: {r.out.strip()}")
    try:
        done = int(store_attrs(d)["runs_done"])
    except Exception as e:
        done = f"unreadable ({e})"
    c.check(done == n, f"store.h5 after SIGKILL and status: runs_done {done}, run files {n}")
    r = gd(*cmd)
    c.check(r.code == 0, f"resume after SIGKILL: {r.show()}")
    a = store_attrs(d)
    c.check(int(a["complete"]) == 1 and int(a["runs_done"]) == int(a["runs_total"]) == 5, f"store after the resume: {a}")


def case_closed_pipe(c):
    """Issue 31 item 4 (a closed pipe kills the sweep): `gdsweep sweep ... --progress lines` with
    stdout and stderr to one pipe whose reader takes one line and closes it: exit 0, store complete."""
    plan = tiny_plan(c.path("plan.toml"), "pipe", "U_r = [0.5, 0.75, 1.0, 1.25]")
    d = c.path("D")
    proc = spawn("sweep", plan, "-o", d, "--threads", "2", "--progress", "lines", stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    first = proc.stdout.readline()
    proc.stdout.close()  # what `| head -1` does
    try:
        code = proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        code = proc.wait()
    c.need(first != "", "no first line read")
    c.check(code == 0, f"sweep with its pipe closed after the first line: exit {code}" + (" (killed by SIGPIPE)" if code in (-13, 141) else ""))
    try:
        a = store_attrs(d)
        c.check(int(a["runs_done"]) == int(a["runs_total"]) and int(a["complete"]) == 1,
                f"store after the closed pipe: runs_done {a['runs_done']} of {a['runs_total']}, complete {a['complete']}")
    except Exception as e:
        c.check(False, f"store after the closed pipe: cannot be read: {e}")


def case_damaged_manifest(c):
    """Issue 31 item 5 (a damaged sweep.toml cannot be repaired): truncated: `status` and `sweep`
    exit 2 naming sweep.toml / --force, `sweep --force` reuses every run to the same digest; empty:
    `status` exits 2 saying "empty"; format_version 99: `status` exits 2 naming 99."""
    plan = tiny_plan(c.path("plan.toml"), "manifest", "U_r = [0.5, 1.0]")
    d = c.path("D")
    sweep_ok(plan, d, "--threads", "2")
    before = digest(d)
    man = os.path.join(d, "sweep.toml")
    with open(man, "rb") as fh:
        good = fh.read()
    with open(man, "wb") as fh:
        fh.write(good[:len(good) // 2])
    r = gd("status", d)
    c.check(r.code == EXIT_BAD_INPUT and "sweep.toml" in r.err and "--force" in r.err, f"status on a truncated sweep.toml: {r.show()}")
    r = gd("sweep", plan, "-o", d, "--progress", "none")
    c.check(r.code == EXIT_BAD_INPUT and "--force" in r.err, f"sweep on a truncated sweep.toml: {r.show()}")
    r = gd("sweep", plan, "-o", d, "--progress", "none", "--force")
    m = re.search(r"(\d+) reused", r.out)
    c.check(r.code == 0 and m and int(m.group(1)) == 2 and "0 run now" in r.out,
            f"sweep --force on a truncated sweep.toml: expected exit 0, \"2 reused\", \"0 run now\": {r.show()}")
    if r.code == 0:
        dg = digest(d)
        c.check(dg == before, f"digest after the repair {dg} != before the damage {before}")
    with open(man, "wb") as fh:
        pass
    r = gd("status", d)
    c.check(r.code == EXIT_BAD_INPUT and "empty" in r.err.lower(), f"status on an empty sweep.toml: {r.show()}")
    c.need(re.search(rb"^format_version = 1$", good, re.M), f"sweep.toml has no line `format_version = 1`: {good[:300]!r}")
    with open(man, "wb") as fh:
        fh.write(re.sub(rb"^format_version = 1$", b"format_version = 99", good, count=1, flags=re.M))
    r = gd("status", d)
    c.check(r.code == EXIT_BAD_INPUT and "99" in r.err, f"status on a sweep.toml of format_version 99: {r.show()}")


def settle_and_wall(out):
    m = re.search(r"wall = ([\d.e+-]+) s\s+settle = ([\d.e+-]+) s", out)
    return (float(m.group(2)), float(m.group(1))) if m else (None, None)


def case_signals(c):
    """Issue 31 item 6 (stops that write no checkpoint): `gdsweep run --checkpoint` stopped by
    SIGINT, SIGTERM and SIGHUP exits 5 with a checkpoint (and a message), no output file, and its
    rerun equals an uninterrupted run bit for bit (/results, /signals); a sweep stopped by SIGHUP or
    SIGTERM exits 5 and resumes to the uninterrupted digest; a checkpoint path in a missing folder
    is refused (exit 2, naming --checkpoint) within 5 s, no output written."""
    # (a) gdsweep run
    scene = c.path("scene.toml")
    with open(scene, "w") as fh:
        fh.write('preset = "flat"\n[particles]\ncount = 20\n[time]\ndt = 5e-7\nduration = 7.0\ntransient = 0.05\n')
    ref = c.path("ref.h5")
    t0 = time.monotonic()
    r = gd("run", scene, "-o", ref, "--checkpoint", c.path("ck_ref"), "--checkpoint-every", "100", "-q")
    t_ref = time.monotonic() - t0
    c.need(r.code == 0 and os.path.isfile(ref), f"uninterrupted run: {r.show()}")
    settle, wall = settle_and_wall(r.out)
    # ~1.2 s after the start, and in any case after the settling, with time left in the run
    t_sig = max(1.2, (settle or 0.0) + 0.4)
    c.need(t_sig < t_ref - 0.8, f"the run is too short for a signal at {t_sig:.1f} s ({t_ref:.1f} s, settle {settle} s): raise time.duration")
    print(f"  signals: run {t_ref:.1f} s (settle {settle} s), signals at {t_sig:.1f} s", flush=True)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        name = sig.name
        out, ck = c.path(f"out_{name}.h5"), c.path(f"ck_{name}")
        cmd = ("run", scene, "-o", out, "--checkpoint", ck, "--checkpoint-every", "100", "-q")
        proc = spawn(*cmd)
        time.sleep(t_sig)
        if proc.poll() is None:
            proc.send_signal(sig)
        r = finish(proc, timeout=60)
        ok = c.check(r.code == EXIT_INTERRUPTED, f"run stopped by {name}: expected exit 5: {r.show()}")
        ok &= c.check("checkpoint" in r.err.lower(), f"run stopped by {name}: stderr does not mention the checkpoint: {r.err.strip()[-300:]!r}")
        ok &= c.check(os.path.exists(ck + ".a") or os.path.exists(ck + ".b"), f"run stopped by {name}: no checkpoint {ck}.a/.b")
        ok &= c.check(not os.path.exists(out), f"run stopped by {name}: the output file exists")
        r = gd(*cmd)
        if c.check(r.code == 0 and os.path.isfile(out), f"rerun after {name}: {r.show()}"):
            why = same_run_results(ref, out)
            c.check(why is None, f"rerun after {name} differs from the uninterrupted run: {why}")

    # (b) gdsweep sweep
    plan = tiny_plan(c.path("plan.toml"), "sig", "U_r = [0.5, 1.0]", {"time.duration": 5.0})
    t0 = time.monotonic()
    sweep_ok(plan, c.path("S_ref"), "--threads", "2")
    ref_digest, t_ref = digest(c.path("S_ref")), time.monotonic() - t0
    t_sig = 1.0
    c.need(t_sig < t_ref - 0.5, f"the sweep is too short ({t_ref:.1f} s) for a signal at {t_sig} s: raise time.duration")
    for sig in (signal.SIGHUP, signal.SIGTERM):
        d = c.path(f"S_{sig.name}")
        cmd = ("sweep", plan, "-o", d, "--threads", "2", "--progress", "none")
        proc = spawn(*cmd)
        time.sleep(t_sig)
        if proc.poll() is None:
            proc.send_signal(sig)
        r = finish(proc, timeout=60)
        ck = [n for n in os.listdir(os.path.join(d, "checkpoints"))] if os.path.isdir(os.path.join(d, "checkpoints")) else []
        print(f"  signals: sweep stopped by {sig.name}: exit {r.code}, checkpoints/ {ck}", flush=True)
        c.check(r.code == EXIT_INTERRUPTED, f"sweep stopped by {sig.name}: expected exit 5: {r.show()}")
        r = gd(*cmd)
        if c.check(r.code == 0, f"resume after {sig.name}: {r.show()}"):
            dg = digest(d)
            c.check(dg == ref_digest, f"sweep resumed after {sig.name}: digest {dg} != uninterrupted {ref_digest}")

    # (c) a checkpoint path in a missing folder
    c.need(not os.path.exists("/nonexistent-dir-xyz"), "/nonexistent-dir-xyz exists")
    out = c.path("nock.h5")
    r = gd("run", "flat", "-o", out, "--checkpoint", "/nonexistent-dir-xyz/ck", timeout=5)
    c.check(r.code == EXIT_BAD_INPUT and "--checkpoint" in r.err, f"--checkpoint in a missing folder: expected exit 2 within 5 s naming --checkpoint: {r.show()}")
    c.check(not os.path.exists(out), "--checkpoint in a missing folder: the output file was written")


def case_threads(c):
    """Issue 31 item 7 (`--threads 100000` segfaults): on a complete folder it is refused, exit 2,
    naming --threads and 100000; --threads 8 on 2 runs works."""
    plan = tiny_plan(c.path("plan.toml"), "threads", "U_r = [0.5, 1.0]")
    d = c.path("D")
    sweep_ok(plan, d, "--threads", "2")
    r = gd("sweep", plan, "-o", d, "--threads", "100000", "--progress", "none")
    c.check(r.code == EXIT_BAD_INPUT and "--threads" in r.err and "100000" in r.err, f"--threads 100000: expected exit 2 naming it: {r.show()}")
    r = gd("sweep", plan, "-o", c.path("D8"), "--threads", "8", "--progress", "none")
    c.check(r.code == 0, f"--threads 8 on 2 runs: {r.show()}")


def case_stale_tmp(c):
    """Issue 31 item 8 (stale store temporaries): a `store.h5.tmp.999999` of a dead process in a
    complete folder is removed by `gdsweep maps DIR --no-plot` (exit 0)."""
    pid = 999999
    while True:
        try:
            os.kill(pid, 0)
            pid += 1  # alive (or not ours): another number
        except ProcessLookupError:
            break
        except PermissionError:
            pid += 1
    plan = tiny_plan(c.path("plan.toml"), "stale", "U_r = [0.5, 1.0]")
    d = c.path("D")
    sweep_ok(plan, d, "--threads", "2")
    stale = os.path.join(d, f"store.h5.tmp.{pid}")
    with open(stale, "wb") as fh:
        fh.write(b"\x89HDF\r\n\x1a\n" + os.urandom(1000))  # the start of a killed write
    r = gd("maps", d, "--no-plot")
    c.check(r.code == 0, f"maps --no-plot: {r.show()}")
    c.check(not os.path.exists(stale), f"{os.path.basename(stale)} still there after maps")


def case_other_build(c):
    """Issue 36, smaller points (stored runs of another build reused without a word): a resume
    whose stored runs carry another build's /provenance@git_commit says so, naming the build and
    the count, and reuses them (exit 0, "2 reused")."""
    import numpy as np
    plan = tiny_plan(c.path("plan.toml"), "builds", "U_r = [0.5, 1.0]")
    d = c.path("D")
    sweep_ok(plan, d, "--threads", "2")
    for rid in run_files(d):
        with h5py.File(os.path.join(d, "runs", rid + ".h5"), "r+") as h:
            del h["provenance"].attrs["git_commit"]
            h["provenance"].attrs["git_commit"] = np.bytes_("0123456789ab")  # fixed-length, as gdsweep writes it
    r = gd("sweep", plan, "-o", d, "--progress", "none")
    c.check(r.code == 0 and "2 reused" in r.out, f"resume: {r.show()}")
    c.check("made by another build (0123456789a" in r.err and "(2)" in r.err, f"no word of the other build: {r.show()}")
    r = gd("sweep", plan, "-o", d, "--progress", "none")  # (its own runs: no note)
    c.check("another build" in r.err, "the note is gone though the runs still are another build's")


def case_smaller(c):
    """Issue 31 item 9 (smaller): (a) `status` during a live sweep says "running" and counts no run
    "interrupted"; (b) an error (another base) leaves .gdsweep.lock byte for byte; (c) -o through a
    symlink loop or with a 300-character component: exit 2 naming -o, no raw "filesystem error";
    (d) U = 0: a note that the values are meaningless/undefined."""
    # (a)
    plan = tiny_plan(c.path("live.toml"), "live", "U_r = [0.5, 1.0]", {"time.duration": 8.0}, "[checkpoint]\nevery_wall_s = 0.2\n")
    d = c.path("L")
    proc = spawn("sweep", plan, "-o", d, "--threads", "2", "--progress", "none")
    ckdir = os.path.join(d, "checkpoints")
    got = wait_until(lambda: os.path.isdir(ckdir) and any(not TMP.search(n) for n in os.listdir(ckdir)), 60, proc)
    if c.check(got and proc.poll() is None, "live sweep: no checkpoint appeared while it ran"):
        r = gd("status", d)
        c.check(r.code == 0 and "running" in r.out and not re.search(r"[1-9]\d* interrupted", r.out),
                f"status during a live sweep: expected \"running\" and no run interrupted: {r.show()}")
    r = finish(proc, timeout=120)
    c.check(r.code == 0, f"live sweep: {r.show()}")

    # (b)
    plan = tiny_plan(c.path("a.toml"), "lock", "U_r = [0.5, 1.0]")
    other = tiny_plan(c.path("other.toml"), "lock", "U_r = [0.5, 1.0]", {"particles.count": 21})
    d = c.path("B")
    sweep_ok(plan, d, "--threads", "2")
    lock = os.path.join(d, ".gdsweep.lock")
    c.need(os.path.isfile(lock), "no .gdsweep.lock after a sweep")
    with open(lock, "rb") as fh:
        before = fh.read()
    time.sleep(1.0)  # a rewrite would change the time in it too
    r = gd("sweep", other, "-o", d, "--progress", "none")
    c.check(r.code == EXIT_BAD_INPUT, f"sweep of another base into the folder: expected exit 2: {r.show()}")
    with open(lock, "rb") as fh:
        after = fh.read()
    c.check(after == before, f".gdsweep.lock rewritten by a refused sweep: {before!r} -> {after!r}")

    # (c)
    cwd = c.path("cwd")
    os.mkdir(cwd)
    os.symlink("loop", os.path.join(cwd, "loop"))
    for o in ("loop/x", os.path.join(cwd, "a" * 300)):
        r = gd("sweep", plan, "-o", o, "--progress", "none", cwd=cwd)
        c.check(r.code == EXIT_BAD_INPUT and "-o" in r.err and "filesystem error" not in r.err,
                f"-o {o[:40]}{'...' if len(o) > 40 else ''}: expected exit 2 naming -o: {r.show()}")

    # (d)
    out = c.path("u0.h5")
    r = gd("run", "flat", "-o", out, "--set", "drive.amplitude_r=0", "--set", "time.duration=0.2", "--set", "time.transient=0.05",
           "--set", "particles.count=20", "--set", "time.dt=5e-7", "-q")
    c.check(re.search(r"amplitude", r.err, re.I) and re.search(r"meaningless|undefined", r.err, re.I),
            f"run at U = 0: no note on stderr that the results are meaningless: {r.show()}")


CASES = [
    ("injection", case_injection),
    ("foreign_run", case_foreign_run),
    ("store_age", case_store_age),
    ("closed_pipe", case_closed_pipe),
    ("damaged_manifest", case_damaged_manifest),
    ("signals", case_signals),
    ("threads", case_threads),
    ("stale_tmp", case_stale_tmp),
    ("smaller", case_smaller),
    ("other_build", case_other_build),
]


def main():
    global GDSWEEP, KEEP
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("gdsweep")
    ap.add_argument("--only", action="append", metavar="NAME", help=f"run only this case (repeatable): {', '.join(n for n, _ in CASES)}")
    ap.add_argument("--keep", action="store_true", help="keep the work folders")
    a = ap.parse_args()
    GDSWEEP, KEEP = os.path.abspath(a.gdsweep), a.keep
    if not os.access(GDSWEEP, os.X_OK):
        print(f"not an executable: {GDSWEEP}", file=sys.stderr)
        return 2
    names = [n for n, _ in CASES]
    for o in a.only or []:
        if o not in names:
            print(f"--only {o}: no such case; the cases: {', '.join(names)}", file=sys.stderr)
            return 2
    chosen = [(n, f) for n, f in CASES if not a.only or n in a.only]
    t_start = time.monotonic()
    failed = {}
    for name, fn in chosen:
        c = Case(name)
        t0 = time.monotonic()
        try:
            fn(c)
        except Failure as e:
            c.failures.append(str(e))
        except Exception as e:  # a bug of this script, or an unexpected state: the case fails
            c.failures.append(f"{type(e).__name__}: {e}\n{traceback.format_exc()}")
        for proc in SPAWNED:  # left running by a case that stopped early
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        SPAWNED.clear()
        verdict = "ok" if not c.failures else f"FAILED ({len(c.failures)})"
        print(f"{name}: {verdict} ({time.monotonic() - t0:.1f} s)", flush=True)
        if c.failures:
            failed[name] = c.failures
        if KEEP:
            print(f"  work folder kept: {c.work}")
        else:
            shutil.rmtree(c.work, ignore_errors=True)
    total = time.monotonic() - t_start
    if failed:
        print(f"\n{len(failed)} of {len(chosen)} case(s) failed ({total:.0f} s):", file=sys.stderr)
        for name, fs in failed.items():
            for f in fs:
                print(f"- {name}: {f}", file=sys.stderr)
        return 1
    print(f"all {len(chosen)} case(s) passed ({total:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
