#!/usr/bin/env bash
# The pose round trip over Cyclone DDS (bench_link --transport dds: the real server, HMAC both
# ways) beside ddsperf ping/pong (Cyclone's own tool) on loopback, in alternating rounds of the
# same run, both at 250 Hz with 64-byte payloads for ddsperf. Prints both p50s and the ratio
# (target <= 1.5). DDS is confined to loopback with multicast off (configs/dds/loopback.xml).
# Usage: scripts/bench_dds.sh [ROUNDS]   (default 8; each round about 5 s: short rounds, so both see the same machine)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-8}
bash scripts/build.sh >/dev/null
command -v ddsperf >/dev/null || { echo "bench_dds.sh: ddsperf missing (apt-get install cyclonedds-tools)" >&2; exit 1; }
export CYCLONEDDS_URI="file://$PWD/configs/dds/loopback.xml"
out=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$out"' EXIT
PERF_DOMAIN=$((100 + $$ % 50))
OURS_DOMAIN=$((160 + $$ % 50))
ddsperf -i "$PERF_DOMAIN" pong > "$out/pong.txt" 2>&1 &
for r in $(seq "$ROUNDS"); do
  ddsperf -i "$PERF_DOMAIN" -D 2 ping 250Hz size 64 > "$out/ping-$r.txt" 2>&1
  build/bin/bench_link --transport dds --dds-domain "$OURS_DOMAIN" --rate 250 --round-trips 500 > "$out/ours-$r.txt"
done
python3 - "$out" "$ROUNDS" <<'PY'
import glob, json, re, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
perf, ours = [], []
for r in range(1, rounds + 1):
    for line in open(f"{out}/ping-{r}.txt"):
        m = re.search(r" 50% ([0-9.]+)us", line)
        if m: perf.append(float(m.group(1)))
    for line in open(f"{out}/ours-{r}.txt"):
        if line.startswith("{"): ours.append(json.loads(line)["pose_p50_us"])
if not perf or not ours:
    sys.exit("bench_dds.sh: no figures (is DDS discovery working on loopback?)")
p, o = statistics.median(perf), statistics.median(ours)
print(f"ddsperf ping/pong (64 B, reliable), median of per-second p50s: {p:.1f} us ({len(perf)} seconds)")
print(f"pose -> answer over DDS (best effort, HMAC), median of round p50s: {o:.1f} us ({len(ours)} rounds)")
print(f"p50 ratio: {o / p:.2f} (target <= 1.5)")
print(json.dumps({"ddsperf_p50_us": p, "pose_p50_us": o, "ratio_p50": round(o / p, 3)}))
PY
