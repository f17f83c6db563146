#!/usr/bin/env bash
# How many sessions at 1 kHz one planning server carries on this machine with the round trip's
# p99 under 2 ms and no loss, over UDP and over DDS (docs/operations.md). The load is
# ariadne-linktest on the same machine, so both share its cores; beside it, in the same run,
# bench_udp_floor measures what the kernel alone charges per datagram, the baseline the server's
# own CPU per pose is compared with. With perf installed, the server is profiled at the largest
# load that passed, to say where the limit comes from.
# Usage: scripts/bench_capacity.sh [SECONDS_PER_STEP]   (default 5; about 3 minutes in all)
# Loopback only; every step is bounded and stops by itself. Results in build/capacity/.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-5}
bash scripts/build.sh >/dev/null
out=build/capacity
rm -rf "$out" && mkdir -p "$out"
(umask 077 && openssl rand -hex 32 > "$out/key")
export CYCLONEDDS_URI="file://$PWD/configs/dds/loopback.xml"
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT

echo "== kernel floor (bench_udp_floor)"
build/bin/bench_udp_floor | tee "$out/floor.json"

# sweep TRANSPORT THREADS N...: runs the linktest at each N until two in a row fail.
sweep() {
  local transport=$1 threads=$2; shift 2
  local fails=0
  for n in "$@"; do
    local where
    if [ "$transport" = udp ]; then where=(--server "127.0.0.1:$PORT"); else where=(--transport dds --scene-name maze2d --dds-domain "$DOMAIN" --server-pid "$SPID"); fi
    if build/bin/ariadne-linktest "${where[@]}" --key-file "$out/key" --clients "$n" --rate 1000 --seconds "$SECS" \
         --threads "$threads" --quiet --json "$out/$transport-$n.json" \
         --require 'rtt_p99_us<2000' --require 'loss==0' > "$out/$transport-$n.txt" 2>&1; then
      fails=0
    else
      fails=$((fails + 1))
    fi
    head -1 "$out/$transport-$n.txt"
    [ "$fails" -ge 2 ] && break
  done
  return 0
}

# profile TRANSPORT N: perf on the server while the linktest runs N sessions.
profile() {
  command -v perf >/dev/null || { echo "(perf not installed: no profile)"; return 0; }
  local transport=$1 n=$2 where
  if [ "$transport" = udp ]; then where=(--server "127.0.0.1:$PORT"); else where=(--transport dds --scene-name maze2d --dds-domain "$DOMAIN"); fi
  build/bin/ariadne-linktest "${where[@]}" --key-file "$out/key" --clients "$n" --rate 1000 --seconds 5 \
    --threads 2 --quiet > /dev/null 2>&1 &
  local lt=$!
  sleep 1
  perf record -g -p "$SPID" -o "$out/perf-$transport.data" -- sleep 3 > /dev/null 2>&1 || true
  wait "$lt" || true
  perf report -i "$out/perf-$transport.data" --no-children --sort dso -g none 2>/dev/null | grep -v '^#' | grep -v '^$' | head -6 > "$out/profile-$transport-dso.txt" || true
  perf report -i "$out/perf-$transport.data" --no-children --sort symbol -g none 2>/dev/null | grep -v '^#' | grep -v '^$' | head -15 > "$out/profile-$transport-symbols.txt" || true
  echo "-- where the server's time goes ($transport, $n sessions): by object, then the top symbols"
  sed 's/  */ /g' "$out/profile-$transport-dso.txt"
  sed 's/  */ /g' "$out/profile-$transport-symbols.txt" | cut -c1-100
}

best() {  # the largest N whose run held every requirement
  python3 - "$out" "$1" <<'PY'
import glob, json, sys
out, t = sys.argv[1], sys.argv[2]
ok = [json.load(open(f)) for f in glob.glob(f"{out}/{t}-*.json")]
ok = [j["clients"] for j in ok if j.get("passed")]
print(max(ok) if ok else 0)
PY
}

echo "== UDP: one server, 1 kHz per session"
PORT=$((22000 + $$ % 5000))
build/bin/ariadne-server --scene configs/scenes/maze2d.xml --listen "127.0.0.1:$PORT" --key-file "$out/key" \
  --max-sessions 4096 --max-sessions-per-source 4096 --log-level warn > "$out/server-udp.log" 2>&1 &
SPID=$!
sleep 1
sweep udp 2 64 96 128 144 160 192 224 256
UDP_BEST=$(best udp)
profile udp "$(( UDP_BEST > 0 ? UDP_BEST : 64 ))"
kill "$SPID"; wait "$SPID" 2>/dev/null || true

echo "== DDS: one server, 1 kHz per session"
DOMAIN=$((120 + $$ % 60))
build/bin/ariadne-server --scene configs/scenes/maze2d.xml --transport dds --dds-domain "$DOMAIN" \
  --key-file "$out/key" --max-sessions 4096 --max-sessions-per-source 4096 --log-level warn > "$out/server-dds.log" 2>&1 &
SPID=$!
sleep 1
sweep dds 1 8 16 24 32 40 48 64
DDS_BEST=$(best dds)
profile dds "$(( DDS_BEST > 0 ? DDS_BEST : 8 ))"
kill "$SPID"; wait "$SPID" 2>/dev/null || true

python3 - "$out" <<'PY'
import glob, json, sys
out = sys.argv[1]
floor = json.load(open(f"{out}/floor.json"))
batched = floor["batched64"]["send_us"] + floor["batched64"]["recv_us"]
print("\n| transport | sessions | sent/s | loss | p50 us | p99 us | max us | server CPU % | server us/pose | linktest CPU % | passed |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
summary = {}
for t in ("udp", "dds"):
    runs = sorted((json.load(open(f)) for f in glob.glob(f"{out}/{t}-*.json")), key=lambda j: j["clients"])
    for j in runs:
        us = j.get("server_cpu_us_per_pose")
        print(f"| {t} | {j['clients']} | {j['sent'] / j['duration_s']:.0f} | {100 * j['loss']:.3f} % | {j['rtt_us']['p50']:.0f} | "
              f"{j['rtt_us']['p99']:.0f} | {j['rtt_us']['max']:.0f} | {j['server_cpu_percent'] or 0:.0f} | "
              f"{us or 0:.2f} | {j['linktest_cpu_percent']:.0f} | {'yes' if j['passed'] else 'no'} |")
    ok = [j for j in runs if j["passed"]]
    summary[t] = max((j["clients"] for j in ok), default=0)
    if ok:
        top = max(ok, key=lambda j: j["clients"])
        summary[t + "_server_us_per_pose"] = top.get("server_cpu_us_per_pose")
print(f"\nkernel floor: {batched:.2f} us per datagram batched (both ways), "
      f"{floor['single']['send_us'] + floor['single']['recv_us']:.2f} us one call each; "
      f"ceiling for this system's shape on {floor['cores']:.0f} cores: {floor['ceiling_sessions_1khz']['server_batched']:.0f} sessions "
      f"({floor['ceiling_sessions_1khz']['all_batched']:.0f} if every side batched)")
for t in ("udp", "dds"):
    us = summary.get(t + "_server_us_per_pose")
    ratio = f", server CPU per pose / kernel floor per pose (2 datagrams, batched) = {us / (2 * batched):.2f}" if us else ""
    print(f"{t}: {summary[t]} sessions at 1 kHz with p99 < 2 ms and no loss{ratio}")
json.dump({"floor": floor, **summary}, open(f"{out}/summary.json", "w"), indent=2)
PY
