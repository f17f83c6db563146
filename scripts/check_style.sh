#!/usr/bin/env bash
# Style checks of the C++ sources (.clang-format, .clang-tidy; clang-format-14 and clang-tidy-14
# from scripts/setup.sh):
#   scripts/check_style.sh          format, tidy and sizes below; exit 1 if any of them fails
#   scripts/check_style.sh format   clang-format --dry-run --Werror over the tracked sources: names each
#                                   file that would change and its first lines that would
#   scripts/check_style.sh tidy     clang-tidy over the project's own .cpp files in
#                                   $BUILD_DIR/compile_commands.json (BUILD_DIR defaults to build; the
#                                   build must have run once, for the generated headers); exit 1 on
#                                   any finding, each printed as file:line:col: message [check]
#   scripts/check_style.sh sizes    no tracked source outside tests/ over 450 lines (functions over
#                                   120 lines are tidy's readability-function-size)
#   scripts/check_style.sh fix      clang-format -i over the tracked sources (scripts/format.sh)
# format, fix and tidy take optional paths (files or folders) to look at instead of the whole tree.
# The tracked sources: *.h *.hpp *.cpp *.cc known to git, without generated code (*.pb.*, the
# C/header idlc writes for each tracked *.idl, build*/) and without tests/fuzz/corpus/.
# CLANG_FORMAT, CLANG_TIDY pick other binaries; TIDY_JOBS (default: nproc) runs that many at once.
set -euo pipefail
CALLER_DIR=$PWD
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
MAX_FILE_LINES=450

pick() {  # the first of the named programs that exists
  local p
  for p in "$@"; do command -v "$p" >/dev/null 2>&1 && { echo "$p"; return; }; done
  echo "check_style.sh: none of $* is installed (scripts/setup.sh installs them)" >&2
  exit 2
}

# Tracked C++ sources, NUL-separated, optionally under the given paths.
sources() {
  local generated=() idl f
  while IFS= read -r -d '' idl; do  # idlc writes <stem>.c and <stem>.h for each <stem>.idl
    idl=$(basename "${idl%.idl}")
    generated+=("$idl.h" "$idl.c")
  done < <(git ls-files -z -- '*.idl')
  git ls-files -z -- "${@:-.}" | while IFS= read -r -d '' f; do
    case "$f" in *.h | *.hpp | *.cpp | *.cc) ;; *) continue ;; esac
    case "$f" in *.pb.* | build*/* | */build*/* | tests/fuzz/corpus/*) continue ;; esac
    case " ${generated[*]} " in *" ${f##*/} "*) continue ;; esac
    [ -f "$f" ] && printf '%s\0' "$f"
  done
}

check_version() {  # other clang-format versions format differently
  local v
  v=$("$1" --version | sed -n 's/.*version \([0-9]*\).*/\1/p' | head -1)
  [ "$v" = 14 ] || echo "check_style.sh: note: $1 is version ${v:-?}, the style is set for 14" >&2
}

run_format() {
  local cf; cf=${CLANG_FORMAT:-$(pick clang-format-14 clang-format)}
  check_version "$cf"
  local out; out=$(mktemp); trap 'rm -f "$out"' RETURN
  local n; n=$(sources "$@" | tr -cd '\0' | wc -c)
  # One run over every file; each place that would change is reported as file:line:col: error: ...
  sources "$@" | xargs -0 -r "$cf" --dry-run --Werror >"$out" 2>&1 || true
  if ! grep -qE '(error|warning): ' "$out"; then
    echo "format: OK ($n files)"
    return 0
  fi
  grep -o '^[^ :]*:[0-9]*:[0-9]*: error: code should be clang-formatted' "$out" | cut -d: -f1,2 | awk '!seen[$0]++' |
    awk -F: '{ if (!($1 in n)) order[++k] = $1; if (n[$1]++ < 8) lines[$1] = lines[$1] (n[$1] > 1 ? "," : "") $2 }
      END { for (i = 1; i <= k; ++i) { f = order[i]; first = lines[f]; sub(/,.*/, "", first)
              printf "%s:%s: not clang-formatted (%d place(s), lines %s%s)\n", f, first, n[f], lines[f], (n[f] > 8 ? ",..." : "") }
            printf "format: %d of '"$n"' files differ from .clang-format; scripts/format.sh fixes them\n", k }'
  # anything else clang-format said (a bad .clang-format, an unreadable file)
  grep -E '(error|warning): ' "$out" | grep -v 'clang-format-violations' >&2 || true
  return 1
}

run_fix() {
  local cf; cf=${CLANG_FORMAT:-$(pick clang-format-14 clang-format)}
  check_version "$cf"
  sources "$@" | xargs -0 -r "$cf" -i
  echo "fix: formatted $(sources "$@" | tr -cd '\0' | wc -c) files"
}

