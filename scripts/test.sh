#!/usr/bin/env bash
# Installs what is missing, configures, builds and runs the test suite (ctest label "unit" and
# friends; long fuzz, soak, long-link (wan) and sanitizer runs have their own steps).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-RelWithDebInfo} >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
cd "$BUILD"
ctest --output-on-failure -j"$(nproc)" -LE "soak|fuzz-long|bench|wan" "$@"
