#!/usr/bin/python3
"""Checks of a sweep folder's files for the crash-safety and disk-full tests (h5py).

  sweep_files.py check DIR [--killed PID ...]   every file opens and reads in full; temporary
                                                files only of the given (killed) processes
  sweep_files.py snapshot DIR SNAP.json         what is stored now ...
  sweep_files.py kept SNAP.json DIR             ... is still there: stored runs and text files
                                                byte-identical, checkpoints not older, the store
                                                not behind
  sweep_files.py compare REF DIR                every run file and the store hold the same results
  sweep_files.py compare-run A.h5 B.h5          two run files hold the same results

Results are compared value by value, except wall-clock quantities (what `gdsweep status --digest`
leaves out). Exit code 1 with a message on the first failed check.
"""
import hashlib
import json
import os
import re
import sys
import tomllib

import h5py
import numpy as np

TMP = re.compile(r"\.tmp\.(\d+)")  # the code's temporary files: `<file>.tmp.<pid>`
# not results (as in `gdsweep status --digest`): wall-clock quantities
EXCLUDED = {"provenance", "wall_time_s", "created_utc", "settle_wall_time_s", "ns_per_particle_step"}


class Failure(Exception):
    pass


def read_all(f):
    """Reads every attribute and dataset of an open h5py file (external links are not followed)."""
    def one(name, obj):
        for a in obj.attrs:
            obj.attrs[a]
        if isinstance(obj, h5py.Dataset):
            obj[()]
    one("/", f)
    f.visititems(one)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check_file(path, top):
    """Raises Failure unless the file opens and reads in full (and is what its place says)."""
    rel = os.path.relpath(path, top)
    try:
        if path.endswith(".toml"):
            with open(path, "rb") as fh:
                tomllib.load(fh)
            return
        if not path.endswith((".h5", ".a", ".b")):
            return  # not ours to judge (e.g. a lock file)
        with h5py.File(path, "r") as f:
            read_all(f)
            if rel.startswith("checkpoints"):
                if text(f.attrs.get("format")) != "gdsweep-checkpoint" or int(f.attrs.get("complete", 0)) != 1:
                    raise Failure(f"{rel}: not a complete checkpoint")
            elif rel.startswith("runs"):
                if "status" not in f.attrs or "results" not in f:
                    raise Failure(f"{rel}: run file without status or results")
            elif rel == "store.h5":
                n = int(f.attrs["runs_total"])
                for k, ds in f["summary"].items():
                    if ds.shape != (n,):
                        raise Failure(f"store.h5: summary/{k} has shape {ds.shape}, expected ({n},)")
                for rid in f["runs"]:  # the external links resolve to complete run files
                    if "results" not in f["runs"][rid]:
                        raise Failure(f"store.h5: /runs/{rid} does not resolve to a run file")
    except Failure:
        raise
    except Exception as e:  # h5py, OS or TOML errors: unreadable
        raise Failure(f"{rel} cannot be read: {type(e).__name__}: {e}")


def check_folder(top, killed=(), current=None, cleaned=False):
    """Every file readable; temporary files only of `killed` processes (of `current` only, if it
    passed its start-up cleanup). Returns {path: pid} of the temporary files."""
    tmps = {}
    for d, _, files in os.walk(top):
        for name in files:
            path = os.path.join(d, name)
            rel = os.path.relpath(path, top)
            m = TMP.search(name)
            if m:
                pid = int(m.group(1))
                if pid not in killed:
                    raise Failure(f"{rel}: a temporary file left by a process that was not killed")
                if cleaned and pid != current:
                    raise Failure(f"{rel}: a temporary file of an earlier killed process survived the next start")
                tmps[path] = pid
                continue
            check_file(path, top)
    return tmps


def content(obj, path=""):
    """{path: value} of every attribute and dataset, minus the wall-clock quantities."""
    out = {}
    for a in sorted(obj.attrs):
        if a not in EXCLUDED:
            v = obj.attrs[a]
            if a in ("DIMENSION_LIST", "REFERENCE_LIST"):
                v = np.shape(v)  # object references: compared by shape, as the digest does
            out[f"{path}@{a}"] = v
    if isinstance(obj, h5py.Dataset):
        out[path] = obj[()]
        return out
    for k in sorted(obj):
        if k in EXCLUDED:
            continue
        link = obj.get(k, getlink=True)
        if isinstance(link, h5py.ExternalLink):
            out[f"{path}/{k}"] = f"external link {link.filename}:{link.path}"
            continue
        out.update(content(obj[k], f"{path}/{k}"))
    return out


