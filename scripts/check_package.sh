#!/usr/bin/env bash
# The installed package as another project sees it (docs/library.md), from the build that
# scripts/test.sh made: install to a fresh prefix; build examples/ there with find_package(ariadne)
# alone and run each on a 2-D and a 3-D scene (exit 0: each reached the goal), the 1 kHz loop
# once in real time; build one example with pkg-config instead; compile every installed public
# header on its own (each includes what it uses); make the Debian package with CPack and check
# that it holds the tools. About 3 minutes on 2 cores. BUILD_DIR (default build) is the build.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
work=$(mktemp -d "${TMPDIR:-/tmp}/ariadne-package.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
scenes=$PWD/configs/scenes

echo "check_package: installing $build into $prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"

echo "check_package: examples/ against the installed package"
cmake -S examples -B "$work/examples" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  >"$work/examples-configure.log"
cmake --build "$work/examples" -j 2 >"$work/examples-build.log" || { cat "$work/examples-build.log"; exit 1; }
for example in embed_planner guidance_loop custom_device; do
  for scene in maze2d hole3d; do
    "$work/examples/$example" "$scenes/$scene.xml" | tail -n 1
  done
done
"$work/examples/guidance_loop" "$scenes/maze2d.xml" --real-time

echo "check_package: embed_planner through pkg-config"
# shellcheck disable=SC2046  # pkg-config's words are meant to split
g++ -std=c++20 -O1 examples/embed_planner.cpp -o "$work/embed_planner_pc" \
  $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs ariadne)
"$work/embed_planner_pc" "$scenes/corridor2d.xml" | head -n 1

echo "check_package: every installed header compiles on its own"
find "$prefix/include/ariadne" -name '*.h' | sort >"$work/headers"
# One compiler per core: each header its own translation unit, its errors in its own file.
mkdir -p "$work/alone"
export prefix work
[ -s "$work/headers" ] || { echo "check_package: no headers installed under $prefix/include/ariadne"; exit 1; }
xargs -d '\n' -P "$(nproc)" -I{} bash -c '
  h=$1; n=$work/alone/$(echo "${h#"$prefix"/include/}" | tr / _)
  printf "#include \"%s\"\n" "$h" >"$n.cpp"
  g++ -std=c++20 -fsyntax-only -I"$prefix/include" -I/usr/include/eigen3 "$n.cpp" 2>"$n.err" || echo "$h" >"$n.bad"
' _ {} <"$work/headers"
bad=0
for f in "$work"/alone/*.bad; do
  [ -e "$f" ] || continue
  h=$(cat "$f")
  echo "check_package: ${h#"$prefix"/include/} does not compile alone:"
  head -n 5 "${f%.bad}.err"
  bad=1
done
[ "$bad" = 0 ] || exit 1
echo "check_package: $(wc -l <"$work/headers") headers"

echo "check_package: the Debian package"
(cd "$build" && cpack -G DEB -B "$work/deb" >"$work/cpack.log") || { cat "$work/cpack.log"; exit 1; }
deb=$(ls "$work"/deb/*.deb)
dpkg-deb -c "$deb" >"$work/deb-contents"
for tool in ariadne-plan ariadne-server ariadne-client ariadne-experiment ariadne-linktest ariadne-devicecheck ariadne-replay; do
  grep -q "/bin/$tool\$" "$work/deb-contents" || { echo "check_package: $deb lacks $tool"; exit 1; }
done
grep -q "share/ariadne/configs/scenes/maze2d.xml" "$work/deb-contents" || { echo "check_package: no configs in $deb"; exit 1; }
echo "check_package: $(basename "$deb"), $(du -h "$deb" | cut -f1), depends: $(dpkg-deb -f "$deb" Depends | cut -c1-120)"
echo "check_package: passed"
