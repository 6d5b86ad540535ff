#!/usr/bin/env bash
# .ci/run must fail when any of its steps fails, and when a ctest runs no test (issue 11: with
# `a && b && c` chains under `set -e`, a failed configure or build skipped the tests and CI
# stayed green). Runs a copy of .ci/run in a scratch tree whose cmake, ctest and stage scripts are
# stubs; FAIL_AT names the one step that fails (or, for "zero:DIR", the ctest that finds no test).
# Every step must turn the run red; with no failure it must pass. Takes about a second.
#   test_ci_guard.sh REPO_ROOT
set -euo pipefail
REPO=$(cd "${1:?usage: test_ci_guard.sh REPO_ROOT}" && pwd)
W=$(mktemp -d /tmp/gdsweep_ci_guard.XXXXXX)
trap 'rm -rf "$W"' EXIT
mkdir -p "$W/tree/.ci" "$W/tree/cmake" "$W/tree/tests/sweeps" "$W/tree/tests/fuzz" "$W/bin"
echo "exit 0" > "$W/tree/cmake/install-deps.sh"  # (a .ci/run that ignores GDSWEEP_CI_SKIP_DEPS)
cp "$REPO/.ci/run" "$W/tree/.ci/run"
cp "$REPO/README.md" "$W/tree/README.md"
for s in tests/sweeps/test_mpi.sh tests/fuzz/run_fuzz.sh; do
  printf '#!/usr/bin/env bash\necho "stub %s $*" >> "$STUB_LOG"\n[ "$FAIL_AT" != "script:%s" ]\n' "$s" "$(basename "$s")" > "$W/tree/$s"
done
cat > "$W/bin/cmake" <<'STUB'
#!/usr/bin/env bash
step=configure dir=""
while [ $# -gt 0 ]; do
  case $1 in --build) step=build; dir=$2; shift ;; -B) dir=$2; shift ;; esac
  shift
done
echo "cmake $step $dir" >> "$STUB_LOG"
[ "$FAIL_AT" != "$step:$dir" ]
STUB
cat > "$W/bin/ctest" <<'STUB'
#!/usr/bin/env bash
dir=""
while [ $# -gt 0 ]; do [ "$1" = --test-dir ] && dir=$2; shift; done
echo "ctest $dir" >> "$STUB_LOG"
if [ "$FAIL_AT" = "zero:$dir" ]; then echo "No tests were found!!!"; exit 0; fi
if [ "$FAIL_AT" = "ctest:$dir" ]; then echo "50% tests passed, 2 tests failed out of 4"; exit 8; fi
echo "100% tests passed, 0 tests failed out of 4"
STUB
chmod +x "$W/bin/cmake" "$W/bin/ctest"
export PATH="$W/bin:$PATH" GDSWEEP_CI_SKIP_DEPS=1 STUB_LOG="$W/steps.log"

run_ci() {  # FAIL_AT -> exit code of .ci/run
  : > "$STUB_LOG"
  FAIL_AT=$1 bash "$W/tree/.ci/run" > "$W/out.log" 2>&1 && return 0 || return $?
}

fails=0
FAIL_AT=none; export FAIL_AT
if ! run_ci none; then echo "FAIL: .ci/run fails with every step passing:"; cat "$W/out.log"; exit 1; fi
mapfile -t steps < "$STUB_LOG"
[ "${#steps[@]}" -ge 8 ] || { echo "FAIL: only ${#steps[@]} steps seen:"; cat "$STUB_LOG"; exit 1; }
grep -q "^ctest build$" "$STUB_LOG" || { echo "FAIL: the README's test command (ctest on build) did not run"; exit 1; }
modes=()
for s in "${steps[@]}"; do
  case $s in
    "cmake configure "*) modes+=("configure:${s#cmake configure }") ;;
    "cmake build "*) modes+=("build:${s#cmake build }") ;;
    "ctest "*) modes+=("ctest:${s#ctest }" "zero:${s#ctest }") ;;
    "stub "*) f=${s#stub }; f=${f%% *}; modes+=("script:$(basename "$f")") ;;
  esac
done
for m in "${modes[@]}"; do
  if run_ci "$m"; then
    echo "FAIL: .ci/run passed although step '$m' failed"; fails=$((fails + 1))
  else
    echo "ok: '$m' fails .ci/run (exit $?)"
  fi
done
echo "${#modes[@]} failure modes checked, $fails let .ci/run pass"
[ "$fails" -eq 0 ]
