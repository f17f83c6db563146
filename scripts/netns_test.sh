#!/usr/bin/env bash
# Two network stacks: ariadne-server and ariadne-client in separate Linux network namespaces
# joined by a veth pair, over UDP or DDS, with 25 ± 5 ms each way and 5 % loss on that link
# (kernel netem on both ends; where netem is missing, the client's own impairment with the same
# figures, said in the output). It passes when the client connected, reached the maze's goal
# with no collision (as on loopback: test_split), never reconnected, and its datagrams were
# counted on the veth. Nothing runs outside the two namespaces; they, the veth and every process
# go on any exit. Needs root: exits 77 (ctest: skipped) with one line saying why where the
# namespaces cannot be made.
# Usage: scripts/netns_test.sh udp|dds      (ctest: netns_udp, netns_dds; label netns)
# BUILD_DIR picks the build (default build/); the run's files stay in BUILD_DIR/netns-TRANSPORT.
set -euo pipefail
cd "$(dirname "$0")/.."
TRANSPORT=${1:-}
case "$TRANSPORT" in
  udp | dds) ;;
  *) echo "usage: scripts/netns_test.sh udp|dds" >&2; exit 2 ;;
esac
BUILD=${BUILD_DIR:-build}
for b in ariadne-server ariadne-client; do
  [ -x "$BUILD/bin/$b" ] || { echo "netns_test.sh: $BUILD/bin/$b missing: build first" >&2; exit 2; }
done
BIN=$(cd "$BUILD/bin" && pwd)
SECS=30  # the client's bound: careful.yaml reaches maze2d's goal in about 10 s
START=$(date +%s.%N)

