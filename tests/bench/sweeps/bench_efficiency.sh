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

now() { date +%s.%N; }
timed() {  # plan dir threads -> seconds
  local t0 t1
  t0=$(now)
  "$BIN" sweep "$1" -o "$2" --threads "$3" --progress none > "$2.log" 2>&1 || { cat "$2.log"; exit 1; }
  t1=$(now)
  echo "$t1 - $t0" | bc -l
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)   cores: $(nproc)"
echo "plan: $RUNS runs of $GRAINS grains, $DURATION s driven, dt 5e-7 s"
T1=$(timed "$WORK/plan.toml" "$WORK/t1" 1)
T2=$(timed "$WORK/plan.toml" "$WORK/t2" 2)
TC=$(timed "$WORK/plan_ckpt.toml" "$WORK/tc" 1)
D1=$("$BIN" status "$WORK/t1" --digest | sed -n 's/^result digest: //p')
D2=$("$BIN" status "$WORK/t2" --digest | sed -n 's/^result digest: //p')
echo "load average after:  $(cut -d' ' -f1-3 /proc/loadavg)"
printf "T(1 thread)  = %.2f s\nT(2 threads) = %.2f s\n" "$T1" "$T2"
printf "2-thread parallel efficiency = %.1f %%\n" "$(echo "100 * $T1 / (2 * $T2)" | bc -l)"
printf "T(1 thread, checkpoint every period) = %.2f s -> checkpoint overhead = %.1f %%\n" "$TC" "$(echo "100 * ($TC / $T1 - 1)" | bc -l)"
[ "$D1" = "$D2" ] && echo "1 and 2 threads: identical results (digest $D1)" || { echo "1 and 2 threads: DIFFERENT results ($D1 vs $D2)"; exit 1; }
