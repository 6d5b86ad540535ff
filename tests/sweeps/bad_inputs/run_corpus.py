#!/usr/bin/python3
"""Bad-input corpus runner (issue 6, "Reliability"): every case in cases.py is one gdsweep command
on one bad input. A case passes when

  - the exit code is exactly the documented one (2 bad input, 3 unstable, 4 I/O, 5 stopped);
  - every expected substring (the key, the value, the rule, the file path) is in the output;
  - nothing that was in the case's folder before is changed or deleted (SHA-256 of every file,
    and the list of folders, before and after);
  - nothing new is left there (no half-written output, no *.tmp* file), except what a
    "recovered" case is allowed to write (cases.py: may_change); a sweep folder's lock file
    (.gdsweep.lock: it records who last held the folder, and is rewritten by whoever takes it)
    is the one file exempt from both rules;
  - the corpus's own files are unchanged.

"Recovered" cases (expected exit 0) are damaged files that gdsweep is documented to get past (a
truncated checkpoint is skipped with a note, a garbage run file is run again, a garbage store is
rebuilt); they are reported apart and not counted as refusals.

  /usr/bin/python3 run_corpus.py GDSWEEP_BINARY [--keep] [--work DIR] [NAME_SUBSTRING ...]

Uses /usr/bin/python3 (h5py and numpy, for the foreign HDF5 files). Prints one line per case and
"N bad inputs: M refused correctly"; exits 1 if any case fails or fewer than 35 were refused.
"""
import fnmatch
import glob
import hashlib
import os
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree (also for `gdsweep plot`, below)
os.environ["PYTHONDONTWRITEBYTECODE"] = "1"
from cases import CASES  # noqa: E402

MIN_REFUSED = 35
LOCK_NAME = ".gdsweep.lock"
IS_ROOT = os.geteuid() == 0


def fail(msg):
    print(f"bad_input_corpus: {msg}", file=sys.stderr)
    sys.exit(1)


