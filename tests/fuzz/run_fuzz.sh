#!/usr/bin/env bash
# Runs both libFuzzer targets for SECONDS each on their seed corpora (README.md beside this file).
#   bash tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS [extra libFuzzer flags...]
# New inputs go to BUILD_DIR/tests/fuzz/found/<kind> (kept between runs: a longer run starts
# from what earlier runs found), never to the committed corpus. A crash, an uncaught exception,
# a sanitizer report, a hang (-timeout) or excessive memory (-rss_limit_mb) writes the input to
# BUILD_DIR/tests/fuzz/artifacts/ and fails the script.
set -euo pipefail
build=${1:?usage: run_fuzz.sh BUILD_DIR SECONDS [libFuzzer flags]}
seconds=${2:?usage: run_fuzz.sh BUILD_DIR SECONDS [libFuzzer flags]}
shift 2
dir="$build/tests/fuzz"
dict="$(cd "$(dirname "$0")" && pwd)/toml.dict"  # scene and plan keys, values, TOML syntax
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:print_stacktrace=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
status=0
for kind in scene plan; do
  fuzzer="$dir/fuzz_$kind"
  [ -x "$fuzzer" ] || { echo "run_fuzz.sh: $fuzzer not built (cmake --build $build --target fuzz_$kind)" >&2; exit 2; }
  mkdir -p "$dir/found/$kind" "$dir/artifacts"
  echo "== fuzz_$kind: ${seconds} s on $dir/seeds/$kind ($(ls "$dir/seeds/$kind" | wc -l) seeds)"
  # -timeout: one input longer than 10 s is a hang; -rss_limit_mb: more than 2 GB is a finding;
  # -max_len: seeds are under 2 kB, leave room to grow; -dict: the words mutations splice in.
  if ! "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 -dict="$dict" -print_final_stats=1 \
      -artifact_prefix="$dir/artifacts/${kind}-" "$@" "$dir/found/$kind" "$dir/seeds/$kind" < /dev/null; then
    echo "run_fuzz.sh: fuzz_$kind FAILED; reproduce with: $fuzzer $dir/artifacts/${kind}-<file>" >&2
    status=1
  fi
done
exit $status
