#!/usr/bin/env bash
# The main job, on the shipped maze:
#  1. the split system over loopback: ariadne-server plans the maze, ariadne-client drives the
#     simulated Omni with the simulated operator at 1 kHz, guided by local channels from the
#     server's windows, and prints its report (build/maze2d_client.json);
#  2. the Table 1 experiment: every guidance method, 20 trials, in simulated time
#     (build/maze2d_results.json and .svg).
# Usage: scripts/demo.sh [SCENE.xml] [TRIALS]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
SCENE=${1:-configs/scenes/maze2d.xml}
TRIALS=${2:-20}
name=$(basename "$SCENE" .xml)
mkdir -p build
# Mode 0600: the tools refuse a key that group or others can read (as ssh does).
[ -s build/demo.key ] || (umask 077 && openssl rand -hex 32 > build/demo.key)
chmod 600 build/demo.key  # one made before that rule

echo "== the split system: server and simulated client over loopback =="
build/bin/ariadne-server --scene "$SCENE" --listen 127.0.0.1:0 --key-file build/demo.key > build/demo-server.log 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
port=""
for _ in $(seq 100); do
  port=$(sed -n 's/^listening on 127.0.0.1:\([0-9]*\)$/\1/p' build/demo-server.log)
  [ -n "$port" ] && break
  sleep 0.1
done
[ -n "$port" ] || { echo "demo.sh: the server did not start:" >&2; cat build/demo-server.log >&2; exit 1; }
build/bin/ariadne-client --server "127.0.0.1:$port" --device sim --method channels --key-file build/demo.key \
  --until-goal --seconds 60 --json "build/${name}_client.json" --log-level warn
cat "build/${name}_client.json"
kill -INT $server
wait $server || true
tail -1 build/demo-server.log

echo
echo "== the Table 1 experiment: $TRIALS trials per method, simulated time =="
build/bin/ariadne-experiment "$SCENE" --method all --trials "$TRIALS" --seed 1 \
  --json "build/${name}_results.json" --svg "build/${name}_results.svg"
echo
echo "wrote build/${name}_client.json, build/${name}_results.json and build/${name}_results.svg"
