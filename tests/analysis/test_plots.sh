#!/bin/bash
# Every `gdsweep plot` kind renders a non-empty PNG and PDF from small real runs, and missing data
# gives exit code 2 with a message naming what is missing.
#   test_plots.sh GDSWEEP_BINARY [WORK_DIR]
set -u
G=${1:?usage: test_plots.sh GDSWEEP_BINARY [WORK_DIR]}
W=${2:-$(mktemp -d /tmp/gdsweep_test_plots.XXXXXX)}
mkdir -p "$W/sweep/runs" "$W/out"
fail=0
ok()   { echo "ok:   $*"; }
bad()  { echo "FAIL: $*"; fail=1; }

# Small runs: 20 grains, 0.4 s (3 measured periods after a 0.2 s transient), dt 5e-7 s.
short=(--set particles.count=20 --set time.duration=0.4 --set time.transient=0.2 --set time.dt=5e-7 --force -q)
run() {  # geometry U_r f name
  "$G" run "$1" -o "$W/sweep/runs/$4.h5" --set drive.amplitude_r=$2 --set drive.frequency=$3 "${short[@]}" \
    > "$W/$4.log" 2>&1 || { bad "gdsweep run $1 U=$2 f=$3 (see $W/$4.log)"; cat "$W/$4.log"; }
}
run flat 0.5 15 flat_a
run flat 1.0 15 flat_b
run cone 0.5 15 cone_a
run cone 1.0 15 cone_b
run flat 0.5 14 flat_c
"$G" analyse -q "$W"/sweep/runs/*.h5 > "$W/analyse.log" 2>&1 && ok "analyse" || { bad "analyse"; cat "$W/analyse.log"; }
R=$W/sweep/runs/flat_a.h5

check() {  # name, then the plot arguments
  local name=$1; shift
  if "$G" plot "$@" -o "$W/out/$name" > "$W/out/$name.log" 2>&1 && [ -s "$W/out/$name.png" ] && [ -s "$W/out/$name.pdf" ]; then
    ok "plot $name ($(stat -c %s "$W/out/$name.png") B png, $(stat -c %s "$W/out/$name.pdf") B pdf)"
  else
    bad "plot $name: $*"; cat "$W/out/$name.log"
  fi
}
check trajectory trajectory "$R" --periods 4:6
check phase      phase "$R" "$W/sweep/runs/cone_b.h5"
check poincare   poincare "$R" "$W/sweep/runs/cone_b.h5"
check spectrum   spectrum "$R" --signal F_part
check response   response "$W/sweep" --frequency 15
check response_files response "$W"/sweep/runs/*.h5
check maps       maps "$W/sweep"

# CSV input for response curves
printf 'geometry,U_r,f,eta,mass_ratio,A_G_over_g,status\nflat,0.5,15,0.02,0.9,1.2,completed\nflat,1.0,15,0.05,0.7,2.4,completed\ncone,0.5,15,0.03,0.8,1.3,completed\n' > "$W/summary.csv"
check response_csv response "$W/summary.csv"

# Missing data: exit code 2 and the missing dataset / file named.
expect2() {  # what, pattern, plot arguments
  local what=$1 pat=$2; shift 2
  "$G" plot "$@" -o "$W/out/missing" > "$W/out/missing.log" 2>&1
  local rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$pat" "$W/out/missing.log"; then ok "$what: exit 2, '$(tail -n1 "$W/out/missing.log")'"
  else bad "$what: exit $rc, expected 2 and '$pat'"; cat "$W/out/missing.log"; fi
}
"$G" run flat -o "$W/nosignals.h5" --set record.signals=[] "${short[@]}" > "$W/nosignals.log" 2>&1 || bad "run without signals"
expect2 "missing signal"       "missing dataset /signals/t" trajectory "$W/nosignals.h5"
expect2 "missing file"         "no such file"               phase "$W/does_not_exist.h5"
printf 'a,b\n1,2\n' > "$W/bad.csv"
expect2 "missing CSV column"   "missing column(s)"          response "$W/bad.csv"
expect2 "unknown signal"       "missing dataset /signals/nope" spectrum "$R" --signal nope

if [ $fail -eq 0 ]; then echo "all plot checks passed"; rm -rf "$W"; else echo "work dir kept: $W"; fi
exit $fail
