#!/bin/bash
# Short numerical-stability stress test (the CI version of tests/bench/stress/stress.py): tiny
# scenes (20 grains or fewer, 0.14 s) at extreme steps, accelerations, materials and grain counts.
# Each run must complete with finite results and |relative energy residual| <= 0.2 (exit 0), or be
# flagged unstable with a reason and a step (exit 3), or be refused as invalid input without writing
# an output (exit 2). A crash, another exit code, a garbage result or an exit 3 without a stored
# record fails the test. Each case also names the outcomes it may have: the ordinary cases must
# complete (a test that refused or flagged everything would otherwise pass), the extreme ones may
# be flagged or refused, and a step far beyond the stability bound must never "complete".
#   stress_short.sh GDSWEEP_BINARY [WORK_DIR]
set -u
G=${1:?usage: stress_short.sh GDSWEEP_BINARY [WORK_DIR]}
W=${2:-$(mktemp -d /tmp/gdsweep_stress_short.XXXXXX)}
mkdir -p "$W"
MAX_RES=0.2
A100=$(awk 'BEGIN { w = 2 * 3.141592653589793 * 15; printf "%.8g", 100 * 9.8 / (w * w) }')  # Z with Z w^2 = 100 g
n=0 completed=0 unstable=0 refused=0 failed=0

scalar() {  # file dataset -> its value as h5dump prints it
  h5dump -d "$2" "$1" 2>/dev/null | awk '/\(0\):/ { print $2; exit }'
}
attr() {  # file object/attr -> its value (strings keep their quotes)
  h5dump -a "$2" "$1" 2>/dev/null | awk '/\(0\):/ { sub(/^[^:]*: */, ""); print; exit }'
}
finite() { awk -v v="$1" 'BEGIN { exit !(v != "" && v !~ /nan|inf/ && v + 0 == v + 0) }'; }

case_() {  # allowed outcomes (completed|unstable|refused, "|"-separated), name, then gdsweep run arguments
  local allowed=$1 name=$2; shift 2
  n=$((n + 1))
  local out=$W/case$n.h5 log=$W/case$n.log
  rm -f "$out"
  "$G" run flat -o "$out" -q --set time.duration=0.14 --set time.transient=0.06 --set 'record.signals="none"' "$@" > "$log" 2>&1
  local rc=$? verdict detail=""
  if [ $rc -eq 2 ]; then
    if [ -e "$out" ]; then verdict=FAIL; detail="refused but wrote $out"; else verdict=refused; detail=$(head -c 120 "$log"); fi
  elif [ $rc -eq 3 ] && [ ! -e "$out" ]; then
    verdict=FAIL; detail="exit 3 without a stored record (unrecorded failure): $(head -c 200 "$log")"
  elif [ $rc -eq 3 ]; then
    local st reason step
    st=$(attr "$out" /status); reason=$(attr "$out" /results/failure_reason); step=$(attr "$out" /results/failure_step)
    if [ "$st" = '"unstable"' ] && [ -n "$reason" ] && [ -n "$step" ]; then verdict=unstable; detail="step $step: $reason"
    else verdict=FAIL; detail="exit 3 but status $st, reason '$reason', step '$step'"; fi
  elif [ $rc -eq 0 ]; then
    local st eta mr ag res
    st=$(attr "$out" /status)
    eta=$(scalar "$out" /results/eta); mr=$(scalar "$out" /results/mass_ratio)
    ag=$(scalar "$out" /results/A_G_over_g); res=$(scalar "$out" /energy/relative_residual)
    detail="status $st eta=$eta m/mp=$mr A_G/g=$ag res=$res"
    verdict=completed
    case "$st" in '"completed"'|'"converged_early"') ;; *) verdict=FAIL ;; esac
    for v in "$eta" "$mr" "$ag" "$res"; do finite "$v" || verdict=FAIL; done
    [ "$verdict" = completed ] && ! awk -v r="$res" -v m=$MAX_RES 'BEGIN { exit !(r <= m && -r <= m) }' && { verdict=FAIL; detail="$detail (residual above $MAX_RES)"; }
  else
    verdict=FAIL; detail="exit code $rc (crash?)"
  fi
  if [ "$verdict" != FAIL ] && [[ "|$allowed|" != *"|$verdict|"* ]]; then
    detail="$verdict, expected $allowed: $detail"; verdict=FAIL
  fi
  case $verdict in
    completed) completed=$((completed + 1)) ;; unstable) unstable=$((unstable + 1)) ;; refused) refused=$((refused + 1)) ;;
    *) failed=$((failed + 1)); echo "FAIL: $name: $detail"; sed 's/^/    /' "$log" | head -5; return ;;
  esac
  echo "ok:   $name: $verdict: $detail"
}

few=(--set particles.count=20)
case_ "completed"         "20 grains, dt 2e-6"                 "${few[@]}" --set time.dt=2e-6
case_ "refused|unstable"  "20 grains, dt 20x (4e-5)"           "${few[@]}" --set time.dt=4e-5
case_ "completed|unstable" "20 grains, U=3r, dt 4e-6 half_step" "${few[@]}" --set drive.amplitude_r=3 --set time.dt=4e-6 --set 'time.velocity_estimate="half_step"'
case_ "completed"         "20 grains, prescribed 100 g"        "${few[@]}" --set 'drive.mode="prescribed"' --set drive.amplitude=$A100 --set time.dt=1e-6
case_ "unstable"          "20 grains, mu=0, no damping"        "${few[@]}" --set contact.mu=0 --set contact.gamma_n=0 --set contact.gamma_t=0 --set time.dt=2e-6 --set settle.max_time=0.3
case_ "completed"         "20 grains, mu=1"                    "${few[@]}" --set contact.mu=1 --set time.dt=2e-6
case_ "completed"         "20 grains, soft E=1e7, dt 1e-6"     "${few[@]}" --set particles.youngs_modulus=1e7 --set time.dt=1e-6
case_ "refused|unstable"  "20 grains, soft E=1e7, dt 4e-5"     "${few[@]}" --set particles.youngs_modulus=1e7 --set time.dt=4e-5
case_ "refused|unstable"  "20 grains, hard E=1e13, dt 2e-6"    "${few[@]}" --set particles.youngs_modulus=1e13 --set walls.youngs_modulus=1e13 --set time.dt=2e-6
case_ "completed"         "one grain, U=2r"                    --set particles.count=1 --set drive.amplitude_r=2 --set time.dt=2e-6
case_ "completed"         "no grains"                          --set particles.count=0 --set time.dt=2e-6
case_ "refused"           "dt = nan"                           "${few[@]}" --set time.dt=nan
# time.step_rule = "impact" doubles the step in a bed at rest (MODEL.md eq. 7): near the bound it
# must hold or be flagged, past it (the stretched step) be refused.
rest=(--set drive.frequency=10 --set drive.amplitude_r=0.1 --set time.duration=0.3 --set time.transient=0.1 --set 'time.step_rule="impact"')
case_ "completed|unstable" "20 grains at rest, impact rule, dt 4e-6 (8e-6)"   "${few[@]}" "${rest[@]}" --set time.dt=4e-6
case_ "refused"           "20 grains at rest, impact rule, dt 5e-6 (1e-5)"    "${few[@]}" "${rest[@]}" --set time.dt=5e-6

echo "tally: runs $n, completed $completed, flagged unstable $unstable, refused $refused, failed (crash or garbage) $failed"
[ $failed -eq 0 ]