# ---- folder snapshots ----------------------------------------------------------------------------
def snapshot(root):
    """{relative path: sha256 of a file, "<dir>" for a folder, "<link>target" for a symlink}."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            p = os.path.join(dirpath, d)
            rel = os.path.relpath(p, root)
            out[rel] = "<link>" + os.readlink(p) if os.path.islink(p) else "<dir>"
        for f in filenames:
            p = os.path.join(dirpath, f)
            rel = os.path.relpath(p, root)
            if os.path.islink(p):
                out[rel] = "<link>" + os.readlink(p)
                continue
            try:
                with open(p, "rb") as fh:
                    out[rel] = hashlib.sha256(fh.read()).hexdigest()
            except OSError as e:  # a case's deliberately unreadable file: its mode stands in
                out[rel] = f"<unreadable {e.errno} mode {stat.S_IMODE(os.lstat(p).st_mode):o}>"
    return out


def allowed(rel, patterns):
    """fnmatch globs on the relative path ("*" also matches "/": "sw/*" is all of sw)."""
    return any(fnmatch.fnmatch(rel, pat) for pat in patterns)


def compare(before, after, may_change):
    problems = []
    for rel, h in before.items():
        if allowed(rel, may_change) or os.path.basename(rel) == LOCK_NAME:
            continue
        if rel not in after:
            problems.append(f"deleted {rel}")
        elif after[rel] != h:
            problems.append(f"overwrote {rel}")
    for rel in after:
        name = os.path.basename(rel)
        if ".tmp" in name:
            problems.append(f"left temporary file {rel}")
        elif rel not in before and name != LOCK_NAME and not allowed(rel, may_change):
            problems.append(f"left new {'folder' if after[rel] == '<dir>' else 'file'} {rel}")
    return problems


# ---- fixtures: good files made once, copied into each case that needs them -------------------------
class Fixtures:
    def __init__(self, gdsweep, root):
        self.g = gdsweep
        self.root = os.path.join(root, "fixtures")
        os.makedirs(self.root)
        good = os.path.join(HERE, "good")
        self.run_file = os.path.join(self.root, "good.h5")
        self._run(["run", os.path.join(good, "tiny.toml"), "-o", self.run_file, "-q"], 0)
        self.sweep = os.path.join(self.root, "sw")
        self._run(["sweep", os.path.join(good, "tiny_plan.toml"), "-o", self.sweep, "--threads", "2", "--progress", "none"], 0)
        if len(glob.glob(os.path.join(self.sweep, "runs", "*.h5"))) != 2:
            fail("fixture sweep: expected 2 run files")
        # a real checkpoint: the one run of long_plan.toml stopped by the wall-time limit (exit 5)
        self.ckpt_sweep = os.path.join(self.root, "swc")
        self._run(["sweep", os.path.join(good, "long_plan.toml"), "-o", self.ckpt_sweep, "--threads", "1", "--progress", "none",
                   "--max-walltime", "0.25"], 5)
        ck = glob.glob(os.path.join(self.ckpt_sweep, "checkpoints", "*.a"))
        if len(ck) != 1:
            fail("fixture checkpoint: the stopped sweep left no checkpoint")
        # placeholders for cases.py: the checkpointed run's id, the first run id of the sweep
        self.names = {"CKPT": os.path.basename(ck[0])[:-2],
                      "RUN0": os.path.basename(sorted(glob.glob(os.path.join(self.sweep, "runs", "*.h5")))[0])[:-3]}

    def _run(self, args, code):
        r = subprocess.run([self.g] + args, capture_output=True, text=True, timeout=120)
        if r.returncode != code:
            fail(f"fixture `gdsweep {' '.join(args)}` exited {r.returncode} (expected {code}):\n{r.stdout}{r.stderr}")


def fill(text, ph):
    """{C}, {W}, {CKPT}, {RUN0} replaced (not str.format: messages hold braces, "{...}")."""
    for k, v in ph.items():
        text = text.replace("{" + k + "}", v)
    return text


def one(work, pattern):
    m = sorted(glob.glob(os.path.join(work, pattern)))
    if not m:
        raise RuntimeError(f"setup: nothing matches {pattern}")
    return m[0]


def setup(case, work, fx, ph):
    """Setup steps `op:arg` (cases.py documents them)."""
    rng = np.random.default_rng(sum(map(ord, case.name)))
    for step in (fill(s, ph) for s in case.setup):
        op, _, arg = step.partition(":")
        if op == "good_run":
            shutil.copy2(fx.run_file, os.path.join(work, arg))
        elif op == "good_sweep":
            shutil.copytree(fx.sweep, os.path.join(work, arg), symlinks=True)
        elif op == "checkpointed_sweep":
            shutil.copytree(fx.ckpt_sweep, os.path.join(work, arg), symlinks=True)
        elif op == "copy":
            src, _, dst = arg.partition(":")
            shutil.copy2(os.path.join(HERE, src), os.path.join(work, dst))
        elif op == "file":
            with open(os.path.join(work, arg), "w") as f:
                f.write("a user's file: must survive\n")
        elif op == "dir":
            os.makedirs(os.path.join(work, arg))
        elif op == "foreign_h5":
            with h5py.File(os.path.join(work, arg), "w") as f:
                f.attrs["format"] = "someone-elses-data"
                f["x"] = np.arange(10.0)
        elif op == "garbage":
            p = one(work, arg) if "*" in arg else os.path.join(work, arg)
            with open(p, "wb") as f:
                f.write(rng.bytes(8192))
        elif op == "truncate":
            p = one(work, arg)
            size = os.path.getsize(p)
            with open(p, "r+b") as f:
                f.truncate(size // 2)
        elif op == "chmod":
            mode, _, path = arg.partition(":")
            os.chmod(os.path.join(work, path), int(mode, 8))
        else:
            raise RuntimeError(f"unknown setup step {step}")


def post_checks(case, work, ph):
    """Checks of a recovered case's result: `h5status:GLOB=STATUS` (a gdsweep run file, that status),
    `h5format:GLOB=FORMAT` (the root attribute format)."""
    problems = []
    for chk in (fill(c, ph) for c in case.post):
        op, _, arg = chk.partition(":")
        pattern, _, want = arg.partition("=")
        files = sorted(glob.glob(os.path.join(work, pattern)))
        if not files:
            problems.append(f"{pattern}: no such file")
        for p in files:
            try:
                with h5py.File(p, "r") as f:
                    attr = "status" if op == "h5status" else "format"
                    got = f.attrs.get(attr)
                    got = got.decode() if isinstance(got, bytes) else got
                    if got != want:
                        problems.append(f"{os.path.relpath(p, work)}: {attr} = {got!r}, expected {want!r}")
            except OSError as e:
                problems.append(f"{os.path.relpath(p, work)} does not open: {e}")
    return problems


def restore_modes(work):
    for dirpath, dirnames, filenames in os.walk(work):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            if not os.path.islink(p):
                os.chmod(p, 0o755 if os.path.isdir(p) else 0o644)


def first_line(text):
    for line in text.splitlines():
        if line.strip():
            return line.strip()
    return "(no message)"


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    gdsweep = os.path.abspath(args.pop(0))
    keep = "--keep" in args
    work_root = None
    if "--work" in args:
        i = args.index("--work")
        work_root = os.path.abspath(args[i + 1])
        del args[i:i + 2]
    filters = [a for a in args if a != "--keep"]
    if not os.access(gdsweep, os.X_OK):
        fail(f"{gdsweep}: not an executable")
    names = [c.name for c in CASES]
    if len(set(names)) != len(names):
        fail("duplicate case names in cases.py")

    t0 = time.monotonic()
    root = work_root or tempfile.mkdtemp(prefix="gdsweep_bad_inputs.")
    os.makedirs(root, exist_ok=True)
    if os.listdir(root):
        fail(f"--work {root}: must be empty")
    corpus_before = snapshot(HERE)
    fx = Fixtures(gdsweep, root)
    print(f"fixtures ready in {time.monotonic() - t0:.1f} s ({root})")

    refused = refused_ok = recovered = recovered_ok = skipped = 0
    failures = []
    for case in CASES:
        if filters and not any(f in case.name for f in filters):
            continue
        if case.nonroot and IS_ROOT:
            skipped += 1
            print(f"SKIP  {case.name}: {case.nonroot} (running as root, which file modes do not stop)")
            continue
        work = os.path.join(root, "cases", case.name)
        os.makedirs(work)
        problems = []
        ph = dict(fx.names, C=HERE, W=work)
        try:
            setup(case, work, fx, ph)
        except Exception as e:  # noqa: BLE001 (a broken case is a failure, not a crash of the runner)
            problems.append(f"setup failed: {e}")
        before = snapshot(work)
        argv = []
        for a in shlex.split(fill(case.cmd, ph)):
            try:
                argv.append(one(work, a) if "*" in a and not problems else a)
            except RuntimeError as e:
                problems.append(str(e))
        code, out, t_case = None, "", time.monotonic()
        if not problems:
            try:
                r = subprocess.run([gdsweep] + argv, cwd=work, capture_output=True, text=True, timeout=120,
                                   stdin=subprocess.DEVNULL)
                code, out = r.returncode, r.stderr + r.stdout
            except subprocess.TimeoutExpired:
                problems.append("timed out")
        if code is not None:
            if code != case.code:
                problems.append(f"exit code {code}, expected {case.code}")
            for s in case.expect:
                if fill(s, ph) not in out:
                    problems.append(f"message lacks {s!r}")
            problems += compare(before, snapshot(work), [fill(m, ph) for m in case.may_change])
            problems += post_checks(case, work, ph)
        msg = first_line(out)
        if case.code == 0:
            recovered += 1
        else:
            refused += 1
        if problems:
            failures.append(case.name)
            print(f"FAIL  {case.name}  exit={code}  {msg}  ({time.monotonic() - t_case:.2f} s)")
            for p in problems:
                print(f"        - {p}")
            for line in out.splitlines()[:8]:
                print(f"        | {line}")
        else:
            if case.code == 0:
                recovered_ok += 1
            else:
                refused_ok += 1
            print(f"PASS  {case.name}  exit={code}  {msg}  ({time.monotonic() - t_case:.2f} s)")
        if not keep:
            restore_modes(work)
            shutil.rmtree(work)

    if snapshot(HERE) != corpus_before:
        failures.append("(corpus files)")
        print("FAIL  the corpus's own files changed while it ran")
    print(f"{refused} bad inputs: {refused_ok} refused correctly"
          + (f"; {recovered} damaged files: {recovered_ok} recovered as documented" if recovered else "")
          + (f"; {skipped} skipped" if skipped else "") + f" ({time.monotonic() - t0:.1f} s)")
    if not keep and work_root is None:
        restore_modes(root)
        shutil.rmtree(root)
    if failures:
        print("failed: " + ", ".join(failures))
        return 1
    if not filters and refused_ok < MIN_REFUSED:
        print(f"fewer than {MIN_REFUSED} refusals")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
