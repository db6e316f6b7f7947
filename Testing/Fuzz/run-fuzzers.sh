#!/usr/bin/env bash
# Long runs of the libFuzzer targets (Docs/Reliability.md), one after the other:
#   Testing/Fuzz/run-fuzzers.sh BUILD_DIR SECONDS [Name...]      every target (or those named), SECONDS each
#   Testing/Fuzz/run-fuzzers.sh BUILD_DIR --until N [Name...]    each until its runs.log total reaches N executions
#   Testing/Fuzz/run-fuzzers.sh BUILD_DIR --totals               each target's total executions and seconds
# BUILD_DIR is configured with -DMTFN_FUZZ=ON -DMTFN_SANITIZE=address,undefined and built.
# Each run starts from the seeds (regenerated here) and the corpus earlier runs grew
# (BUILD_DIR/Testing/Fuzz/Work/<Name>); a crash, leak, timeout or finding leaves its input in
# BUILD_DIR/Testing/Fuzz/Findings/. Appends one line per target to BUILD_DIR/Testing/Fuzz/runs.log:
# date, target, seconds, executions, executions/s, corpus size, result. The totals count the
# runs that ended "ok" (a run stopped by a finding or by hand does not count).
set -uo pipefail
build=$(cd "$1" && pwd)
fuzz=$build/Testing/Fuzz
mode=seconds
case ${2:-} in
--until) mode=until limit=${3:?--until needs a number of executions}; shift 3 ;;
--totals) mode=totals; shift 2 ;;
'' | *[!0-9]*) echo "usage: $0 BUILD_DIR SECONDS|--until N|--totals [Name...]" >&2; exit 2 ;;
*) seconds=$2; shift 2 ;;
esac

# total NAME FIELD: the sum over NAME's "ok" lines of runs.log of runs= (FIELD 4) or seconds (FIELD 3).
total() {
  [ -f "$fuzz/runs.log" ] || { echo 0; return; }
  awk -v n="$1" -v f="$2" '$2 == n && $NF == "ok" { v = $f; sub(/^runs=/, "", v); sub(/s$/, "", v); t += v }
    END { printf "%d\n", t }' "$fuzz/runs.log"
}

if [ $mode = totals ]; then
  printf '%-20s %12s %9s\n' target executions seconds
  while read -r name _; do
    [ -n "$name" ] && printf '%-20s %12s %9s\n' "$name" "$(total "$name" 4)" "$(total "$name" 3)"
  done <"$fuzz/corpora.txt"
  exit 0
fi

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
  if [ $mode = until ]; then
    left=$((limit - $(total "$name" 4)))
    [ $left -gt 0 ] || continue
    budget=(-runs="$left" -max_total_time=86400)
  else
    budget=(-max_total_time="$seconds")
  fi
  mkdir -p "$fuzz/Work/$name"
  log=$fuzz/Work/$name.log
  start=$(date +%s)
  # shellcheck disable=SC2086
  "$fuzz/mtfnFuzz$name" "${budget[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$fuzz/Findings/$name-" "$fuzz/Work/$name" $dirs >"$log" 2>&1
  rc=$?
  took=$(($(date +%s) - start))
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  corpus=$(find "$fuzz/Work/$name" -type f | wc -l)
  result=ok
  [ $rc -eq 0 ] || { result="FINDING (rc $rc, see $log)"; status=1; }
  printf '%s %s %ss runs=%s exec/s=%s corpus=%s %s\n' "$(date -u +%FT%TZ)" "$name" "$took" "${runs:-?}" \
    "${rate:-?}" "$corpus" "$result" | tee -a "$fuzz/runs.log"
done <"$fuzz/corpora.txt"
exit $status
