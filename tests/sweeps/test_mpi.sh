#!/usr/bin/env bash
# MPI with 2 ranks on localhost gives the same results as the single-process sweep, and resumes.
# Usage: test_mpi.sh GDSWEEP_BINARY (built with -DGDSWEEP_MPI=ON)
set -euo pipefail
BIN=$1
WORK=$(mktemp -d /tmp/gdsweep_mpi.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
MPIRUN=(mpirun -np 2 --oversubscribe)
[ "$(id -u)" -eq 0 ] && MPIRUN+=(--allow-run-as-root)
{ echo 'name = "mpi"'; cat "$(dirname "$0")/tiny_set.toml"; cat <<'PLAN'
[axes]
geometry = ["flat", "obstacles"]
U_r = [0.5, 1.5]
f = [12.0, 15.0]
PLAN
} > "$WORK/plan.toml"
"$BIN" sweep "$WORK/plan.toml" -o "$WORK/single" --threads 2 --progress none > "$WORK/single.log"
"${MPIRUN[@]}" "$BIN" sweep "$WORK/plan.toml" -o "$WORK/mpi" --threads 1 --progress none > "$WORK/mpi.log" 2>&1 || { cat "$WORK/mpi.log"; exit 1; }
grep -q "x 2 ranks" "$WORK/mpi.log" || { echo "not 2 ranks:"; cat "$WORK/mpi.log"; exit 1; }
D1=$("$BIN" status "$WORK/single" --digest | sed -n 's/^result digest: //p')
D2=$("$BIN" status "$WORK/mpi" --digest | sed -n 's/^result digest: //p')
echo "single process: $D1   2 ranks: $D2"
# an empty digest (status failed, or printed something else) must not pass as "equal"
[ -n "$D1" ] || { echo "FAILED: no digest of the single-process store"; exit 1; }
[ -n "$D2" ] || { echo "FAILED: no digest of the 2-rank store"; exit 1; }
[ "$D1" = "$D2" ] || { echo "FAILED: the 2-rank store differs from the single-process one"; exit 1; }
# resume semantics: a rerun under mpirun has nothing to do
"${MPIRUN[@]}" "$BIN" sweep "$WORK/plan.toml" -o "$WORK/mpi" --threads 1 --progress none > "$WORK/mpi2.log" 2>&1
grep -q "8 reused, 0 run now" "$WORK/mpi2.log" || { cat "$WORK/mpi2.log"; exit 1; }
echo "MPI: identical results, resume skips stored runs"

# continuation paths are whole tasks: each path runs on one rank, the store equals the single process's
{ echo 'name = "mpi-paths"'; cat "$(dirname "$0")/tiny_set.toml"; cat <<'PLAN'
[axes]
geometry = ["flat", "obstacles"]
U_r = [0.5, 1.0, 1.5]
f = [15.0]
[continuation]
axis = "U_r"
direction = "both"
transient_periods = 1
PLAN
} > "$WORK/paths.toml"
"$BIN" sweep "$WORK/paths.toml" -o "$WORK/paths_single" --threads 2 --progress none > "$WORK/ps.log"
"${MPIRUN[@]}" "$BIN" sweep "$WORK/paths.toml" -o "$WORK/paths_mpi" --threads 1 --progress none > "$WORK/pm.log" 2>&1 || { cat "$WORK/pm.log"; exit 1; }
P1=$("$BIN" status "$WORK/paths_single" --digest | sed -n 's/^result digest: //p')
P2=$("$BIN" status "$WORK/paths_mpi" --digest | sed -n 's/^result digest: //p')
echo "continuation paths: single process: $P1   2 ranks: $P2"
[ -n "$P1" ] && [ "$P1" = "$P2" ] || { echo "FAILED: the 2-rank continuation store differs from the single-process one"; exit 1; }

# a refined plan ([refine]): each level is one distributed batch (the task counter reset between
# levels), every rank plans the same next level from the shared folder: the store equals the
# single process's, and a rerun under mpirun runs nothing
{ echo 'name = "mpi-refine"'; cat "$(dirname "$0")/tiny_set.toml"; cat <<'PLAN'
[axes]
U_r = { lin = [0.5, 1.5], n = 2 }
f = { lin = [10.0, 20.0], n = 2 }
[refine]
axes = ["U_r", "f"]
levels = 2
verdict = false
eta = 0.0025
PLAN
} > "$WORK/refine.toml"
"$BIN" sweep "$WORK/refine.toml" -o "$WORK/refine_single" --threads 2 --progress none > "$WORK/rs.log"
"${MPIRUN[@]}" "$BIN" sweep "$WORK/refine.toml" -o "$WORK/refine_mpi" --threads 1 --progress none > "$WORK/rm.log" 2>&1 || { cat "$WORK/rm.log"; exit 1; }
grep -q "x 2 ranks" "$WORK/rm.log" && grep -q "level 2 of 2 planned" "$WORK/rm.log" || { echo "not 2 ranks down to level 2:"; cat "$WORK/rm.log"; exit 1; }
R1=$("$BIN" status "$WORK/refine_single" --digest | sed -n 's/^result digest: //p')
R2=$("$BIN" status "$WORK/refine_mpi" --digest | sed -n 's/^result digest: //p')
echo "refinement: single process: $R1   2 ranks: $R2"
[ -n "$R1" ] && [ "$R1" = "$R2" ] || { echo "FAILED: the 2-rank refined store differs from the single-process one"; exit 1; }
"${MPIRUN[@]}" "$BIN" sweep "$WORK/refine.toml" -o "$WORK/refine_mpi" --threads 1 --progress none > "$WORK/rm2.log" 2>&1
grep -q " 0 run now" "$WORK/rm2.log" || { cat "$WORK/rm2.log"; exit 1; }
echo "MPI refinement: identical results, resume runs nothing"
