#!/usr/bin/env bash
# Runs one example plan and draws its figures, in one command:
#   sweeps/examples/run_example.sh NAME [OUT]        e.g.  sweeps/examples/run_example.sh paper-phase
# NAME is a plan of this folder (paper-response, paper-response-long, paper-phase, paper-hysteresis,
# chaos-map, paper-atlas, verdict-table, quick-response, quick-phase, quick-chaos-map, quick-atlas, quick, quick-flat); OUT defaults to NAME in the current folder.
# Rerunning resumes an interrupted sweep (stored runs are kept). Environment: GDSWEEP (the
# binary, default build/gdsweep or gdsweep on PATH), THREADS (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
name=${1:?usage: run_example.sh NAME [OUT]}
out=${2:-$name}
plan="$here/$name.toml"
[ -f "$plan" ] || { echo "run_example.sh: no plan $plan; examples: $(cd "$here" && ls *.toml | sed 's/\.toml$//' | tr '\n' ' ')" >&2; exit 2; }
bin=${GDSWEEP:-}
if [ -z "$bin" ]; then
  if [ -x "$here/../../build/gdsweep" ]; then bin="$here/../../build/gdsweep"; else bin=gdsweep; fi
fi

"$bin" sweep "$plan" -o "$out" --threads "${THREADS:-2}"
"$bin" maps "$out"                                # maps and response curves: $out/maps/
"$bin" status "$out" --runs | tee "$out/runs.txt"  # every run: eta, m/m_p, A_G/g, chaos verdict

# Phase portraits and Poincare sections when the runs recorded z and zdot; the trajectory plot
# (paper Fig. 2) of each cavity at U = 0.75r when they recorded the cavity and the grains' extent.
first=$(ls "$out"/runs/*.h5 | head -1)
if h5ls "$first/signals" 2>/dev/null | grep -q '^zdot '; then
  "$bin" plot phase "$out" -o "$out/phase"
  "$bin" plot poincare "$out" -o "$out/poincare"
fi
if h5ls "$first/signals" 2>/dev/null | grep -q '^grain_top '; then
  for g in flat cone obstacles; do
    "$bin" plot trajectory "$out" --select geometry=$g --select U_r=0.75 -o "$out/trajectory_$g" 2>/dev/null ||
      echo "(no $g run at U = 0.75r: no trajectory plot)"
  done
fi
if h5ls "$first" 2>/dev/null | grep -q '^twins '; then
  "$bin" plot twins "$out" -o "$out/twins"          # the twin runs' separations (chaos verdict evidence)
fi
echo "figures: $out/maps/ $( [ -f "$out/phase.png" ] && echo "$out/phase.png $out/poincare.png") $(ls "$out"/trajectory_*.png 2>/dev/null | tr '\n' ' ')"
