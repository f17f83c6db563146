#!/usr/bin/env bash
# The main job: the Table 1 experiment on the shipped maze. The simulated operator runs every
# guidance method (none, PRM path, attracting balls, local channels) for 20 trials and the table
# is printed; build/maze2d_results.{json,svg} hold the figures and the user paths (Fig. 6 c-f).
# Usage: scripts/demo.sh [SCENE.xml] [TRIALS]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
SCENE=${1:-configs/scenes/maze2d.xml}
TRIALS=${2:-20}
name=$(basename "$SCENE" .xml)
build/bin/ariadne-experiment "$SCENE" --method all --trials "$TRIALS" --seed 1 \
  --json "build/${name}_results.json" --svg "build/${name}_results.svg"
echo
echo "wrote build/${name}_results.json and build/${name}_results.svg"
