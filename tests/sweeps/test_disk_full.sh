#!/usr/bin/env bash
# Disk full: the output lives on a file system that fills up. Every failed write must give exit
# code 4 and a message naming the file and the OS error, keep the last good state (every stored
# file unchanged and readable, store.h5 readable, no checkpoint older than before, no temporary
# file left), and a rerun once there is space must resume to the results of an uninterrupted
# sweep (same `gdsweep status --digest`, same results run by run). The same for one
# `gdsweep run --checkpoint`: a failed checkpoint write keeps the previous good checkpoint, a failed
# output write keeps the checkpoint, and the rerun resumes from it to the uninterrupted result.
#
# Mechanisms: a small tmpfs in a private mount namespace (`unshare -m`), or mounted directly, both
# needing root; else RLIMIT_FSIZE (`ulimit -f`, SIGXFSZ ignored: writes past the limit fail with
# EFBIG, "File too large"), which limits each file rather than the whole folder.
# Usage: test_disk_full.sh GDSWEEP [--mechanism auto|tmpfs|ulimit|all]   (auto: tmpfs if possible)
set -euo pipefail
BIN=$(readlink -f "$1")
WANT=auto
[ "${2:-}" = "--mechanism" ] && WANT=${3:?--mechanism needs a value}
HERE=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
FILES="$PY $HERE/sweep_files.py"

# a private mount namespace: the tmpfs disappears with the test, whatever happens (as root, or
# as a user in a user namespace of its own, where it may mount a tmpfs)
if [ "$WANT" != ulimit ] && [ -z "${GDSWEEP_DISK_FULL_NS:-}" ]; then
  for ns in "-m" "-r -m"; do
    # shellcheck disable=SC2086
    if unshare $ns --propagation private true 2> /dev/null; then
      exec env GDSWEEP_DISK_FULL_NS="unshare $ns" unshare $ns --propagation private bash "$0" "$@"
    fi
  done
fi

