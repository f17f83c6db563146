#!/usr/bin/env bash
# Remakes the README's screenshots of the live view: runs the view tests (real server and client
# processes, headless Chromium) and copies what they saved in build/screenshots/ to docs/images/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >/dev/null
(cd build && ctest --output-on-failure -L view)
mkdir -p docs/images
for f in view-2d view-3d overview view-mouse; do cp "build/screenshots/$f.png" "docs/images/$f.png"; done
ls -l docs/images
