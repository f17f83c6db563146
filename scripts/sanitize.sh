#!/usr/bin/env bash
# The whole suite under a sanitizer, in its own build directory:
#   scripts/sanitize.sh asan [ctest args...]   AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer
#   scripts/sanitize.sh tsan [ctest args...]   ThreadSanitizer
# Builds into build-asan/ or build-tsan/ (BUILD_DIR overrides) with clang-14 (SANITIZE_COMPILER=gcc
# for gcc 12: the main build's compiler, twice the compile time under a sanitizer: 93 s against
# 47 s for the view server's file under ASan + UBSan) and the flags on the command line
# (CMakeLists.txt is not touched), then runs ctest there: everything but the soak, fuzz-long,
# bench, guided, netns and wan labels, or what the ctest arguments select (e.g. `-L unit`, `-R udp -j1`;
# without a -L/-LE of their own those labels stay excluded). "guided" is the long zero-collision
# runs of every method through the split system, whose client and server paths the system tests
# already take; "netns" tests the network between them (its logs are outside the safety net);
# "wan" is the same guided runs over long links, minutes long.
# Any report fails: the test binaries and every child process they spawn (ariadne-server,
# -client, -linktest from the same build) inherit the options below, stop at the first report
# with a non-zero exit code the tests check, and write the report to stderr (into the test's
# output, or into the child's log file, which the tests print on failure). As a safety net for
# children whose exit code a test does not check, every child log is kept under the run's own
# TMPDIR and scanned afterwards; a report found there fails the run too.
# SANITIZE_LEAVE_OUT names binaries not to build (default: test_guided test_wan); their tests are skipped.
# Process tests (labels system, faults, view; SANITIZE_PROCESS_LABELS) run one at a time after the rest (SANITIZE_PROCESS_JOBS,
# default 1), a failed one tried once more (SANITIZE_PROCESS_TRIES, default 2): they start real servers and 1 kHz SCHED_FIFO clients, assert on link silence (the
# watchdog's 0.1 s), round trips and session counts, and under a sanitizer two of them side by side
# on 2 cores are timing-flaky; alone they pass.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

kind=${1:-}
case "$kind" in
  asan)
    # float-cast-overflow (a double outside an integer's range, NaN included, converted to it) is
    # not in gcc's "undefined" and is named for it; the whole suite is clean with it (2026-12-13).
    # SANITIZE_FLOAT_CAST=0 leaves it out.
    if [ "${SANITIZE_FLOAT_CAST:-1}" != 0 ]; then
      FLAGS="-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=undefined,float-cast-overflow"
    else
      FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
    fi
    LINK="-fsanitize=address,undefined"
    ;;
  tsan)
    FLAGS="-fsanitize=thread -fno-omit-frame-pointer"
    LINK="-fsanitize=thread"
    ;;
  *)
    echo "usage: scripts/sanitize.sh asan|tsan [ctest args...]" >&2
    exit 2
    ;;
esac
shift

case "${SANITIZE_COMPILER:-clang}" in
  clang)
    bash scripts/setup.sh clang  # clang-14 and its sanitizer runtimes
    CC_PATH=$(command -v clang-14)
    CXX_PATH=$(command -v clang++-14)
    ;;
  gcc)
    bash scripts/setup.sh
    CC_PATH=$(command -v gcc)
    CXX_PATH=$(command -v g++)
    ;;
  *)
    echo "sanitize.sh: SANITIZE_COMPILER is '${SANITIZE_COMPILER}' (expected: clang or gcc)" >&2
    exit 2
    ;;
esac

SUPP="$ROOT/tests/sanitizers"
# Runtime options, exported for the build too (gtest_discover_tests runs each test binary once).
#  exitcode=66: a report ends the process with 66, which no test expects (they check 0, 1, 2, 3, 4).
#  halt_on_error=1: stop at the first report, so nothing after it can mask it.
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=66:report_error_type=1"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:exitcode=66:abort_on_error=0:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:print_summary=1"
export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp:print_suppressions=0:exitcode=66"
export TSAN_OPTIONS="suppressions=$SUPP/tsan.supp:print_suppressions=0:halt_on_error=1:exitcode=66:second_deadlock_stack=1:history_size=4"

