#!/usr/bin/env bash
# Installs what is missing, configures, builds and runs the test suite (ctest label "unit" and
# friends; long fuzz, soak, long-link (wan) and sanitizer runs have their own steps).
# The unit tests run once. The tests that run processes against each other in real time (labels
# system, faults, guided, view, netns) get one second run when the first fails, as the sanitizer
# runs do: a loop descheduled on a loaded 2-core machine is not a defect, but a test that fails
# twice is. Every test that passed only on its second run is listed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-RelWithDebInfo} >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
cd "$BUILD"
skip="soak|fuzz-long|bench|wan"
log=Testing/ariadne-processes.log
mkdir -p Testing
rc=0
ctest --output-on-failure -j"$(nproc)" -L unit -LE "$skip" "$@" || rc=1
ctest --output-on-failure -j"$(nproc)" -LE "unit|$skip" --repeat until-pass:2 "$@" 2>&1 | tee "$log" || rc=1
# A test whose first run failed and whose name then shows Passed.
retried=$(awk '/Test +#[0-9]+: .*\*\*\*(Failed|Timeout|Exception)/ { sub(/.*Test +#[0-9]+: /, ""); sub(/ \.+.*/, ""); bad[$0] = 1 }
               /Test +#[0-9]+: .* Passed/ { sub(/.*Test +#[0-9]+: /, ""); sub(/ \.+.*/, ""); if ($0 in bad) print $0 }' "$log")
if [ -n "$retried" ]; then
  echo "test.sh: passed only on a second run (their first run's output is above):"
  echo "$retried" | sed 's/^/  /'
fi
exit $rc
