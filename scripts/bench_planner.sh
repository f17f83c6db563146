#!/usr/bin/env bash
# Planner benchmark: Kautham planner cold and warm against OMPL RRTConnect and PRM on the same
# checker, in one process (ratios, median and worst). Not part of the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
build/bin/bench_planner --runs "${RUNS:-7}" --ompl-seconds "${OMPL_SECONDS:-10}" --json build/bench_planner.json \
  configs/scenes/corridor2d.xml configs/scenes/maze2d.xml configs/scenes/serpentine2d.xml configs/scenes/hole3d.xml configs/scenes/doorway_se2.xml configs/scenes/peg_se3.xml "$@"
echo "figures in build/bench_planner.json"