# TSan maps its shadow at fixed addresses; kernels with more ASLR entropy than gcc 12's and
# clang 14's TSan know (vm.mmap_rnd_bits > 28, e.g. Ubuntu 24.04's 32) make every instrumented
# program die with "FATAL: ThreadSanitizer: unexpected memory mapping". Probe once; if it happens, run this whole
# script (build included: test discovery runs the binaries) without ASLR (`setarch -R`, inherited
# by every child process).
if [ "$kind" = tsan ] && [ -z "${ARIADNE_SANITIZE_NO_ASLR:-}" ]; then
  probe=$(mktemp -d)
  printf 'int main(){return 0;}\n' >"$probe/p.c"
  "$CC_PATH" -fsanitize=thread "$probe/p.c" -o "$probe/p"
  if ! "$probe/p" >"$probe/out" 2>&1; then
    if grep -q "unexpected memory mapping" "$probe/out" && command -v setarch >/dev/null; then
      rm -rf "$probe"
      echo "sanitize.sh: TSan cannot map its shadow with ASLR on (vm.mmap_rnd_bits=$(sysctl -n vm.mmap_rnd_bits 2>/dev/null || echo ?)); running without ASLR (setarch -R)"
      ARIADNE_SANITIZE_NO_ASLR=1 exec setarch "$(uname -m)" -R "$0" "$kind" "$@"
    fi
    cat "$probe/out" >&2
    rm -rf "$probe"
    echo "sanitize.sh: a TSan-built program does not run here" >&2
    exit 1
  fi
  rm -rf "$probe"
fi

BUILD=${BUILD_DIR:-build-$kind}
cached() { sed -n "s/^$1:[A-Z]*=//p" "$BUILD/CMakeCache.txt" 2>/dev/null; }
# A cache made with another compiler or other flags is dropped first: CMake would otherwise wipe
# it itself on the compiler change and silently forget the -D flags below (an unsanitized build).
if [ -f "$BUILD/CMakeCache.txt" ] &&
   { [ "$(realpath -q "$(command -v "$(cached CMAKE_CXX_COMPILER)")")" != "$(realpath "$CXX_PATH")" ] ||
     [ "$(cached CMAKE_CXX_FLAGS)" != "$FLAGS" ] ||
     [ "$(cached CMAKE_EXE_LINKER_FLAGS)" != "$LINK" ]; }; then
  echo "sanitize.sh: $BUILD was configured otherwise; reconfiguring from scratch"
  rm -rf "$BUILD/CMakeCache.txt" "$BUILD/CMakeFiles"
fi
t0=$(date +%s)
# Binaries not built (SANITIZE_LEAVE_OUT, separated by spaces): by default the guided and
# long-link runs, whose labels every run here leaves out. Their tests show as <name>_NOT_BUILT,
# excluded below.
read -ra leave_out <<<"${SANITIZE_LEAVE_OUT-test_guided test_wan}"
LEAVE_OUT=$(IFS=';'; echo "${leave_out[*]}")
# -O2 as the main build (the process tests are timing-sensitive), but -g1: line tables only, which
# is all a report's stack needs (function, file:line), and a third less compile time than -g.
OPT="-O2 -g1 -DNDEBUG"
# ARIADNE_SANITIZE (CMakeLists.txt's own switch) stays empty: the flags come from here alone.
cmake -S . -B "$BUILD" -G Ninja \
  -DCMAKE_C_COMPILER="$CC_PATH" -DCMAKE_CXX_COMPILER="$CXX_PATH" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DARIADNE_SANITIZE= -DARIADNE_BENCH=OFF \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="$OPT" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$OPT" \
  -DCMAKE_C_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS="$FLAGS" \
  -DCMAKE_EXE_LINKER_FLAGS="$LINK" -DCMAKE_SHARED_LINKER_FLAGS="$LINK" \
  -DARIADNE_LEAVE_OUT="$LEAVE_OUT" >/dev/null
if [ "$(cached CMAKE_CXX_FLAGS)" != "$FLAGS" ] || [ "$(cached CMAKE_C_FLAGS)" != "$FLAGS" ]; then
  echo "sanitize.sh: $BUILD/CMakeCache.txt does not hold the $kind flags; refusing to run an unsanitized build" >&2
  exit 1