run_tidy() {
  local ct; ct=${CLANG_TIDY:-$(pick clang-tidy-14 clang-tidy)}
  local db=$BUILD_DIR/compile_commands.json
  [ -f "$db" ] || { echo "tidy: no $db; configure and build first (scripts/build.sh, or BUILD_DIR=...)" >&2; return 2; }
  # The project's own translation units: in the database and tracked (the generated ariadne.pb.cc,
  # idlc's ariadne_dds.c and the view's assets.cpp live in the build directory and are not).
  local files=()
  mapfile -d '' -t files < <(python3 - "$db" "$PWD" 3< <(sources "$@") <<'EOF'
import json, os, sys
db, root = sys.argv[1], sys.argv[2]
tracked = {os.path.join(root, f) for f in open(3, 'rb').read().decode().split('\0') if f}
seen = set()
for e in json.load(open(db)):
    f = os.path.normpath(os.path.join(e['directory'], e['file']))
    if f in tracked and f.endswith(('.cpp', '.cc')) and f not in seen:
        seen.add(f)
        sys.stdout.write(os.path.relpath(f, root) + '\0')
EOF
  )
  [ ${#files[@]} -gt 0 ] || { echo "tidy: no project .cpp file in $db"; return 0; }
  local jobs=${TIDY_JOBS:-$(nproc)}
  local logs; logs=$(mktemp -d); trap 'rm -rf "$logs"' RETURN
  echo "tidy: ${#files[@]} files from $db, $jobs at a time ($("$ct" --version | sed -n 's/.*version /clang-tidy /p' | head -1))"
  local start=$SECONDS
  # One log per file, so that parallel runs do not interleave.
  printf '%s\0' "${files[@]}" | xargs -0 -r -P"$jobs" -I{} sh -c \
    'log="$2/$(printf %s "$3" | tr / _).log"; "$1" -p "$0" --quiet "$3" >"$log" 2>&1 || { rc=$?
       grep -qE "(warning|error): " "$log" ||
         echo "$3:1:1: error: clang-tidy exited with status $rc and printed no finding (a crash?) [clang-tidy]" >>"$log"; }' \
    "$BUILD_DIR" "$ct" "$logs" {}
  # Findings: file:line:col: warning|error: ... [check] (a header's appear once however many files
  # include it); also the rare finding without a location, and compile errors.
  # readability-function-size's notes (how many lines, the threshold) are joined to its finding.
  local found; found=$(cat "$logs"/*.log | awk '
      /^([^ :]+:[0-9]+:[0-9]+: )?(warning|error): / { if (cur != "") print cur; cur = $0; next }
      / note: .*threshold/ && cur ~ /readability-function-size/ { sub(/^.* note: /, ""); cur = cur " -- " $0 }
      END { if (cur != "") print cur }' | sed "s|^$PWD/||" | sort -t: -k1,1 -k2,2n -k3,3n | uniq)
  local secs=$((SECONDS - start))
  if [ -z "$found" ]; then
    echo "tidy: OK (${secs} s)"
    return 0
  fi
  echo "$found"
  echo "$found" | sed -n 's/.*\[\([^],]*\)[],].*/\1/p' | sort | uniq -c | sort -rn | sed 's/^/tidy:   /'
  echo "tidy: $(echo "$found" | wc -l) findings in ${secs} s"
  return 1
}

run_sizes() {
  local bad=0 f n
  while IFS= read -r -d '' f; do
    case "$f" in tests/*) continue ;; esac
    n=$(wc -l <"$f")
    if [ "$n" -gt "$MAX_FILE_LINES" ]; then
      echo "$f:$((MAX_FILE_LINES + 1)): file has $n lines, over the limit of $MAX_FILE_LINES; split it"
      bad=1
    fi
  done < <(sources)
  [ $bad -eq 0 ] && echo "sizes: OK (no source outside tests/ over $MAX_FILE_LINES lines)"
  return $bad
}

mode=${1:-all}
[ $# -gt 0 ] && shift
paths=()  # relative to where the script was called from
for p in "$@"; do case "$p" in /*) paths+=("$p") ;; *) paths+=("$CALLER_DIR/$p") ;; esac; done
set -- "${paths[@]}"
case "$mode" in
  format) run_format "$@" ;;
  fix) run_fix "$@" ;;
  tidy) run_tidy "$@" ;;
  sizes) run_sizes ;;
  all)
    rc=0
    run_format || rc=1
    run_sizes || rc=1
    run_tidy || rc=1
    exit $rc
    ;;
  *) echo "usage: check_style.sh [format|tidy|sizes|fix] [paths...]" >&2; exit 2 ;;
esac
