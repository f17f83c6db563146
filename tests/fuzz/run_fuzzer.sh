#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time on a fresh copy of its seed corpus (the repository's
# corpus is only read) and prints its figures: executions, exec/s, coverage, corpus size, and any
# crash, leak or timeout input. Exit 1 when the fuzzer found something or failed.
# Usage: run_fuzzer.sh BINARY SEED_DIR WORK_DIR SECONDS   (scripts/fuzz.sh and ctest call it)
set -uo pipefail
[ $# -eq 4 ] || { echo "usage: run_fuzzer.sh BINARY SEED_DIR WORK_DIR SECONDS" >&2; exit 2; }
bin=$1 seeds=$2 work=$3 secs=$4
here=$(cd "$(dirname "$0")" && pwd)
name=$(basename "$bin")
[ -x "$bin" ] || { echo "$name: no fuzzer binary at $bin" >&2; exit 2; }

rm -rf -- "${work:?}"
mkdir -p "$work/corpus" "$work/artifacts"
cp -- "$seeds"/* "$work/corpus/"
seeded=$(ls "$work/corpus" | wc -l)

flags=(-max_total_time="$secs" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$work/artifacts/")
case $name in
  fuzz_datagram) flags+=(-max_len=1300) ;;  # past kMaxDatagram (1200) and the mode byte
  fuzz_window) flags+=(-max_len=16384 -dict="$here/window.dict") ;;
  fuzz_scene) flags+=(-max_len=16384 -dict="$here/scene.dict") ;;
  fuzz_yaml) flags+=(-max_len=4096 -dict="$here/yaml.dict") ;;
  fuzz_problem) flags+=(-max_len=8192 -dict="$here/problem.dict") ;;
  fuzz_record) flags+=(-max_len=32768) ;;
esac
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
# Third-party leaks only, each with its reason (Coin3D's init-time global: fuzz_problem).
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$here/../sanitizers/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
"$bin" "${flags[@]}" "$work/corpus" >"$work/fuzzer.log" 2>&1
rc=$?

stat() { sed -n "s/^stat::$1: *//p" "$work/fuzzer.log" | tail -1; }
done_line=$(grep -E '^#[0-9]+[[:space:]].* cov: ' "$work/fuzzer.log" | tail -1)  # DONE, or the last before a crash
cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$done_line")
ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$done_line")
files=$(ls "$work/corpus" | wc -l)
bytes=$(du -sk "$work/corpus" | cut -f1)
printf '%s: %s s, %s executions, %s exec/s, cov %s, ft %s, corpus %s files (%s seeds, %s new units, %s KB), peak RSS %s MB\n' \
  "$name" "$secs" "$(stat number_of_executed_units)" "$(stat average_exec_per_sec)" "${cov:-?}" "${ft:-?}" \
  "$files" "$seeded" "$(stat new_units_added)" "$bytes" "$(stat peak_rss_mb)"

found=$(find "$work/artifacts" -type f | sort)
if [ -n "$found" ] || [ $rc -ne 0 ]; then
  echo "$name: FOUND a problem (exit $rc); log $work/fuzzer.log"
  for f in $found; do echo "  $(basename "$f" | cut -d- -f1): $f  (reproduce: $bin $f)"; done
  grep -E '^(==[0-9]+==ERROR|SUMMARY|.*invariant violated|.*runtime error|.*terminate called)' "$work/fuzzer.log" | head -5 | sed 's/^/  /'
  exit 1
fi
exit 0