fi
cmake --build "$BUILD" -j"$(nproc)"
# The runtime is in the binary (clang links it in) or a library it needs (gcc): either way the
# program calls the sanitizer's init. Not `nm | grep -q`: grep leaving at the first match can kill
# nm with SIGPIPE, which pipefail turns into a failed check (it failed CI's ASan step so once).
init=$([ "$kind" = asan ] && echo __asan_init || echo __tsan_init)
syms=$(nm "$BUILD/bin/ariadne-server" 2>/dev/null || true)
if ! grep -q " $init\$" <<<"$syms"; then
  echo "sanitize.sh: $BUILD/bin/ariadne-server is not built with $kind (no $init)" >&2
  exit 1
fi
t1=$(date +%s)
echo "sanitize.sh: $kind build took $((t1 - t0)) s"

# Every test's temporary files (the children's logs among them) under one fresh directory.
RUN_TMP="$ROOT/$BUILD/sanitize-tmp"
rm -rf "$RUN_TMP"
mkdir -p "$RUN_TMP"
export TMPDIR="$RUN_TMP"

cd "$BUILD"
rc=0
if [ $# -gt 0 ]; then
  exclude=(-LE "soak|fuzz-long|bench|guided|netns|wan")
  for a in "$@"; do
    case "$a" in -L* | --label*) exclude=() ;; esac
  done
  ctest --output-on-failure --output-log "$RUN_TMP/ctest.log" -j"$(nproc)" "${exclude[@]}" -E '_NOT_BUILT$' "$@" || rc=$?
else
  # The seeded zero-collision trials and the near-wall probes are behaviour, seconds long and
  # ten times that under a sanitizer; the code they run is the code the other unit tests run.
  ctest --output-on-failure --output-log "$RUN_TMP/ctest-unit.log" -j"$(nproc)" \
    -LE "soak|fuzz-long|bench|guided|system|faults|view|netns|wan" \
    -E "${SANITIZE_SKIP:-ProbeNearTheWallsNeverFeelsAPushIntoThem|GuidedMethodsNeverCollide}|_NOT_BUILT\$" || rc=$?
  # A process test that fails on timing gets one more try (SANITIZE_PROCESS_TRIES); a sanitizer
  # report cannot hide behind a retry: every attempt's output (the log below) and every child's
  # log stay under $RUN_TMP, which the safety net scans.
  # The flood test asserts the server's RSS, which a sanitizer's own allocator (ASan's quarantine)
  # decides; the paths it takes are the forged-datagram tests'.
  ctest --output-on-failure --output-log "$RUN_TMP/ctest-process.log" -j"${SANITIZE_PROCESS_JOBS:-1}" \
    --repeat until-pass:"${SANITIZE_PROCESS_TRIES:-2}" -L "${SANITIZE_PROCESS_LABELS:-system|faults|view}" \
    -LE "soak|fuzz-long|bench" -E "${SANITIZE_PROCESS_SKIP:-FloodFromManySources}|_NOT_BUILT\$" || rc=$?
  retried=$(grep -E '\*\*\*(Failed|Timeout|Exception)' "$RUN_TMP/ctest-process.log" | sed -E 's/.*Test +#[0-9]+: ([^ ]+).*/\1/' | sort -u || true)
  [ -z "$retried" ] || printf 'sanitize.sh: failed at least once (retried): %s\n' $retried
fi
t2=$(date +%s)
echo "sanitize.sh: $kind tests took $((t2 - t1)) s"

# The safety net: a report in any child's log fails the run even if its test passed.
pattern='ERROR: AddressSanitizer|ERROR: LeakSanitizer|WARNING: ThreadSanitizer|ThreadSanitizer: reported|runtime error:|SUMMARY: UndefinedBehaviorSanitizer'
mapfile -t reports < <(grep -rlE "$pattern" "$RUN_TMP" 2>/dev/null || true)
if [ ${#reports[@]} -gt 0 ]; then
  for f in "${reports[@]}"; do
    echo "=== sanitizer report in $f"
    cat "$f"
  done
  echo "sanitize.sh: $kind: ${#reports[@]} child log(s) hold a sanitizer report" >&2
  [ $rc -ne 0 ] || rc=1
fi
[ $rc -eq 0 ] && echo "sanitize.sh: $kind clean"
exit $rc
