#!/usr/bin/env bash
# Runs in.contact_checks.lmp case by case and compares LAMMPS with MODEL.md section 3.
# Expected values: closed forms where they exist, otherwise a direct velocity-Verlet integration of
# the MODEL.md normal law (F_n = k_n a^1.5 - gamma_n v_n sqrt(a), clamped >= 0) at dt = 8.75e-8 s,
# started at contact (the LAMMPS runs start 1e-7 m apart, hence the 1e-4 tolerances).
# Prints "N passed, N failed"; exits non-zero on a failure. Needs lmp (see run_peer.sh) and awk.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
LMP="$(command -v lmp || true)"
[[ -n "$LMP" ]] || { echo "check_contacts.sh: lmp not found (run run_peer.sh once to install it)" >&2; exit 2; }
work="$(mktemp -d "${TMPDIR:-/tmp}/peer_lammps_checks.XXXXXX")"
pass=0; fail=0

result() {  # case -> RESULT line
  ( cd "$work" && "$LMP" -in "$here/in.contact_checks.lmp" -var case "$1" -log "$work/$1.log" -screen none ) \
    >/dev/null 2>&1 || { echo "RUNFAILED"; return; }
  grep -m1 '^RESULT' "$work/$1.log" || echo "RUNFAILED"
}
field() { sed -nE "s/.* $1=([^ ]+).*/\1/p" <<<"$2"; }
check() {  # name measured expected reltol
  if awk -v m="$2" -v e="$3" -v t="$4" 'BEGIN{d=(m-e)/e; if (d<0) d=-d; exit !(d<=t)}'; then
    echo "PASS $1: lammps $2, expected $3"; pass=$((pass+1))
  else
    echo "FAIL $1: lammps $2, expected $3 (rel. tol. $4)"; fail=$((fail+1))
  fi
}

# 1. grain-wall stiffness: static overlap (m g / k_n)^(2/3), k_n = 8.043e9 N/m^1.5 -> 1.06983e-8 m
l="$(result wall_static)"
check "wall k_n (static overlap, m)" "$(awk -v z="$(field z1 "$l")" 'BEGIN{printf "%.6e", 0.003-z}')" 1.069828e-08 1e-3
# 2. grain-wall restitution at 1 m/s (reference integration: 0.924670)
l="$(result wall_bounce)"; check "wall restitution at 1 m/s" "$(field vz1 "$l")" 0.924670 1e-4
# 3. grain-grain restitution at 1 m/s (reference integration: 0.881473)
l="$(result pair_bounce)"; check "pair restitution at 1 m/s" "$(awk -v v="$(field vx1 "$l")" 'BEGIN{print -2*v}')" 0.881473 1e-4
# 4. Coulomb sliding for 0.0049998 s: v = 0.1 - mu g t, omega = 5 mu g t / (2 r)
l="$(result wall_slide)"
check "sliding velocity after 57140 steps" "$(field vx1 "$l")" "$(awk 'BEGIN{print 0.1-0.3*9.8*57140*8.75e-8}')" 1e-4
check "spin-up after 57140 steps" "$(field wy1 "$l")" "$(awk 'BEGIN{print 5*0.3*9.8*57140*8.75e-8/(2*0.003)}')" 1e-4
# 5. viscous tangential regime: gamma_t sqrt(a) with a the static overlap; after 1/k,
#    k = 3.5 gamma_t sqrt(a) / m: v/v0 = 1 - (1 - e^-1)/3.5
l="$(result wall_creep)"
check "tangential damping (v/v0 after 1/k)" "$(awk -v v="$(field vx1 "$l")" 'BEGIN{print v/1e-4}')" 0.819394 2e-4

echo "logs in $work"
echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
