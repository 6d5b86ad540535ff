#!/usr/bin/env bash
# Peer benchmark: time LAMMPS on the gdsweep "flat" preset (in.flat_wiggle.lmp) and, optionally,
# gdsweep on a scene file, and print both costs in ns per particle-step.
#
#   run_peer.sh [--steps N] [--settle N] [--input FILE] [--workdir DIR] [--var NAME=VALUE]...
#               [--gdsweep PATH_TO_BINARY --scene SCENE_FILE]
#
#   --steps N     driven (timed) steps, default 200000, at dt = 8.75e-8 s
#   --settle N    settle steps before it, default 600000 at dt = 5e-7 s (0.30 s, see README.md)
#   --input FILE  LAMMPS input, default in.flat_wiggle.lmp beside this script
#   --workdir DIR where the LAMMPS log and gdsweep output go; default a fresh mktemp -d
#                 directory (never the source tree)
#   --var N=V     extra "-var N V" for LAMMPS (e.g. --var U=0.02, --var seed=7)
#   --gdsweep P   also run  P run SCENE -o WORKDIR/out.h5  and parse "ns_per_particle_step = X"
#   --scene F     the scene file for that run (required with --gdsweep)
#
# Output (stdout), one "key = value" per line:
#   lammps_loop_time_s, lammps_steps, lammps_atoms, lammps_particles (grains: the coupled input's
#   proxy atom is not counted), lammps_ns_per_particle_step = loop time / (steps x particles),
#   and with --gdsweep: gdsweep_ns_per_particle_step, ratio_lammps_over_gdsweep.
# Exit status: 0 if the LAMMPS figure was measured (the gdsweep part never fails the script),
# non-zero if LAMMPS could not be installed or run or its timing line was not found.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
steps=200000
settle=600000
input="$here/in.flat_wiggle.lmp"
workdir=""
gdsweep=""
scene=""
extra_vars=()

die() { echo "run_peer.sh: $*" >&2; exit 1; }
need_arg() { [[ $# -ge 2 && -n "$2" ]] || die "option $1 needs a value"; }

while [[ $# -gt 0 ]]; do
  case "$1" in
    --steps)   need_arg "$@"; steps="$2"; shift 2 ;;
    --settle)  need_arg "$@"; settle="$2"; shift 2 ;;
    --input)   need_arg "$@"; input="$2"; shift 2 ;;
    --workdir) need_arg "$@"; workdir="$2"; shift 2 ;;
    --var)     need_arg "$@"; [[ "$2" == *=* ]] || die "--var expects NAME=VALUE"
               extra_vars+=(-var "${2%%=*}" "${2#*=}"); shift 2 ;;
    --gdsweep) need_arg "$@"; gdsweep="$2"; shift 2 ;;
    --scene)   need_arg "$@"; scene="$2"; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    *) die "unknown argument: $1 (see --help)" ;;
  esac
done

[[ "$steps" =~ ^[0-9]+$ && "$steps" -ge 10 ]] || die "--steps must be an integer >= 10"
[[ "$settle" =~ ^[0-9]+$ && "$settle" -ge 10 ]] || die "--settle must be an integer >= 10"
[[ -f "$input" ]] || die "LAMMPS input not found: $input"
input="$(cd "$(dirname "$input")" && pwd)/$(basename "$input")"

# ------------------------------------------------------------------ LAMMPS binary
find_lmp() {
  local c
  for c in lmp lmp_serial lmp_mpi lammps; do
    if command -v "$c" >/dev/null 2>&1; then command -v "$c"; return 0; fi
  done
  return 1
}
if ! LMP="$(find_lmp)"; then
  echo "run_peer.sh: LAMMPS not found, installing the Debian package 'lammps'" >&2
  if [[ "$(id -u)" -eq 0 ]]; then SUDO=(); else SUDO=(sudo); fi
  "${SUDO[@]}" apt-get update >&2 || die "apt-get update failed"
  DEBIAN_FRONTEND=noninteractive "${SUDO[@]}" apt-get install -y lammps >&2 \
    || die "apt-get install lammps failed"
  LMP="$(find_lmp)" || die "lammps installed but no lmp binary on PATH"
fi
lmp_help="$("$LMP" -h 2>/dev/null || true)"
if ! grep -q 'GRANULAR' <<<"$lmp_help"; then
  die "$LMP has no GRANULAR package (pair granular / fix wall/gran needed)"
fi

# ------------------------------------------------------------------ work dir
if [[ -z "$workdir" ]]; then
  workdir="$(mktemp -d "${TMPDIR:-/tmp}/peer_lammps.XXXXXX")"
