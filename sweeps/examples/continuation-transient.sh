#!/usr/bin/env bash
# How short may the transient of a continued point be? The run-time/error study's method
# (tests/bench/study): the flat cavity's up path of paper-hysteresis (seed 1, U = 0.5r-1.4r at
# 15 Hz) with 0, 1 and 3 discarded periods per continued point, against a reference path that
# discards 12; eta, m/m_p and A_G/g compared point by point. Two paths at a time (one thread each:
# a path is serial). About 5 min on 2 cores.
#   sweeps/examples/continuation-transient.sh [OUT]      (default OUT: continuation-transient)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-continuation-transient}
bin=${GDSWEEP:-$here/../../build/gdsweep}
mkdir -p "$out"
plan() {  # plan for `transient_periods = $1`
  sed -e 's/^geometry = .*/geometry = ["flat"]/' -e 's/^seed = .*/seed = [1]/' -e 's/^direction = .*/direction = "up"/' \
      -e "s/^transient_periods = .*/transient_periods = $1/" -e "s/^name = .*/name = \"transient-$1\"/" \
      "$here/paper-hysteresis.toml" > "$out/transient-$1.toml"
}
for tp in 12 0 1 3; do plan $tp; done
run() { "$bin" sweep "$out/transient-$1.toml" -o "$out/tp$1" --threads 1 --progress none > "$out/tp$1.log" 2>&1; }
(run 12; run 1) & (run 0; run 3) & wait
/usr/bin/python3 - "$out" <<'PY'
import sys, h5py, numpy as np
out = sys.argv[1]
def load(tp):
    s = h5py.File(f"{out}/tp{tp}/store.h5", "r")["summary"]
    o = np.argsort(s["U_r"][:])
    return {k: s[k][:][o] for k in ("U_r", "eta", "mass_ratio", "A_G_over_g", "path_order", "wall_time_s")}
ref = load(12)
print("transient (periods) | max |d eta| | max |d m/m_p| | max |d A_G/g|/A_G/g | driven periods per continued point | wall s (path)")
for tp in (0, 1, 3, 12):
    r = load(tp)
    c = r["path_order"] > 0  # the continued points (the start is the same run in every variant)
    de = np.max(np.abs(r["eta"][c] - ref["eta"][c]))
    dm = np.max(np.abs(r["mass_ratio"][c] - ref["mass_ratio"][c]))
    da = np.max(np.abs(r["A_G_over_g"][c] / ref["A_G_over_g"][c] - 1))
    print(f"{tp:>3} | {de:.4f} | {dm:.4f} | {da:.4f} | {tp + 15} | {np.sum(r['wall_time_s']):.0f}")
print("per point (U_r: eta, m/m_p, A_G/g for tp = 0, 1, 3, 12):")
rs = {tp: load(tp) for tp in (0, 1, 3, 12)}
for i, u in enumerate(ref["U_r"]):
    print(f"{u:.1f}: " + "  ".join(f"{rs[tp]['eta'][i]:.4f} {rs[tp]['mass_ratio'][i]:.3f} {rs[tp]['A_G_over_g'][i]:.2f}" for tp in (0, 1, 3, 12)))
PY
