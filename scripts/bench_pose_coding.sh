#!/usr/bin/env bash
# Table 1 through the split system (tests/test_guided.cpp: path, balls and channels on maze2d and
# narrow2d, over UDP and DDS) with every pose sent and with deadband pose coding, over operator
# seeds: poses sent per second, collisions, completion time and success per scene, method and
# coding, as mean ± standard deviation over the runs (docs/protocol.md, "Pose coding").
# Usage: scripts/bench_pose_coding.sh [SEEDS] [GTEST_FILTER]   (default 5 seeds, every scene and transport;
#        about 75 s per seed and coding). DEADBAND="--deadband-weber 0.2 ..." tries other settings.
# Needs a build (scripts/build.sh); builds nothing itself.
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS=${1:-5}
FILTER=${2:-*}
DEADBAND=${DEADBAND:-}
[ -x build/bin/test_guided ] || { echo "bench_pose_coding.sh: build/bin/test_guided missing (scripts/build.sh)" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for seed in $(seq "$SEEDS"); do
  for coding in every deadband; do
    args="--pose-coding $coding --seed $seed"
    [ "$coding" = deadband ] && args="$args $DEADBAND"
    if ! ARIADNE_GUIDED_CLIENT_ARGS="$args" ARIADNE_GUIDED_REPORTS="$out/$coding/$seed" \
        build/bin/test_guided --gtest_filter="$FILTER" >"$out/$coding-$seed.log" 2>&1; then
      echo "bench_pose_coding.sh: a run failed (seed $seed, $coding):" >&2
      grep -E "Failure|FAILED|Expected|Which is" "$out/$coding-$seed.log" | head -20 >&2 || true
    fi
  done
done
python3 - "$out" <<'PY'
import glob, json, os, statistics, sys
out = sys.argv[1]
runs = {}  # (scene, method, coding) -> list of reports
for path in glob.glob(f"{out}/*/*/*.json"):
    coding = path.split(os.sep)[-3]
    transport, scene, method = os.path.basename(path)[:-5].split("-")
    runs.setdefault((scene, method, coding), []).append(json.load(open(path)))
def ms(xs, fmt="{:.1f}"):
    if not xs: return "-"
    sd = statistics.stdev(xs) if len(xs) > 1 else 0.0
    return (fmt + " ± " + fmt).format(statistics.mean(xs), sd)
print("| scene | method | coding | runs | poses/s | fewer | collisions | time s | completed | fades | longest silence ms, median (max) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for scene in ("maze2d", "narrow2d"):
    for method in ("path", "balls", "channels"):
        every = [j["link"]["poses_sent"] / (j["loop"]["ticks"] * 1e-3) for j in runs.get((scene, method, "every"), [])]
        for coding in ("every", "deadband"):
            js = runs.get((scene, method, coding), [])
            if not js: continue
            rate = [j["link"]["poses_sent"] / (j["loop"]["ticks"] * 1e-3) for j in js]
            silent = [j["link"]["longest_silence_s"] for j in js]
            fewer = f"{100 * (1 - statistics.mean(rate) / statistics.mean(every)):.1f} %" if every and coding != "every" else ""
            print(f"| {scene} | {method} | {coding} | {len(js)} | {ms(rate)} | {fewer} | "
                  f"{ms([j['collisions'] for j in js], '{:.2f}')} | {ms([j['time_s'] for j in js], '{:.2f}')} | "
                  f"{sum(j['completed'] for j in js)}/{len(js)} | {sum(j['watchdog']['fades'] for j in js)} | "
                  f"{1e3 * statistics.median(silent):.0f} ({1e3 * max(silent):.0f}) |")
PY
