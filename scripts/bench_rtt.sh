#!/usr/bin/env bash
# Round-trip distributions of one planning server on loopback, for docs/operations.md's plot:
# 8 sessions at 1 kHz over UDP, over DDS, and over UDP through a long, lossy link (40 ms each
# way ± 5 ms, 2 % loss, the linktest's own impairment). Writes build/rtt/{udp,dds,udp-long}.json
# and, with Debian's matplotlib, build/rtt/rtt.png (scripts/plots.py rtt).
# Usage: scripts/bench_rtt.sh [SECONDS]   (default 5; about 30 s in all)
# Loopback only; every run is bounded and stops by itself.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-5}
[[ $SECS =~ ^[0-9]+$ ]] && [ "$SECS" -ge 1 ] || { echo "bench_rtt.sh: SECONDS must be a whole number >= 1, got '$SECS'" >&2; exit 2; }
bash scripts/build.sh >/dev/null
out=build/rtt
rm -rf "$out" && mkdir -p "$out"
(umask 077 && openssl rand -hex 32 > "$out/key")
export CYCLONEDDS_URI="file://$PWD/configs/dds/loopback.xml"
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT

PORT=$((23000 + $$ % 5000))
build/bin/ariadne-server --scene configs/scenes/maze2d.xml --listen "127.0.0.1:$PORT" --key-file "$out/key" \
  --log-level warn > "$out/server-udp.log" 2>&1 &
UDP_PID=$!
DOMAIN=$((180 + $$ % 50))
build/bin/ariadne-server --scene configs/scenes/maze2d.xml --transport dds --dds-domain "$DOMAIN" \
  --key-file "$out/key" --log-level warn > "$out/server-dds.log" 2>&1 &
DDS_PID=$!
sleep 1

run() {  # NAME ARGS...: one linktest of 8 sessions at 1 kHz
  local name=$1; shift
  build/bin/ariadne-linktest "$@" --key-file "$out/key" --clients 8 --rate 1000 --seconds "$SECS" --quiet \
    --json "$out/$name.json" | head -1
}
run udp --server "127.0.0.1:$PORT"
run dds --transport dds --scene-name maze2d --dds-domain "$DOMAIN"
run udp-long --server "127.0.0.1:$PORT" --delay-ms 40 --jitter-ms 5 --loss 0.02 --impair-seed 1
kill "$UDP_PID" "$DDS_PID"; wait 2>/dev/null || true

if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  /usr/bin/python3 scripts/plots.py rtt "$out/rtt.png" "$out/udp.json" "$out/dds.json" "$out/udp-long.json"
else
  echo "bench_rtt.sh: no matplotlib for /usr/bin/python3: JSON only (scripts/setup.sh installs python3-matplotlib)"
fi
