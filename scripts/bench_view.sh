#!/usr/bin/env bash
# Does the view slow the 1 kHz loop? The same session (maze2d, channels, the careful operator,
# S seconds, one server) in turns: without a view (plain), with the view serving nobody (view),
# and with the view drawn by headless Chromium on the same machine (page). Prints the loop's
# lateness p99 and max and the overruns per run, and the ratios of the median p99s against plain.
# view/plain is the view's own cost; page/view is a browser's CPU beside the loop on this machine.
# Rounds alternate so that all three see the same machine.
# Usage: scripts/bench_view.sh [SECONDS] [ROUNDS]   (defaults 10 and 2; traffic on loopback only)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_RUN=${1:-10}
ROUNDS=${2:-2}
bash scripts/build.sh >/dev/null
out=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$out"
}
trap cleanup EXIT
(umask 077 && openssl rand -hex 32 >"$out/key")
build/bin/ariadne-server --scene configs/scenes/maze2d.xml --listen 127.0.0.1:0 --key-file "$out/key" \
  >"$out/server.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q "listening on" "$out/server.log" && break; sleep 0.1; done
port=$(sed -n 's/^listening on 127.0.0.1://p' "$out/server.log")
[ -n "$port" ] || { cat "$out/server.log" >&2; exit 1; }
client=(build/bin/ariadne-client --server "127.0.0.1:$port" --key-file "$out/key" --device sim
        --operator configs/operators/careful.yaml --seconds "$SECONDS_RUN" --goal-at "4:0.05,0.95" --goal-at "8:0.95,0.05")
for r in $(seq "$ROUNDS"); do
  for mode in plain view page; do
    json="$out/$mode-$r.json"
    if [ "$mode" = plain ]; then
      "${client[@]}" --json "$json" >"$out/$mode-$r.log" 2>&1
    elif [ "$mode" = view ]; then
      "${client[@]}" --view 127.0.0.1:0 --json "$json" >"$out/$mode-$r.log" 2>&1
    else
      "${client[@]}" --view 127.0.0.1:0 --json "$json" >"$out/$mode-$r.log" 2>&1 &
      cpid=$!
      for _ in $(seq 100); do grep -q "view on http" "$out/$mode-$r.log" && break; sleep 0.05; done
      url=$(sed -n 's/^view on //p' "$out/$mode-$r.log")
      chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
        --user-data-dir="$out/chromium-$r" --remote-debugging-port=0 --window-size=1200,800 "$url" \
        >"$out/chromium-$r.log" 2>&1 &
      bpid=$!
      pids+=("$bpid")
      wait "$cpid"
      kill "$bpid" 2>/dev/null || true
    fi
  done
done
python3 - "$out" "$ROUNDS" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
p99 = {"plain": [], "view": [], "page": []}
for r in range(1, rounds + 1):
    for mode in ("plain", "view", "page"):
        j = json.load(open(f"{out}/{mode}-{r}.json"))
        l = j["loop"]
        p99[mode].append(l["lateness_p99_us"])
        drawn = j.get("view", {}).get("frames_rendered", "-")
        print(f"round {r} {mode:5}: ticks {l['ticks']}, overruns {l['overruns']}, lateness p99 {l['lateness_p99_us']:.0f} us, "
              f"max {l['lateness_max_us']:.0f} us, frames the page drew {drawn}")
m = {k: statistics.median(v) for k, v in p99.items()}
print(f"median p99: plain {m['plain']:.0f} us, view {m['view']:.0f} us, page {m['page']:.0f} us; "
      f"view/plain {m['view'] / m['plain']:.2f}, page/plain {m['page'] / m['plain']:.2f}")
PY