WORK=$(mktemp -d /tmp/gdsweep_disk_full.XXXXXX)
MNT=$WORK/small
MOUNTED=0
cleanup() {
  [ "$MOUNTED" = 1 ] && umount "$MNT" 2> /dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() {
  printf "FAILED: %b\n" "$*" >&2
  exit 1
}

{ echo 'name = "diskfull"'; cat "$HERE/tiny_set.toml"; cat << 'PLAN'
[axes]
geometry = ["flat", "obstacles"]
U_r = [0.5, 1.5]
f = [12.0, 15.0]
[checkpoint]
every_wall_s = 0.05
PLAN
} > "$WORK/plan.toml"
cat > "$WORK/scene.toml" << 'SCENE'
preset = "flat"
[particles]
count = 20
[time]
dt = 5e-7
duration = 0.4
transient = 0.05
[record]
signals = "none"   # checkpoints of a constant size (~31 KB; the output ~38 KB)
[neighbor]
skin_r = 0.3       # the lists a checkpoint holds grow with the skin; the limits below are set for this one
SCENE

# ---- the mechanism ------------------------------------------------------------------------------

MECHS=()
if [ "$WANT" != ulimit ]; then
  mkdir -p "$MNT"
  if mount -t tmpfs -o size=1m tmpfs "$MNT" 2> /dev/null; then
    MOUNTED=1
    if [ -n "${GDSWEEP_DISK_FULL_NS:-}" ]; then TMPFS_HOW="a small tmpfs in a private mount namespace ($GDSWEEP_DISK_FULL_NS)"; else TMPFS_HOW="a small tmpfs (mount -t tmpfs)"; fi
    MECHS+=(tmpfs)
  elif [ "$WANT" = tmpfs ]; then
    fail "cannot mount a tmpfs here (needs root, or unshare -m)"
  else
    echo "note: cannot mount a tmpfs (not root, or mounting is not allowed here): using the fallback, RLIMIT_FSIZE"
  fi
fi
if [ "$WANT" = ulimit ] || [ "$WANT" = all ] || [ ${#MECHS[@]} -eq 0 ]; then MECHS+=(ulimit); fi

# Limits, in KiB. tmpfs: what is free on the file system (set by resizing it); ulimit: the largest
# file a command may write.
MECH=
set_free() {  # tmpfs only
  local used
  used=$(df --output=used -k "$MNT" | tail -1 | tr -d ' ')
  mount -o remount,size=$((used + $1))k tmpfs "$MNT"
}
space_back() { if [ "$MECH" = tmpfs ]; then mount -o remount,size=64m tmpfs "$MNT"; fi; }

# attempt LIMIT_KB TAG CMD...: runs CMD with that little space; sets CODE, ERR (stderr file)
attempt() {
  local limit=$1 tag=$2
  shift 2
  ERR=$WORK/$tag.err
  CODE=0
  if [ "$MECH" = tmpfs ]; then
    set_free "$limit"
    "$@" > "$WORK/$tag.out" 2> "$ERR" || CODE=$?
  else
    (
      ulimit -f "$limit"
      trap '' XFSZ # ignored signals stay ignored across exec: the write fails with EFBIG instead
      exec "$@"
    ) > "$WORK/$tag.out" 2> "$ERR" || CODE=$?
  fi
}

# expect_io_error WHERE: exit 4, a message naming a file under WHERE and the OS error
expect_io_error() {
  local where=$1 os_error
  [ "$MECH" = tmpfs ] && os_error="No space left on device" || os_error="File too large"
  [ "$CODE" = 4 ] || fail "expected exit code 4, got $CODE; stderr:\n$(cat "$ERR")"
  grep -q "cannot write $where/[^ ]*: $os_error" "$ERR" || fail "the message does not name the file and \"$os_error\":\n$(cat "$ERR")"
  FILE=$(sed -n "s|.*cannot write \($where/[^ ]*\): $os_error.*|\1|p" "$ERR" | head -1)
  echo "    exit 4: $(grep -m1 "cannot write" "$ERR" | sed "s|$WORK/||g")"
}

digest() { "$BIN" status "$1" --digest | sed -n 's/^result digest: //p'; }

# ---- references: uninterrupted, with space ------------------------------------------------------

"$BIN" sweep "$WORK/plan.toml" -o "$WORK/reference" --threads 2 --progress none > /dev/null
REF_DIGEST=$(digest "$WORK/reference")
[ -n "$REF_DIGEST" ] || fail "no digest for the reference sweep"
"$BIN" run "$WORK/scene.toml" -o "$WORK/reference_run.h5" -q > /dev/null

# ---- the sweep ----------------------------------------------------------------------------------

# The state the "kept" check compares with: empty only while nothing exists yet (no MARKER file);
# a snapshot that cannot be taken of an existing folder fails the test (an empty snapshot would
# make the check vacuous).
snapshot_or_empty() {
  local dir=$1 marker=$2
  if [ -e "$marker" ]; then
    $FILES snapshot "$dir" "$WORK/snap.json" || fail "cannot take a snapshot of $dir"
  else
    echo '{"files": {}, "checkpoints": {}, "runs_done": -1}' > "$WORK/snap.json"
  fi
}

sweep_case() {
  local dir=$1 limits=$2 n=0 failed=0 kinds=""
  echo "  sweep into $([ "$MECH" = tmpfs ] && echo "the small file system" || echo "a folder with a file size limit"):"
  for limit in $limits; do
    n=$((n + 1))
    snapshot_or_empty "$dir" "$dir/sweep.toml"
    attempt "$limit" "sweep$n" "$BIN" sweep "$WORK/plan.toml" -o "$dir" --threads 2 --progress none
    if [ "$CODE" = 0 ]; then
      echo "    (${limit} KiB: the sweep completed)"
      break
    fi
    expect_io_error "$dir"
    grep -q "rerun the same command to resume" "$ERR" || fail "no resume hint:\n$(cat "$ERR")"
    failed=$((failed + 1))
    case "$FILE" in
      */checkpoints/*) kinds+=" checkpoint" ;;
      */runs/*) kinds+=" run-file" ;;
      */settled/*) kinds+=" settled" ;;
      */store.h5) kinds+=" store" ;;
      *) kinds+=" $(basename "$FILE")" ;;
    esac
    $FILES check "$dir" > /dev/null || fail "after the failed write of $FILE"
    $FILES kept "$WORK/snap.json" "$dir" > /dev/null || fail "after the failed write of $FILE"
    echo "    every file readable, no temporary file left, every stored file unchanged"
  done
  [ "$failed" -ge 2 ] || fail "only $failed write failure(s): the limits do not fill the disk"
  space_back
  "$BIN" sweep "$WORK/plan.toml" -o "$dir" --threads 2 --progress none > "$WORK/final.out" 2> "$WORK/final.err" || fail "the resume with space: exit $?:\n$(cat "$WORK/final.err")"
  $FILES check "$dir" > /dev/null
  [ -z "$(ls -A "$dir/checkpoints")" ] || fail "checkpoints left after the complete sweep: $(ls "$dir/checkpoints")"
  local d
  d=$(digest "$dir")
  [ "$d" = "$REF_DIGEST" ] || fail "digest $d after the resume, $REF_DIGEST uninterrupted"
  $FILES compare "$WORK/reference" "$dir" > /dev/null
  echo "    with space: resumed ($(sed -n 's/^diskfull: 8 runs: \([0-9]*\) reused.*/\1 runs reused/p' "$WORK/final.out")), digest $d identical, every run's results identical"
  SWEEP_SUMMARY="$failed failed attempts (writes of:$(echo "$kinds" | tr ' ' '\n' | sort -u | tr '\n' ' ' | sed 's/ $//')) with exit 4, last good state kept, resumed to the same digest"
}

# ---- one run with a checkpoint ------------------------------------------------------------------

run_case() {
  local dir=$1 first=$2 second=$3
  mkdir -p "$dir/checkpoints"
  local ck=$dir/checkpoints/ck out=$dir/out.h5 step
  # A checkpoint every 0.01 s of wall time: the driven phase (0.4 s of drive) takes only about
  # 0.15 s after the settling, and the first attempt needs a third checkpoint to be due before the
  # output is written (at 0.05 s a faster engine wrote only two, and the output failed first).
  local run=("$BIN" run "$WORK/scene.toml" -o "$out" -q --checkpoint "$ck" --checkpoint-every 0.01)
  echo "  gdsweep run --checkpoint:"
  if [ "$MECH" = ulimit ]; then
    # a good checkpoint first: with space, killed once both files exist
    "${run[@]}" > /dev/null 2>&1 &
    local pid=$!
    for _ in $(seq 6000); do
      [ -f "$ck.a" ] && [ -f "$ck.b" ] && break
      sleep 0.01
    done
    kill -9 "$pid" 2> /dev/null || fail "the run ended before it was killed"
    [ -f "$ck.a" ] && [ -f "$ck.b" ] || fail "no checkpoints after 60 s"
    wait "$pid" 2> /dev/null || true
    rm -f "$ck".*.tmp.*  # (the kill's leftover, if any; a sweep deletes them itself)
  fi
  # the checkpoint write fails (tmpfs: when the third one does not fit; ulimit: the first after the resume)
  snapshot_or_empty "$dir" "$ck.a"
  attempt "$first" run1 "${run[@]}"
  expect_io_error "$dir/checkpoints"
  grep -q "last good checkpoint is kept" "$ERR" || fail "no word of the kept checkpoint:\n$(cat "$ERR")"
  [ -f "$ck.a" ] && [ -f "$ck.b" ] || fail "a checkpoint is missing: $(ls "$dir/checkpoints")"
  $FILES check "$dir" > /dev/null
  $FILES kept "$WORK/snap.json" "$dir" > /dev/null
  echo "    the checkpoints stay readable and complete (neither older than before), no temporary file left"
  # the output write fails; the checkpoint stays
  $FILES snapshot "$dir" "$WORK/snap.json"
  attempt "$second" run2 "${run[@]}"
  expect_io_error "$dir"
  [ "$FILE" = "$out" ] || fail "expected the output to fail, not $FILE"
  [ ! -e "$out" ] || fail "$out exists after its write failed"
  $FILES check "$dir" > /dev/null
  $FILES kept "$WORK/snap.json" "$dir" > /dev/null
  echo "    the checkpoints are kept for the rerun"
  space_back
  "${run[@]}" > /dev/null 2> "$WORK/run3.err" || fail "the rerun with space: exit $?:\n$(cat "$WORK/run3.err")"
  step=$($PY -c "import h5py, sys; print(h5py.File(sys.argv[1])['provenance'].attrs['resumed_from_step'])" "$out")
  [ "$step" -gt 0 ] || fail "the rerun did not resume from the checkpoint (resumed_from_step $step)"
  $FILES compare-run "$WORK/reference_run.h5" "$out" > /dev/null
  [ ! -e "$ck.a" ] && [ ! -e "$ck.b" ] || fail "checkpoints left after the output was written"
  echo "    with space: resumed from step $step, results identical to the uninterrupted run, checkpoints removed"
}

for MECH in "${MECHS[@]}"; do
  if [ "$MECH" = tmpfs ]; then
    echo "mechanism: $TMPFS_HOW"
    # the sweep: 4 KiB pages; run files ~57 KB, checkpoints ~33 KB, the store ~38 KB, text files < 2 KB
    mount -o remount,size=64m tmpfs "$MNT"
    sweep_case "$MNT/sweep" "192 0 64 128 128 128 128 192 192 256"
    # one run (checkpoints 31 KB = 32 KiB in pages, output 38 KB = 40 KiB): 80 KiB hold two
    # checkpoints, not a third temporary one; with both kept, 36 KiB more hold a checkpoint's
    # temporary file but not the output
    mkdir -p "$MNT/run"
    run_case "$MNT/run" 80 36
    rm -rf "${MNT:?}"/*
  else
    echo "mechanism: RLIMIT_FSIZE (ulimit -f) on $(df --output=fstype "$WORK" | tail -1) in $WORK$([ "$WANT" = ulimit ] || [ "$WANT" = all ] || echo ": the fallback, a tmpfs could not be mounted")"
    # 45 KiB: store and checkpoints fit, a run file does not; 1 KiB: base_scene.toml does not; 20: the store does not
    sweep_case "$WORK/sweep_ulimit" "45 1 20"
    # 20 KiB: no checkpoint fits; 34 KiB: checkpoints fit, the output does not
    run_case "$WORK/run_ulimit" 20 34
  fi
  echo "disk full ($MECH): sweep: $SWEEP_SUMMARY; run: failed checkpoint and output writes exit 4, the last good checkpoint kept, resumed to identical results"
done
