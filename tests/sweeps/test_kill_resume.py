#!/usr/bin/python3
"""Crash safety: SIGKILL a sweep at many random moments, resume each time.

After every kill, every file in the sweep folder must open and read in full (h5py: every dataset
and attribute, the store's links to the run files, the TOML files), the only leftovers allowed are
`*.tmp.<pid>` files of a killed process (the documented temporary naming; a later start deletes
them), stored runs never change and checkpointed progress never goes back. At the end of each
round the folder holds no temporary file and no checkpoint, and `gdsweep status --digest` and
every run's results equal those of an uninterrupted sweep.

Kill moments: a random delay, or the n-th temporary file of a kind (checkpoint, run file, store,
settled packing) created by the sweep, plus a random delay of 0-1 ms (checkpoints) or 0-10 ms, so
that kills land inside those writes. Every choice comes from one seed, printed at the start
(--seed reproduces the schedule; the exact moment within a write still depends on timing). Attempts alternate
--threads 1 and 2 (a resume may use another thread count than the killed sweep).

Usage: test_kill_resume.py GDSWEEP [--kills N] [--seed S] [--keep]
Needs /usr/bin/python3 with h5py (Debian: python3-h5py). Linux only (inotify).
"""
import argparse
import ctypes
import os
import random
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

import h5py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_files import TMP, Failure, check_folder, compare_folders, content, same  # noqa: E402

with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiny_set.toml")) as _fh:
    TINY_SET = _fh.read()  # the shared tiny sweep's base and [set]
PLAN = 'name = "killres"\n' + TINY_SET + """[axes]
geometry = ["flat", "obstacles"]
U_r = [0.5, 1.5]
f = [12.0, 15.0]
[checkpoint]
every_wall_s = 0.02     # a checkpoint every few thousand steps: kills land during their writes
"""

KINDS = ("time", "checkpoint", "run", "store", "settled")


# ---- inotify (ctypes): see the sweep's files as they are created ----------------------------

IN_MODIFY, IN_CREATE, IN_MOVED_TO, IN_ISDIR = 0x2, 0x100, 0x80, 0x40000000
_libc = ctypes.CDLL(None, use_errno=True)


class Watch:
    def __init__(self, top):
        self.fd = _libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if self.fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1")
        self.dirs = {}
        self.add(top)

    def add(self, d):
        wd = _libc.inotify_add_watch(self.fd, d.encode(), IN_CREATE | IN_MOVED_TO | IN_MODIFY)
        if wd >= 0:
            self.dirs[wd] = d
        for e in os.scandir(d) if os.path.isdir(d) else []:
            if e.is_dir() and e.path not in self.dirs.values():
                self.add(e.path)

    def events(self, timeout):
        """(dir, name, mask) of files created, renamed to or written within `timeout` seconds."""
        out = []
        if not select.select([self.fd], [], [], timeout)[0]:
            return out
        try:
            buf = os.read(self.fd, 65536)
        except BlockingIOError:
            return out
        i = 0
        while i + 16 <= len(buf):
            wd, mask, _, n = struct.unpack_from("iIII", buf, i)
            name = buf[i + 16:i + 16 + n].rstrip(b"\0").decode()
            i += 16 + n
            d = self.dirs.get(wd)
            if d is None:
                continue
            if mask & IN_ISDIR:
                self.add(os.path.join(d, name))
            else:
                out.append((d, name, mask))
        return out

    def close(self):
        os.close(self.fd)


def tmp_kind(top, d, name):
    rel = os.path.relpath(d, top)
    if rel == "checkpoints":
        return "checkpoint"
    if rel == "runs":
        return "run"
    if rel == "settled":
        return "settled"
    if rel == "." and name.startswith("store.h5"):
        return "store"
    return "other"


# ---- the test ----------------------------------------------------------------------------------

