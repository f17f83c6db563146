#!/usr/bin/env bash
# Installs the Debian 12 packages Ariadne builds and tests with. Idempotent; silent when all is there.
# Run as root (or with sudo available). See docs/operations.md for why each package is used.
# `setup.sh fuzz` (or `setup.sh clang`) also installs clang-14 and its libFuzzer/sanitizer runtimes
# (scripts/fuzz.sh, scripts/sanitize.sh).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config ninja-build
  libeigen3-dev            # fixed-size linear algebra on the hot path
  libfcl-dev libccd-dev    # collision and distance queries (FCL 0.7)
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev  # PRM / RRTConnect peers
  libcoin-dev liburdfdom-dev libassimp-dev  # Kautham's problem files: Open Inventor, URDF, other meshes
  libtinyxml2-dev          # scene XML with line numbers for errors
  libcli11-dev             # command lines
  nlohmann-json3-dev       # JSON reports
  libspdlog-dev libfmt-dev # logging
  libgtest-dev libgmock-dev  # tests
  libprotobuf-dev protobuf-compiler  # the wire schema (proto/ariadne.proto)
  libboost-dev             # Boost.Asio: the UDP transport
  libyaml-cpp-dev          # runtime configuration files
  cyclonedds-dev cyclonedds-tools  # the DDS transport; idlc generates its type, ddsperf is its benchmark peer
  openssl                  # `(umask 077; openssl rand -hex 32 > key)` makes a session key (scripts/demo.sh)
  libssl-dev               # HMAC-SHA256 and random nonces (OpenSSL), never hand-rolled crypto
  rt-tests                 # cyclictest: the OS's timing floor beside the 1 kHz loop (scripts/bench_loop.sh)
  python3                  # small result parsers in scripts/
  python3-matplotlib       # scripts/plots.py: the plots in docs/results.md
  iproute2                 # ip netns, veth and tc: the two-network-stack test (scripts/netns_test.sh)
  libjs-three              # three.js for the 3-D live view, built into the binaries (docs/view.md)
  chromium                 # headless browser: the view tests open the pages and take screenshots
  clang-format-14 clang-tidy-14  # style: scripts/check_style.sh (run-clang-tidy-14 comes with clang-tidy-14)
  file dpkg-dev            # cpack -G DEB: CPack tells executables by `file`, dpkg-shlibdeps finds their Depends
  doxygen                  # `ninja -C build docs`: the public headers' reference (docs/library.md)
)
case "${1:-}" in
  "") ;;
  fuzz | clang) PACKAGES+=(clang-14 libclang-rt-14-dev) ;;  # libFuzzer; ASan, UBSan, TSan for tests/fuzz and the sanitizer builds
  *) echo "setup.sh: unknown extra '$1' (expected: fuzz or clang)" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup.sh: need root to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# A fresh machine has no package lists; an old list may lack the candidates.
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/ariadne-apt.log 2>&1; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/ariadne-apt.log 2>&1 \
    || { echo "setup.sh: apt-get install failed, see /tmp/ariadne-apt.log" >&2; tail -20 /tmp/ariadne-apt.log >&2; exit 1; }
fi
