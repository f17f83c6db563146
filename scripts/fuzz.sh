#!/usr/bin/env bash
# Builds the libFuzzer targets with clang-14 into build-fuzz (ASan + UBSan, -DARIADNE_FUZZ=ON) and runs
# each for SECONDS_PER_TARGET (default 60) on a copy of its seed corpus in tests/fuzz/corpus (the
# repository's corpus is only read). Prints per target: executions, exec/s, coverage, corpus size and
# any crash, leak or timeout input; exits 1 if any target found one. docs/operations.md.
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     targets: fuzz_datagram fuzz_window fuzz_scene fuzz_yaml fuzz_problem fuzz_record
# The same runs under ctest in build-fuzz: `ctest -L '^fuzz$'` (20 s each), `ctest -L fuzz-long` (10 min each).
set -euo pipefail
cd "$(dirname "$0")/.."
ALL=(fuzz_datagram fuzz_window fuzz_scene fuzz_yaml fuzz_problem fuzz_record)
PER_TARGET=60
if [ $# -gt 0 ] && [[ $1 =~ ^[0-9]+$ ]]; then
  PER_TARGET=$1
  shift
fi
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${ALL[@]}")
for t in "${TARGETS[@]}"; do
  [[ " ${ALL[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target '$t' (expected: ${ALL[*]})" >&2; exit 2; }
done

bash scripts/setup.sh fuzz  # the build's packages, and clang-14 with its libFuzzer runtime
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
start=$SECONDS
CC=clang-14 CXX=clang++-14 cmake -S . -B "$BUILD" -G Ninja -DARIADNE_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$BUILD" -j"$(nproc)" --target "${TARGETS[@]}"
echo "fuzz.sh: $BUILD configured and built in $((SECONDS - start)) s"

failed=()
for t in "${TARGETS[@]}"; do
  bash tests/fuzz/run_fuzzer.sh "$BUILD/bin/$t" "tests/fuzz/corpus/$t" "$BUILD/fuzz-runs/$t" "$PER_TARGET" || failed+=("$t")
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: found problems in: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz.sh: no crash, leak or timeout in ${#TARGETS[@]} target(s) x ${PER_TARGET} s"
