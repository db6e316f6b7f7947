#!/usr/bin/env bash
# Long runs of the libFuzzer targets (Docs/Reliability.md), one after the other:
#   Testing/Fuzz/run-fuzzers.sh BUILD_DIR SECONDS [Name...]      (default: every target)
# BUILD_DIR is configured with -DMTFN_FUZZ=ON -DMTFN_SANITIZE=address,undefined and built.
# Each run starts from the seeds (regenerated here) and the corpus earlier runs grew
# (BUILD_DIR/Testing/Fuzz/Work/<Name>); a crash, leak, timeout or finding leaves its input in
# BUILD_DIR/Testing/Fuzz/Findings/. Appends one line per target to BUILD_DIR/Testing/Fuzz/runs.log:
# date, target, seconds, executions, executions/s, corpus size, result.
set -uo pipefail
build=$(cd "$1" && pwd)
seconds=$2
shift 2
fuzz=$build/Testing/Fuzz
root=$(cd "$(dirname "$0")/../.." && pwd)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/Testing/Sanitizers/lsan.supp}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
"$fuzz/mtfnFuzzSeeds" "$fuzz/Seeds" "$root/../shared/data" || exit 1
mkdir -p "$fuzz/Findings"
status=0
while read -r name dirs; do
  [ -n "$name" ] || continue
  if [ $# -gt 0 ] && [[ " $* " != *" $name "* ]]; then continue; fi
  mkdir -p "$fuzz/Work/$name"
  log=$fuzz/Work/$name.log
  # shellcheck disable=SC2086
  "$fuzz/mtfnFuzz$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$fuzz/Findings/$name-" "$fuzz/Work/$name" $dirs >"$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  corpus=$(find "$fuzz/Work/$name" -type f | wc -l)
  result=ok
  [ $rc -eq 0 ] || { result="FINDING (rc $rc, see $log)"; status=1; }
  printf '%s %s %ss runs=%s exec/s=%s corpus=%s %s\n' "$(date -u +%FT%TZ)" "$name" "$seconds" "${runs:-?}" \
    "${rate:-?}" "$corpus" "$result" | tee -a "$fuzz/runs.log"
done <"$fuzz/corpora.txt"
exit $status
