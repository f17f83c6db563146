#!/usr/bin/env bash
# The main job: plan the shipped maze and write its picture (build/maze2d.svg, build/maze2d.json).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
SCENE=${1:-configs/scenes/maze2d.xml}
name=$(basename "$SCENE" .xml)
build/bin/ariadne-plan "$SCENE" --json "build/$name.json" --svg "build/$name.svg"
echo "wrote build/$name.svg and build/$name.json"
