#!/usr/bin/env bash
# The 1 kHz loop beside cyclictest (rt-tests), at the same time and the same priority, so both see
# the same machine: prints both lateness figures and the ratio of the p99s (target <= 1.2).
# Usage: scripts/bench_loop.sh [SECONDS]   (default 10; root gets SCHED_FIFO for both). Files in build/loop/.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_RUN=${1:-10}
bash scripts/build.sh >/dev/null
command -v cyclictest >/dev/null || { echo "bench_loop.sh: cyclictest missing (apt-get install rt-tests)" >&2; exit 1; }
out=build/loop  # kept: cyclic.txt and loop.json, for scripts/plots.py lateness
rm -rf "$out" && mkdir -p "$out"
loops=$((SECONDS_RUN * 1000))
prio=()
[ "$(id -u)" -eq 0 ] && prio=(-p80)
cyclictest -t1 -i1000 -l"$loops" -m -q "${prio[@]}" -h 20000 >"$out/cyclic.txt" 2>&1 &
cpid=$!
build/bin/ariadne-loopbench --seconds "$SECONDS_RUN" >"$out/loop.json" 2>"$out/loop.err"
wait "$cpid"
python3 - "$out/cyclic.txt" "$out/loop.json" <<'PY'
import json, sys
hist, total = [], 0
for line in open(sys.argv[1]):
    parts = line.split()
    if len(parts) == 2 and parts[0].isdigit() and parts[1].isdigit():
        us, n = int(parts[0]), int(parts[1])
        if n:
            hist.append((us, n)); total += n
def pct(p):
    need, seen = p * total, 0
    for us, n in hist:
        seen += n
        if seen >= need: return us + 1  # upper edge of the 1 us bin, as the loop reports
    return hist[-1][0] + 1
loop = json.load(open(sys.argv[2]))
c50, c99, cmax = pct(0.5), pct(0.99), hist[-1][0] + 1
print(f"cyclictest      : samples {total}, p50 {c50} us, p99 {c99} us, max {cmax} us")
print(f"ariadne loop    : ticks {loop['ticks']}, overruns {loop['overruns']}, p50 {loop['lateness_p50_us']:.0f} us, "
      f"p99 {loop['lateness_p99_us']:.0f} us, max {loop['lateness_max_us']:.0f} us, "
      f"SCHED_FIFO {loop['sched_fifo']}, mlockall {loop['memory_locked']}")
ratio = loop['lateness_p99_us'] / c99
print(f"p99 ratio loop/cyclictest: {ratio:.2f} (target <= 1.2)")
print(json.dumps({"cyclictest_p99_us": c99, "loop_p99_us": loop['lateness_p99_us'], "ratio_p99": round(ratio, 3)}))
PY