def same(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        return np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return type(a) is type(b) and a == b


def compare(path_a, path_b, what):
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        ca, cb = content(fa), content(fb)
    if ca.keys() != cb.keys():
        raise Failure(f"{what}: objects differ: {sorted(set(ca) ^ set(cb))[:8]}")
    bad = [k for k in ca if not same(ca[k], cb[k])]
    if bad:
        raise Failure(f"{what}: values differ at {bad[:8]}")


def compare_folders(ref, d):
    """Every run of the reference's store and the store itself hold the same results in d."""
    with h5py.File(os.path.join(ref, "store.h5"), "r") as f:
        ids = [x.decode() for x in f["summary/id"][:]]
    for rid in ids:
        compare(os.path.join(ref, "runs", rid + ".h5"), os.path.join(d, "runs", rid + ".h5"), f"runs/{rid}.h5")
    compare(os.path.join(ref, "store.h5"), os.path.join(d, "store.h5"), "store.h5")
    return len(ids)


def sha(path):
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def checkpoint_step(path):
    with h5py.File(path, "r") as f:
        return int(f.attrs["step"])


def snapshot(top):
    """The stored state: run files and text files (bytes), newest checkpointed step, store progress."""
    s = {"files": {}, "checkpoints": {}, "runs_done": -1}
    for d, _, files in os.walk(top):
        for name in files:
            path = os.path.join(d, name)
            rel = os.path.relpath(path, top)
            if TMP.search(name):
                continue
            if rel.startswith("runs") or rel.startswith("settled") or name.endswith(".toml"):
                s["files"][rel] = sha(path)
            elif rel.startswith("checkpoints") and name.endswith((".a", ".b")):
                rid = name[:-2]
                s["checkpoints"][rid] = max(s["checkpoints"].get(rid, -1), checkpoint_step(path))
    store = os.path.join(top, "store.h5")
    if os.path.exists(store):
        with h5py.File(store, "r") as f:
            s["runs_done"] = int(f.attrs["runs_done"])
    return s


def kept(snap, top):
    """Raises Failure unless what `snap` saw stored is still there (and nothing went back)."""
    now = snapshot(top)
    for rel, h in snap["files"].items():
        if rel not in now["files"]:
            raise Failure(f"{rel} was there before and is gone")
        if now["files"][rel] != h:
            raise Failure(f"{rel} changed: a good file was overwritten")
    stored = {os.path.basename(r)[:-3] for r in now["files"] if r.startswith("runs")}
    for rid, step in snap["checkpoints"].items():
        if rid in stored:
            continue  # the run was stored since: its checkpoints were removed
        if now["checkpoints"].get(rid, -1) < step:
            raise Failure(f"checkpoints/{rid}: newest step {now['checkpoints'].get(rid)} < {step} before: progress lost")
    if snap["runs_done"] >= 0 and now["runs_done"] < snap["runs_done"]:
        raise Failure(f"store.h5: runs_done went from {snap['runs_done']} to {now['runs_done']}")
    return now


def main(argv):
    cmd = argv[1] if len(argv) > 1 else ""
    try:
        if cmd == "check" and len(argv) >= 3:
            killed = {int(p) for p in argv[4:]} if len(argv) > 3 and argv[3] == "--killed" else set()
            tmps = check_folder(argv[2], killed)
            n = sum(len(fs) for _, _, fs in os.walk(argv[2]))
            print(f"{argv[2]}: {n - len(tmps)} file(s), all readable" + (f"; {len(tmps)} temporary file(s) of killed processes" if tmps else ""))
        elif cmd == "snapshot" and len(argv) == 4:
            with open(argv[3], "w") as fh:
                json.dump(snapshot(argv[2]), fh)
        elif cmd == "kept" and len(argv) == 4:
            with open(argv[2]) as fh:
                snap = json.load(fh)
            kept(snap, argv[3])
            print(f"{argv[3]}: the {len(snap['files'])} stored file(s) seen before are unchanged, no checkpoint went back, store not behind")
        elif cmd == "compare" and len(argv) == 4:
            n = compare_folders(argv[2], argv[3])
            print(f"{argv[3]}: the {n} run files and the store hold the results of {argv[2]}")
        elif cmd == "compare-run" and len(argv) == 4:
            compare(argv[2], argv[3], argv[3])
            print(f"{argv[3]}: the results of {argv[2]}")
        else:
            print(__doc__, file=sys.stderr)
            return 2
    except Failure as e:
        print(f"FAILED: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
