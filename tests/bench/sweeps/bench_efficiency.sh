#!/usr/bin/env bash
# Parallel efficiency of `gdsweep sweep` with 2 threads, and the checkpoint overhead, measured in
# one go on this machine:
#   efficiency = T(1 thread) / (2 x T(2 threads))    (the issue asks >= 95 %)
#   checkpoint overhead = T(checkpoint every period) / T(no checkpoints) - 1   (1 thread)
# Usage: tests/bench/sweeps/bench_efficiency.sh [GDSWEEP_BINARY] [RUNS] [GRAINS] [DURATION_S]
# The machine should be otherwise idle: the script prints the load average before and after.
set -euo pipefail
BIN=${1:-build/gdsweep}
RUNS=${2:-16}
GRAINS=${3:-100}
DURATION=${4:-0.4}
WORK=$(mktemp -d /tmp/gdsweep_bench.XXXXXX)
trap 'rm -rf "$WORK"' EXIT

plan() {  # $1 = checkpoint table
  cat <<PLAN
name = "bench"
base = "flat"
[set]
"particles.count" = $GRAINS
"time.dt" = 5e-7
"time.duration" = $DURATION
"time.transient" = 0.1
"record.signals" = "none"
[axes]
U_r = [1.0, 1.5]
seed = { replicates = $((RUNS / 2)) }
$1
PLAN
}
plan "[checkpoint]
every_wall_s = 0" > "$WORK/plan.toml"
plan "[checkpoint]
every_wall_s = 0
every_periods = 1" > "$WORK/plan_ckpt.toml"

timed() {  # plan dir threads -> "wall cpu" (seconds; cpu = user + sys of the sweep process)
  local TIMEFORMAT="%R %U %S" t
  t=$( { time "$BIN" sweep "$1" -o "$2" --threads "$3" --progress none > "$2.log" 2>&1 ; } 2>&1 ) || { cat "$2.log"; exit 1; }
  set -- $t
  echo "$1 $(echo "$2 + $3" | bc -l)"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)   cores: $(nproc)"
echo "plan: $RUNS runs of $GRAINS grains, $DURATION s driven, dt 5e-7 s"
read -r T1 C1 <<< "$(timed "$WORK/plan.toml" "$WORK/t1" 1)"
read -r T2 C2 <<< "$(timed "$WORK/plan.toml" "$WORK/t2" 2)"
read -r TC CC <<< "$(timed "$WORK/plan_ckpt.toml" "$WORK/tc" 1)"
D1=$("$BIN" status "$WORK/t1" --digest | sed -n 's/^result digest: //p')
D2=$("$BIN" status "$WORK/t2" --digest | sed -n 's/^result digest: //p')
echo "load average after:  $(cut -d' ' -f1-3 /proc/loadavg)"
printf "T(1 thread)  = %.2f s wall, %.2f CPU-s\nT(2 threads) = %.2f s wall, %.2f CPU-s (%.2f cores busy)\n" "$T1" "$C1" "$T2" "$C2" "$(echo "$C2 / $T2" | bc -l)"
printf "2-thread parallel efficiency = %.1f %%  (T1 / (2 T2), wall clock)\n" "$(echo "100 * $T1 / (2 * $T2)" | bc -l)"
# On a shared machine the wall clock measures the other jobs too; the CPU-time figures separate
# what the sweep did (work inflation from threading, and idle cores in the schedule) from that.
printf "CPU work of the 2-thread sweep / 1-thread sweep = %.3f\n" "$(echo "$C2 / $C1" | bc -l)"
printf "T(1 thread, checkpoint every period) = %.2f s wall, %.2f CPU-s -> checkpoint overhead = %.1f %% (wall), %.1f %% (CPU)\n" "$TC" "$CC" \
  "$(echo "100 * ($TC / $T1 - 1)" | bc -l)" "$(echo "100 * ($CC / $C1 - 1)" | bc -l)"
# The schedule's own loss (imbalance at the end, longest first), independent of other jobs: replay
# the dynamic longest-first schedule on 2 workers with the run times measured by the 1-thread sweep.
/usr/bin/python3 - "$WORK/t1" <<'PY' || true
import sys, h5py, tomllib
d = sys.argv[1]
s = h5py.File(d + "/store.h5", "r")["summary"]
wall = dict(zip((x.decode() for x in s["id"][:]), s["wall_time_s"][:]))
runs = tomllib.load(open(d + "/sweep.toml", "rb"))["runs"]
order = sorted(range(len(runs)), key=lambda i: -float(runs[i]["cost"]))  # the scheduler's order
w = [0.0, 0.0]
for i in order:
    k = w.index(min(w)); w[k] += wall[runs[i]["id"]]
print("schedule efficiency on 2 threads (the longest-first order replayed with the measured run times) = %.1f %%"
      % (100 * sum(wall.values()) / (2 * max(w))))
PY
[ "$D1" = "$D2" ] && echo "1 and 2 threads: identical results (digest $D1)" || { echo "1 and 2 threads: DIFFERENT results ($D1 vs $D2)"; exit 1; }