class Folder:
    """A sweep folder under test, and what must hold across kills."""

    def __init__(self, top):
        self.top = top
        self.run_content = {}   # id -> content of its run file when first seen
        self.ckpt_step = {}     # id -> newest checkpointed step seen
        self.runs_done = 0

    def check(self, killed, current=None, cleaned=False):
        """Every file readable; leftovers only `*.tmp.<pid>` of killed processes (of `current`
        only, once it has passed its start-up cleanup). Returns the kinds of the leftovers of
        `current`."""
        tmps = check_folder(self.top, killed, current, cleaned)
        self.check_progress()
        return {tmp_kind(self.top, os.path.dirname(p), os.path.basename(p)) for p, pid in tmps.items() if pid == current}

    def check_progress(self):
        runs = os.path.join(self.top, "runs")
        if os.path.isdir(runs):
            for name in os.listdir(runs):
                if TMP.search(name) or not name.endswith(".h5"):
                    continue
                rid = name[:-3]
                with h5py.File(os.path.join(runs, name), "r") as f:
                    c = content(f)
                if rid in self.run_content:
                    old = self.run_content[rid]
                    if old.keys() != c.keys() or any(not same(old[k], c[k]) for k in c):
                        raise Failure(f"runs/{name} changed after it was stored")
                else:
                    self.run_content[rid] = c
        ck = os.path.join(self.top, "checkpoints")
        steps = {}
        if os.path.isdir(ck):
            for name in os.listdir(ck):
                if TMP.search(name) or not name.endswith((".a", ".b")):
                    continue
                with h5py.File(os.path.join(ck, name), "r") as f:
                    rid = name[:-2]
                    steps[rid] = max(steps.get(rid, -1), int(f.attrs["step"]))
        for rid, s in steps.items():
            if rid in self.run_content:
                continue  # stored: the checkpoint is about to be removed
            if s < self.ckpt_step.get(rid, -1):
                raise Failure(f"checkpoints/{rid}: newest step {s} < {self.ckpt_step[rid]} before the kill: progress lost")
            self.ckpt_step[rid] = s
        store = os.path.join(self.top, "store.h5")
        if os.path.exists(store):
            with h5py.File(store, "r") as f:
                done = int(f.attrs["runs_done"])
            if done < self.runs_done:
                raise Failure(f"store.h5: runs_done went from {self.runs_done} to {done}")
            self.runs_done = done


