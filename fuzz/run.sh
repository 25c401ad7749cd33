#!/usr/bin/env bash
# Runs fuzz targets one after another at the lowest priority, each for SECONDS, with ASan + UBSan (from the
# fuzz build), and prints each run's executions. New inputs go to build/fuzz/work/<target> (not committed);
# crashes to build/fuzz/artifacts/<target>/. Usage: fuzz/run.sh SECONDS target...
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${SCANPAINT_FUZZ_BUILD:-$here/../build/fuzz}
seconds=$1
shift
for target in "$@"; do
  work=$build/work/$target
  artifacts=$build/artifacts/$target
  mkdir -p "$work" "$artifacts"
  log=$build/logs/$target-$(date +%Y%m%dT%H%M%S).log
  mkdir -p "$(dirname "$log")"
  seeds=("$here/corpus/$target")
  [[ -d $here/regressions/$target ]] && seeds+=("$here/regressions/$target")
  status=0
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ASAN_OPTIONS=detect_leaks=1 \
    nice -n 19 "$build/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout="${SCANPAINT_FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 \
    -malloc_limit_mb=2048 -max_len=16384 -print_final_stats=1 -artifact_prefix="$artifacts/" \
    "$work" "${seeds[@]}" >"$log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  echo "$target: exit $status, $runs executions in ${seconds} s, log $log"
done
