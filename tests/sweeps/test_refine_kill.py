#!/usr/bin/python3
"""A refined sweep killed (SIGKILL) at random moments and resumed loses nothing and reruns no point.

The sweep is refine_driver (a refined plan on the synthetic response of refine_synthetic.hpp, each
run taking SLEEP_MS, so that kills land inside levels, between them, and inside the writes of the
run files and the store). After every kill every file in the folder reads in full (sweep_files);
at the end, `gdsweep status --digest` equals that of an uninterrupted refinement, the status is
complete, and no stored point was run again (the driver logs "rerun <id>" when a run it is asked
for is stored already). Every choice comes from --seed (printed).

Usage: test_refine_kill.py GDSWEEP REFINE_DRIVER [--kills N] [--seed S] [--keep]
"""
import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_files import Failure, check_folder  # noqa: E402

with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiny_set.toml")) as _fh:
    TINY_SET = _fh.read()
PLAN = 'name = "refinekill"\n' + TINY_SET + """[axes]
geometry = ["flat", "obstacles"]
U_r = { lin = [0.5, 1.5], n = 3 }
f = { lin = [10.0, 20.0], n = 3 }
[refine]
axes = ["U_r", "f"]
levels = 3
verdict = true
"""
SLEEP_MS = 10


def digest(gdsweep, d):
    out = subprocess.run([gdsweep, "status", d, "--digest"], capture_output=True, text=True, check=True).stdout
    complete = "\ncomplete\n" in "\n" + out
    return [l for l in out.splitlines() if l.startswith("result digest:")][0], complete


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("gdsweep")
    ap.add_argument("driver")
    ap.add_argument("--kills", type=int, default=8)
    ap.add_argument("--seed", type=int, default=20261224)
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    print(f"seed {a.seed}")
    rng = random.Random(a.seed)
    top = tempfile.mkdtemp(prefix="refine_kill_")
    try:
        plan = os.path.join(top, "plan.toml")
        with open(plan, "w") as fh:
            fh.write(PLAN)
        ref, d = os.path.join(top, "ref"), os.path.join(top, "killed")
        t0 = time.monotonic()
        rc = subprocess.run([a.driver, plan, ref, "2", "0", os.path.join(top, "ref.log")]).returncode
        if rc != 0:
            raise Failure(f"the uninterrupted refinement exited with {rc}")
        want, complete = digest(a.gdsweep, ref)
        if not complete:
            raise Failure("the uninterrupted refinement's status is not complete")
        with open(os.path.join(top, "ref.log")) as fh:
            n_ref = len(fh.read().splitlines())
        t_ref = time.monotonic() - t0
        print(f"uninterrupted: {n_ref} runs in {t_ref:.1f} s; {want}")
        log = os.path.join(top, "killed.log")
        killed, kills = [], 0
        for attempt in range(a.kills + 20):
            threads = str(1 + attempt % 2)
            p = subprocess.Popen([a.driver, plan, d, threads, str(SLEEP_MS), log], stdout=subprocess.DEVNULL)
            if kills < a.kills:
                time.sleep(rng.uniform(0.02, 1.2))
                if p.poll() is None:
                    p.send_signal(signal.SIGKILL)
                    p.wait()
                    killed.append(p.pid)
                    kills += 1
                    check_folder(d, killed=killed)
                    continue
            rc = p.wait()
            if rc == 0:
                break
            if rc != 5:
                raise Failure(f"the resumed refinement exited with {rc}")
        else:
            raise Failure("the refinement did not complete")
        check_folder(d, killed=killed)
        got, complete = digest(a.gdsweep, d)
        with open(log) as fh:
            lines = fh.read().splitlines()
        reruns = [l for l in lines if l.startswith("rerun ")]
        print(f"{kills} kills; {len(lines)} runs started ({len(lines) - n_ref} lost in progress at a kill); {got}")
        if reruns:
            raise Failure(f"{len(reruns)} stored point(s) run again, e.g. {reruns[0]}")
        if got != want:
            raise Failure(f"digest after kills and resumes {got} != uninterrupted {want}")
        if not complete:
            raise Failure("the resumed refinement's status is not complete")
        if kills == 0:
            raise Failure("no kill landed (the sweep finished first)")
        print("ok")
    except Failure as e:
        print(f"FAIL: {e} (seed {a.seed}; folder {top})")
        a.keep = True
        return 1
    finally:
        if not a.keep:
            shutil.rmtree(top, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