skip() { echo "netns_test.sh: SKIPPED: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "not root (network namespaces and veth need root)"
command -v ip > /dev/null || skip "no 'ip' command (iproute2)"

killns() {  # every process in namespace $1: only this script (or an earlier run of it) starts any
  local pids
  mapfile -t pids < <(ip netns pids "$1" 2> /dev/null || true)
  [ ${#pids[@]} -eq 0 ] || kill -KILL "${pids[@]}" 2> /dev/null || true
}
# A run killed outright (SIGKILL) cannot clean up: its namespaces and what still runs in them
# go at the next run.
for ns in $(ip netns list 2> /dev/null | sed -n 's/^\(ariadne-netns-[0-9]*-[sc]\).*/\1/p'); do
  pid=${ns#ariadne-netns-}
  pid=${pid%-*}
  grep -qs netns_test.sh "/proc/$pid/cmdline" && continue  # a run still going (a zombie has no cmdline)
  killns "$ns"
  ip netns del "$ns" 2> /dev/null || true
done

SNS=ariadne-netns-$$-s CNS=ariadne-netns-$$-c  # the server's and the client's namespaces
SIF=ariadne-s CIF=ariadne-c                    # the veth's ends, named inside their namespaces only
NET=10.231.$(($$ % 250 + 1))
SADDR=$NET.1 CADDR=$NET.2
made=()
cleanup() {
  local rc=$?
  # What still runs in our namespaces, then the namespaces, and the veth with them.
  for ns in "${made[@]}"; do killns "$ns"; done
  wait 2> /dev/null || true
  for ns in "${made[@]}"; do ip netns del "$ns" 2> /dev/null || true; done
  exit $rc
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP

err=$(ip netns add "$SNS" 2>&1) || skip "'ip netns add' failed: $err"
made+=("$SNS")
err=$(ip netns add "$CNS" 2>&1) || skip "'ip netns add' failed: $err"
made+=("$CNS")
# Made inside the namespaces: the veth never appears in this machine's own stack.
err=$(ip link add "$SIF" netns "$SNS" type veth peer name "$CIF" netns "$CNS" 2>&1) || skip "no veth: $err"
ip -n "$SNS" addr add "$SADDR/24" dev "$SIF"
ip -n "$CNS" addr add "$CADDR/24" dev "$CIF"
ip -n "$SNS" link set lo up && ip -n "$SNS" link set "$SIF" up
ip -n "$CNS" link set lo up && ip -n "$CNS" link set "$CIF" up

impair=()
if err=$(ip netns exec "$SNS" tc qdisc add dev "$SIF" root netem delay 25ms 5ms loss 5% 2>&1) \
  && err=$(ip netns exec "$CNS" tc qdisc add dev "$CIF" root netem delay 25ms 5ms loss 5% 2>&1); then
  how="kernel netem on both ends of the veth"
else
  ip netns exec "$SNS" tc qdisc del dev "$SIF" root 2> /dev/null || true  # never netem one way and the shim too
  impair=(--delay-ms 25 --jitter-ms 5 --loss 0.05 --impair-seed $$)
  how="the client's own impairment (no kernel netem: ${err//$'\n'/ })"
fi
echo "netns_test.sh: $TRANSPORT between $SNS ($SADDR) and $CNS ($CADDR), 25 ± 5 ms each way, 5 % loss: $how"

out=$BUILD/netns-$TRANSPORT
rm -rf "$out" && mkdir -p "$out"
out=$(cd "$out" && pwd)
(umask 077 && openssl rand -hex 32 > "$out/key")

# Cyclone DDS per side: the veth only, no multicast, the other end as its one peer.
ddsxml() {
  cat << EOF
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="$1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <Peers><Peer address="$2"/></Peers>
    </Discovery>
    <Internal><SocketReceiveBufferSize min="4MiB"/></Internal>
  </Domain>
</CycloneDDS>
EOF
}
ddsxml "$SIF" "$CADDR" > "$out/server-dds.xml"
ddsxml "$CIF" "$SADDR" > "$out/client-dds.xml"
DOMAIN=$((1 + $$ % 200))

if [ "$TRANSPORT" = udp ]; then
  serve=(--listen "$SADDR:0")
else
  serve=(--transport dds --dds-domain "$DOMAIN")
fi
# Every process under timeout, which passes our TERM on; `ip netns exec` becomes the program.
CYCLONEDDS_URI=file://$out/server-dds.xml timeout -k 2 55 ip netns exec "$SNS" "$BIN/ariadne-server" \
  --scene configs/scenes/maze2d.xml "${serve[@]}" --key-file "$out/key" > "$out/server.log" 2>&1 &
SPID=$!
for _ in $(seq 100); do
  grep -qs "listening on\|serving maze2d" "$out/server.log" && break
  kill -0 "$SPID" 2> /dev/null || break
  sleep 0.1
done
if [ "$TRANSPORT" = udp ]; then
  PORT=$(sed -n "s/^listening on $SADDR:\([0-9]*\).*/\1/p" "$out/server.log")
  [ -n "$PORT" ] || { echo "netns_test.sh: the server did not start" >&2; cat "$out/server.log" >&2; exit 1; }
  where=(--server "$SADDR:$PORT")
else
  grep -q "serving maze2d" "$out/server.log" \
    || { echo "netns_test.sh: the server did not start" >&2; cat "$out/server.log" >&2; exit 1; }
  where=(--transport dds --scene-name maze2d --dds-domain "$DOMAIN")
fi

counters() {  # the veth's packet counters, client end and server end: ctx crx stx srx
  local c s
  c=$(ip netns exec "$CNS" cat /sys/class/net/$CIF/statistics/{tx,rx}_packets)
  s=$(ip netns exec "$SNS" cat /sys/class/net/$SIF/statistics/{tx,rx}_packets)
  echo "$c $s"
}
before=$(counters)

set +e
CYCLONEDDS_URI=file://$out/client-dds.xml timeout -k 2 $((SECS + 10)) ip netns exec "$CNS" "$BIN/ariadne-client" \
  "${where[@]}" --device sim --operator configs/operators/careful.yaml --key-file "$out/key" --method channels \
  --until-goal --seconds "$SECS" --json "$out/client.json" "${impair[@]}" > "$out/client.log" 2>&1 &
wait $!  # in the background: a TERM to this script is handled at once, not after the client
CL=$?
after=$(counters)
kill -TERM "$SPID"
wait "$SPID"
SV=$?
set -e

python3 - "$out" "$TRANSPORT" "$how" "$CL" "$SV" "$before" "$after" "$START" "$(date +%s.%N)" << 'PY'
import json, re, sys
out, transport, how, cl, sv, before, after, t0, t1 = sys.argv[1:]
cl, sv = int(cl), int(sv)
d = [int(a) - int(b) for a, b in zip(after.split(), before.split())]
veth = {"client_tx": d[0], "client_rx": d[1], "server_tx": d[2], "server_rx": d[3]}
fail = []
try:
    C = json.load(open(f"{out}/client.json"))
except Exception:
    C = None
    fail.append(f"client exit {cl}, no report: " + open(f"{out}/client.log").read()[-600:])
server_log = open(f"{out}/server.log").read()
if cl != 0: fail.append(f"client exit {cl}")
if sv != 0: fail.append(f"server exit {sv}: " + server_log[-400:])
if "stopped: sessions 1," not in server_log: fail.append("the server did not count exactly one session: " + server_log[-400:])
m = re.search(r"^stopped: sessions \d+, poses (\d+),", server_log, re.M)
server_poses = int(m.group(1)) if m else 0
if server_poses == 0: fail.append("the server counted no pose")
if C:
    L = C["link"]
    if L["received"] == 0 or C["channel_updates"] == 0: fail.append("the session never connected")
    if not C["completed"]: fail.append(f"the goal was not reached in {C['time_s']} s")
    if C["collisions"] != 0: fail.append(f"{C['collisions']} collisions (0 on loopback, test_split)")
    if L["reconnects"] != 0: fail.append(f"{L['reconnects']} reconnects")
    if L["transport"] != transport: fail.append(f"the client ran over {L['transport']}")
    # Every datagram the client read and every pose the server counted came over the veth.
    if veth["client_rx"] < L["received"]: fail.append(f"the veth carried {veth['client_rx']} packets to the client, which read {L['received']}")
    if veth["server_rx"] < server_poses: fail.append(f"the veth carried {veth['server_rx']} packets to the server, which counted {server_poses} poses")
summary = {"transport": transport, "impairment": how, "run_s": round(float(t1) - float(t0), 1), "veth_packets": veth,
           "server_poses": server_poses, "passed": not fail}
if C:
    L = C["link"]
    summary.update({"completed": C["completed"], "time_s": C["time_s"], "collisions": C["collisions"],
                    "poses_sent": L["poses_sent"], "received": L["received"], "lost": L["lost"],
                    "rtt_p50_us": L["rtt_p50_us"], "rtt_p99_us": L["rtt_p99_us"], "reconnects": L["reconnects"],
                    "fades": C["watchdog"]["fades"], "longest_silence_s": L["longest_silence_s"]})
json.dump(summary, open(f"{out}/netns.json", "w"), indent=2)
print(json.dumps(summary))
for f in fail: print("netns_test.sh: FAILED:", f, file=sys.stderr)
sys.exit(1 if fail else 0)
PY
