#!/usr/bin/env bash
# Side-by-side cost of LAMMPS and gdsweep in the two regimes where a sweep spends its time: the
# flat cavity on a prescribed sinusoid at 15 Hz, the paper's dt (8.75e-8 s), from a settled bed,
# one thread each, the two codes run alternately so that both see the same machine load.
#
#   side_by_side.sh [--gdsweep BIN] [--rounds N] [--scale S] [--workdir DIR]
#
#   --gdsweep BIN  gdsweep binary (default: build/gdsweep of this checkout)
#   --rounds N     alternations per regime (default 1); the table gives every round
#   --scale S      multiplies the step counts (default 1; at least 0.8: gdsweep measures whole
#                  drive periods, and the resting run must last one period, 0.067 s)
#   --workdir DIR  where logs and scenes go (default: a fresh mktemp -d)
#
# Regimes (issue 14):  resting packing  Z = 2e-4 m (Gamma = Z w^2/g = 0.18), 1e6 steps;
#                      fluidised        Z = 2e-2 m (Gamma = 18),            4e6 steps.
# Prints a markdown table: ns per particle-step of each code (wall time of the driven phase per
# grain and step; LAMMPS's "Loop time", gdsweep's ns_per_particle_step) and the ratio, for gdsweep
# as it runs by default and without its energy account (which LAMMPS's input does not compute),
# with the load average before and after each round. Needs the Debian package lammps (run_peer.sh
# installs it if missing).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
gdsweep="$root/build/gdsweep"
rounds=1
scale=1
workdir=""

die() { echo "side_by_side.sh: $*" >&2; exit 1; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --gdsweep) gdsweep="$2"; shift 2 ;;
    --rounds)  rounds="$2"; shift 2 ;;
    --scale)   scale="$2"; shift 2 ;;
    --workdir) workdir="$2"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) die "unknown argument: $1 (see --help)" ;;
  esac
done
[[ -x "$gdsweep" ]] || die "gdsweep binary not found: $gdsweep (build it, or pass --gdsweep)"
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive integer"
[[ -n "$workdir" ]] || workdir="$(mktemp -d "${TMPDIR:-/tmp}/side_by_side.XXXXXX")"
mkdir -p "$workdir"

dt=8.75e-8
regimes=("resting_packing 2e-4 1000000" "fluidised 2e-2 4000000")
loadavg() { cut -d' ' -f1 /proc/loadavg; }

echo "| regime | cavity amplitude | steps | round | LAMMPS ns/particle-step | gdsweep | ratio | gdsweep, no energy account | ratio | gdsweep contacts/step | load before/after |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for spec in "${regimes[@]}"; do
  read -r name Z steps <<<"$spec"
  steps="$(awk -v n="$steps" -v s="$scale" 'BEGIN{printf "%d", n*s}')"
  scene="$workdir/$name.toml"
  duration="$(awk -v n="$steps" -v dt="$dt" 'BEGIN{printf "%.10g", n*dt}')"
  cat >"$scene" <<EOF
preset = "flat"
[drive]
mode = "prescribed"
amplitude = $Z
frequency = 15.0
[time]
dt = $dt
duration = $duration
transient = 0.0
align_dt_to_period = false
[record]
signals = "none"
EOF
  # the same without the energy account of MODEL.md §6 (the dissipated power of every contact and
  # the work of F, summed each step): LAMMPS's input computes neither, so this is the like-for-like
  # figure; the first is gdsweep's default
  sed 's/^signals = "none"$/signals = "none"\nenergy_balance = false/' "$scene" >"$workdir/${name}_no_energy.toml"
  for ((k = 1; k <= rounds; ++k)); do
    before="$(loadavg)"
    lout="$("$here/run_peer.sh" --steps "$steps" --var "U=$Z" --workdir "$workdir/lammps_${name}_$k" 2>"$workdir/lammps_${name}_$k.err")" \
      || die "LAMMPS run failed ($name, round $k)"
    l_ns="$(sed -n 's/^lammps_ns_per_particle_step = //p' <<<"$lout")"
    gout="$workdir/gdsweep_${name}_$k.txt"
    OMP_NUM_THREADS=1 "$gdsweep" run "$scene" -o "$workdir/gdsweep_${name}_$k.h5" >"$gout" 2>"$gout.err" \
      || die "gdsweep run failed ($name, round $k; $gout.err)"
    g_ns="$(sed -n 's/^ns_per_particle_step = //p' "$gout")"
    g_steps="$(sed -nE 's/^steps = ([0-9]+).*/\1/p' "$gout")"
    g_contacts="$(sed -nE 's/^grain pairs per step: .*, ([0-9]+) in contact.*/\1/p' "$gout")"
    [[ -n "$g_ns" ]] || die "no ns_per_particle_step in $gout"
    nout="$workdir/gdsweep_${name}_no_energy_$k.txt"
    OMP_NUM_THREADS=1 "$gdsweep" run "$workdir/${name}_no_energy.toml" -o "$workdir/gdsweep_${name}_no_energy_$k.h5" >"$nout" 2>"$nout.err" \
      || die "gdsweep run failed ($name without the energy account, round $k; $nout.err)"
    n_ns="$(sed -n 's/^ns_per_particle_step = //p' "$nout")"
    [[ -n "$n_ns" ]] || die "no ns_per_particle_step in $nout"
    after="$(loadavg)"
    ratio="$(awk -v l="$l_ns" -v g="$g_ns" 'BEGIN{printf "%.2f", l/g}')"
    n_ratio="$(awk -v l="$l_ns" -v g="$n_ns" 'BEGIN{printf "%.2f", l/g}')"
    echo "| $name | $Z m | $steps | $k | $l_ns | $g_ns | ${ratio}x | $n_ns | ${n_ratio}x | ${g_contacts:-?} | $before / $after |"
  done
done
echo
echo "logs and scenes: $workdir"