else
  [[ "$workdir" == /* ]] || workdir="$PWD/$workdir"
  case "$(realpath -m "$workdir")/" in
    "$here"/*) die "--workdir must not be inside the source tree ($here)" ;;
  esac
  mkdir -p "$workdir"
  workdir="$(cd "$workdir" && pwd)"
fi
log="$workdir/log.lammps"

echo "run_peer.sh: LAMMPS = $LMP, input = $input" >&2
echo "run_peer.sh: settle $settle steps, driven $steps steps, log in $log" >&2

# 1 MPI rank (no mpirun) and 1 OpenMP thread
( cd "$workdir" && OMP_NUM_THREADS=1 "$LMP" -in "$input" -log "$log" -screen none \
    -var nsettle "$settle" -var ndrive "$steps" "${extra_vars[@]}" ) \
  || { tail -n 20 "$log" >&2 || true; die "LAMMPS run failed (log: $log)"; }

# the driven run is the first "run" after the DRIVEN PHASE marker
loop_line="$(awk '/^=== DRIVEN PHASE/{d=1} d && /^Loop time of/{print; exit}' "$log")"
[[ -n "$loop_line" ]] || die "no 'Loop time of ...' line after the driven-phase marker in $log"
# "Loop time of X on P procs for N steps with A atoms"
read -r loop_s procs nsteps natoms < <(echo "$loop_line" |
  sed -E 's/^Loop time of ([^ ]+) on ([0-9]+) procs for ([0-9]+) steps with ([0-9]+) atoms.*/\1 \2 \3 \4/')
[[ "$nsteps" =~ ^[0-9]+$ && "$natoms" =~ ^[0-9]+$ ]] || die "cannot parse: $loop_line"
settle_line="$(grep -m1 '^=== SETTLED' "$log" || true)"
# particles = grains (the coupled input has one extra proxy atom, which is not a particle)
ngrains="$(sed -nE 's/^=== PLACED ([0-9]+) grains.*/\1/p' "$log" | head -n 1)"
[[ "$ngrains" =~ ^[0-9]+$ && "$ngrains" -gt 0 ]] || ngrains="$natoms"
lammps_ns="$(awk -v t="$loop_s" -v n="$nsteps" -v a="$ngrains" 'BEGIN{printf "%.2f", t*1e9/(n*a)}')"

echo "lammps_binary = $LMP"
echo "lammps_log = $log"
echo "lammps_settle_steps = $settle"
[[ -n "$settle_line" ]] && echo "lammps_settle_state = ${settle_line#=== SETTLED: }" | sed 's/ ===$//'
echo "lammps_loop_time_s = $loop_s"
echo "lammps_procs = $procs"
echo "lammps_steps = $nsteps"
echo "lammps_atoms = $natoms"
echo "lammps_particles = $ngrains"
echo "lammps_ns_per_particle_step = $lammps_ns"

# ------------------------------------------------------------------ optional gdsweep run
if [[ -n "$gdsweep" ]]; then
  if [[ -z "$scene" ]]; then
    echo "gdsweep: skipped: --gdsweep needs --scene SCENE_FILE" >&2
  elif [[ ! -f "$scene" ]]; then
    echo "gdsweep: skipped: scene file not found: $scene" >&2
  elif [[ ! -x "$gdsweep" ]] && ! command -v "$gdsweep" >/dev/null 2>&1; then
    echo "gdsweep: skipped: binary not found or not executable: $gdsweep" >&2
  else
    gout="$workdir/gdsweep.stdout"
    echo "run_peer.sh: running $gdsweep run $scene -o $workdir/out.h5" >&2
    if OMP_NUM_THREADS=1 "$gdsweep" run "$scene" -o "$workdir/out.h5" >"$gout" 2>"$workdir/gdsweep.stderr"; then
      :
    else
      echo "gdsweep: the run exited with status $? (stderr: $workdir/gdsweep.stderr)" >&2
    fi
    g_ns="$(sed -nE 's/.*ns_per_particle_step[[:space:]]*=[[:space:]]*([-+0-9.eE]+).*/\1/p' "$gout" | tail -n 1)"
    if [[ -z "$g_ns" ]]; then
      echo "gdsweep: no 'ns_per_particle_step = <value>' line in its stdout ($gout)" >&2
    else
      echo "gdsweep_ns_per_particle_step = $g_ns"
      awk -v l="$lammps_ns" -v g="$g_ns" 'BEGIN{ if (g+0 > 0) printf "ratio_lammps_over_gdsweep = %.3f\n", l/g;
                                           else print "ratio_lammps_over_gdsweep = n/a (gdsweep figure <= 0)" }'
    fi
  fi
fi
