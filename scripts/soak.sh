#!/usr/bin/env bash
# The soak, like Cyclone's `ddsperf sanity`: one planning server, 8 sessions at 1 kHz from
# ariadne-linktest, and one real simulated client (1 kHz loop, its own pose stream) beside them,
# for SECONDS (default 600). It passes when every pose was answered (linktest loss 0, the
# server's own count agrees), the client ran without a fade, and neither the server's nor the
# client's resident memory grew by more than the limit after the warm-up (a tenth of the run).
# Usage: scripts/soak.sh [SECONDS] [udp|dds]       (ctest runs 60 s as label soak60, 600 s as soak)
# BUILD_DIR picks the build (default build/; built first if it has no binaries). Loopback only.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-600}
TRANSPORT=${2:-udp}
BUILD=${BUILD_DIR:-build}
GROWTH_KB=${SOAK_GROWTH_KB:-2048}  # resident growth allowed after the warm-up, per process
[ -x "$BUILD/bin/ariadne-linktest" ] || bash scripts/build.sh >/dev/null
BIN=$BUILD/bin
out=$BUILD/soak-$TRANSPORT-$SECS
rm -rf "$out" && mkdir -p "$out"
(umask 077 && openssl rand -hex 32 > "$out/key")
export CYCLONEDDS_URI="file://$PWD/configs/dds/loopback.xml"
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT

DOMAIN=$((180 + $$ % 40))
if [ "$TRANSPORT" = udp ]; then
  "$BIN/ariadne-server" --scene configs/scenes/maze2d.xml --listen 127.0.0.1:0 --key-file "$out/key" \
    --log-level warn > "$out/server.log" 2>&1 &
else
  "$BIN/ariadne-server" --scene configs/scenes/maze2d.xml --transport dds --dds-domain "$DOMAIN" \
    --key-file "$out/key" --log-level warn > "$out/server.log" 2>&1 &
fi
SPID=$!
for _ in $(seq 100); do grep -q "listening on\|serving maze2d" "$out/server.log" && break; sleep 0.1; done
if [ "$TRANSPORT" = udp ]; then
  PORT=$(sed -n 's/^listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$out/server.log")
  [ -n "$PORT" ] || { echo "soak.sh: the server did not start" >&2; cat "$out/server.log" >&2; exit 1; }
  where_lt=(--server "127.0.0.1:$PORT"); where_cl=(--server "127.0.0.1:$PORT")
else
  where_lt=(--transport dds --scene-name maze2d --dds-domain "$DOMAIN" --server-pid "$SPID")
  where_cl=(--transport dds --scene-name maze2d --dds-domain "$DOMAIN")
fi

"$BIN/ariadne-client" "${where_cl[@]}" --device sim --key-file "$out/key" --seconds "$SECS" \
  --operator configs/operators/careful.yaml --json "$out/client.json" --log-level warn > "$out/client.log" 2>&1 &
CPID=$!
# The client's resident memory every second (the linktest samples the server's itself).
( while kill -0 "$CPID" 2>/dev/null; do
    awk '/^VmRSS:/ {print $2}' "/proc/$CPID/status" 2>/dev/null || true
    sleep 1
  done ) > "$out/client_rss.txt" &

set +e
"$BIN/ariadne-linktest" "${where_lt[@]}" --key-file "$out/key" --clients 8 --rate 1000 --seconds "$SECS" \
  --quiet --json "$out/linktest.json" --require 'loss==0' --require "server_rss_growth_kb<=$GROWTH_KB" \
  > "$out/linktest.txt" 2>&1
LT=$?
wait "$CPID"
CL=$?
kill -TERM "$SPID"
wait "$SPID"
SV=$?
set -e

python3 - "$out" "$SECS" "$GROWTH_KB" "$LT" "$CL" "$SV" <<'PY'
import json, sys
out, secs, limit, lt, cl, sv = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), *map(int, sys.argv[4:])
fail = []
try:
    L = json.load(open(f"{out}/linktest.json"))
except Exception:
    L = None
    fail.append(f"linktest exit {lt}, no report: " + open(f"{out}/linktest.txt").read()[-400:])
try:
    C = json.load(open(f"{out}/client.json"))
except Exception:
    C = None
    fail.append(f"client exit {cl}, no report: " + open(f"{out}/client.log").read()[-400:])
rss = [int(x) for x in open(f"{out}/client_rss.txt").read().split() if x.strip().isdigit()]
warm = max(1, len(rss) // 10)
client_growth = rss[-1] - rss[warm] if len(rss) > warm else None
if sv != 0: fail.append(f"server exit {sv}")
if L:
    if lt != 0: fail.append(f"linktest exit {lt}: " + "; ".join(r["require"] + f" (measured {r['measured']})" for r in L["requirements"] if not r["held"]))
    if L["server_counted"]["datagrams_received"] < L["sent"]: fail.append("the server counted fewer datagrams than were sent")
if C:
    lost = C["link"]["lost"] / max(1, C["link"]["poses_sent"])
    if C["watchdog"]["fades"] != 0: fail.append(f"the client faded {C['watchdog']['fades']} times")
    if lost > 0.001: fail.append(f"the client lost {100 * lost:.3f} % of its round trips")
if client_growth is None or client_growth > limit: fail.append(f"client resident memory grew {client_growth} KiB after the warm-up (limit {limit})")
summary = {
    "seconds": secs, "sessions": L and L["sessions"], "sent": L and L["sent"], "received": L and L["received"],
    "loss": L and L["loss"], "rtt_us": L and L["rtt_us"], "server_rss_kb": L and L["server_rss_kb"],
    "server_rss_growth_kb": L and L["server_rss_growth_kb"], "client_rss_kb": {"after_warmup": rss[warm] if len(rss) > warm else None, "end": rss[-1] if rss else None},
    "client_rss_growth_kb": client_growth, "client_poses_sent": C and C["link"]["poses_sent"], "client_lost": C and C["link"]["lost"],
    "client_fades": C and C["watchdog"]["fades"], "passed": not fail}
json.dump(summary, open(f"{out}/soak.json", "w"), indent=2)
print(json.dumps(summary))
for f in fail: print("soak.sh: FAILED:", f, file=sys.stderr)
sys.exit(1 if fail else 0)
PY