def digest(gdsweep, d):
    r = subprocess.run([gdsweep, "status", d, "--digest"], capture_output=True, text=True)
    m = re.search(r"^result digest: (\S+)$", r.stdout, re.M)
    if r.returncode != 0 or not m:
        raise Failure(f"gdsweep status {d} --digest: exit {r.returncode}\n{r.stdout}{r.stderr}")
    return m.group(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("gdsweep")
    ap.add_argument("--kills", type=int, default=12, help="kills to survive (default 12)")
    ap.add_argument("--seed", type=int, default=None, help="seed of the kill schedule (default: random, printed)")
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    a = ap.parse_args()
    seed = a.seed if a.seed is not None else int.from_bytes(os.urandom(4), "little")
    print(f"seed {seed} (rerun with --seed {seed} for the same kill schedule)", flush=True)
    rng = random.Random(seed)
    work = tempfile.mkdtemp(prefix="gdsweep_kill.")
    plan = os.path.join(work, "plan.toml")
    with open(plan, "w") as fh:
        fh.write(PLAN)
    t_start = time.monotonic()
    ok = False
    try:
        ref = os.path.join(work, "reference")
        t0 = time.monotonic()
        r = subprocess.run([a.gdsweep, "sweep", plan, "-o", ref, "--threads", "2", "--progress", "none"], capture_output=True, text=True)
        if r.returncode != 0:
            raise Failure(f"reference sweep: exit {r.returncode}\n{r.stderr}")
        ref_wall = time.monotonic() - t0
        ref_digest = digest(a.gdsweep, ref)
        print(f"uninterrupted sweep: {ref_wall:.1f} s, digest {ref_digest}", flush=True)

        kills, rounds, attempt = 0, 0, 0
        landed = {k: 0 for k in ("checkpoint", "run", "store", "settled", "other", "none")}
        killed = set()
        while kills < a.kills:
            rounds += 1
            top = os.path.join(work, f"round{rounds}")
            os.mkdir(top)  # empty: accepted as a new sweep folder; watched from the start
            folder = Folder(top)
            round_kills = 0
            while True:
                attempt += 1
                threads = 1 + attempt % 2
                final = kills >= a.kills
                # what is left to do in this folder bounds the kill moment, so that most attempts end in a kill
                left = 8 - len([n for n in os.listdir(os.path.join(top, "runs")) if n.endswith(".h5")]) if os.path.isdir(os.path.join(top, "runs")) else 8
                kind = "none" if final else rng.choices(KINDS, weights=(4, 2, 2, 2, 1))[0]
                # after a temporary file appears: within the write (checkpoints take ~2 ms, run files and the store ~20 ms) or just after
                delay = rng.uniform(0.05, 0.2 + ref_wall * left / 8) if kind == "time" else rng.uniform(0.0, 0.001 if kind == "checkpoint" else 0.01)
                nth = rng.randint(1, max(1, {"checkpoint": 8 * left, "run": left, "store": 2, "settled": 2}.get(kind, 1)))
                watch = Watch(top)
                proc = subprocess.Popen([a.gdsweep, "sweep", plan, "-o", top, "--threads", str(threads), "--progress", "none"],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                t_run = time.monotonic()
                seen, own_tmp, did_kill, last_write = 0, False, False, {}
                while proc.poll() is None:
                    ev = watch.events(0.005)
                    now = time.monotonic()
                    for d, name, mask in ev:
                        m = TMP.search(name)
                        if m and int(m.group(1)) == proc.pid and mask & IN_CREATE:
                            k = tmp_kind(top, d, name)
                            own_tmp |= k in ("checkpoint", "run", "store", "settled")  # written after the start-up cleanup
                            seen += k == kind
                        elif not m and mask & (IN_CREATE | IN_MODIFY):
                            # a file written under its own name (never by this code: it renames; but a
                            # regression that wrote in place must be caught in the act): a write starts
                            # where the file was not written in the last 5 ms
                            path = os.path.join(d, name)
                            seen += tmp_kind(top, d, name) == kind and now - last_write.get(path, -1.0) > 0.005
                            last_write[path] = now
                    if kind != "none" and ((kind == "time" and time.monotonic() - t_run >= delay) or (kind != "time" and seen >= nth)):
                        if kind != "time":
                            time.sleep(delay)
                        if proc.poll() is None:
                            proc.send_signal(signal.SIGKILL)
                            did_kill = True
                        break
                    if time.monotonic() - t_run > 120:
                        proc.kill()
                        raise Failure("a sweep attempt took more than 120 s")
                out, err = proc.communicate()
                watch.close()
                code = proc.returncode
                if did_kill and code == -signal.SIGKILL:
                    killed.add(proc.pid)
                    kills += 1
                    round_kills += 1
                    try:
                        kinds = folder.check(killed, current=proc.pid, cleaned=own_tmp)
                    except Failure as e:
                        raise Failure(f"after kill {kills} (round {rounds}, attempt {attempt}, --threads {threads}, {kind}): {e}")
                    where = sorted(kinds) or ["none"]
                    for k in where:
                        landed[k] += 1
                    print(f"kill {kills}: round {rounds}, --threads {threads}, at {kind}"
                          f"{f' #{nth}' if kind not in ('time', 'none') else ''} after {time.monotonic() - t_run:.2f} s;"
                          f" interrupted writes: {', '.join(where)}; every file readable", flush=True)
                    continue
                if code != 0:
                    raise Failure(f"round {rounds}, attempt {attempt} (--threads {threads}): exit {code}\n{err}")
                # the sweep finished (before the kill, or the final resume)
                folder.check(killed)
                leftovers = [os.path.relpath(os.path.join(d, n), top) for d, _, fs in os.walk(top) for n in fs if TMP.search(n)]
                if leftovers:
                    raise Failure(f"round {rounds}: temporary files left after a complete sweep: {leftovers}")
                if os.listdir(os.path.join(top, "checkpoints")):
                    raise Failure(f"round {rounds}: checkpoints left after a complete sweep: {os.listdir(os.path.join(top, 'checkpoints'))}")
                dg = digest(a.gdsweep, top)
                if dg != ref_digest:
                    raise Failure(f"round {rounds}: digest {dg} differs from the uninterrupted sweep's {ref_digest}")
                n = compare_folders(ref, top)
                print(f"round {rounds}: {round_kills} kill(s), resumed to completion; digest {dg} identical, {n} run files and the"
                      f" store equal the uninterrupted sweep's", flush=True)
                break
        print(f"kills during a write of: checkpoint {landed['checkpoint']}, run file {landed['run']}, store {landed['store']},"
              f" settled packing {landed['settled']}, plan/manifest {landed['other']}; between writes {landed['none']}")
        print(f"{kills} kills survived, every file readable after each, final digest identical"
              f" ({rounds} rounds, seed {seed}, {time.monotonic() - t_start:.0f} s)")
        ok = True
    except Failure as e:
        print(f"FAILED (seed {seed}): {e}", file=sys.stderr)
        print(f"work folder kept: {work}", file=sys.stderr)
        return 1
    finally:
        if ok and not a.keep:
            shutil.rmtree(work, ignore_errors=True)
        elif ok:
            print(f"work folder kept: {work}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
