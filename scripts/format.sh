#!/usr/bin/env bash
# Applies .clang-format in place to the tracked C++ sources (or to the given files and folders);
# scripts/check_style.sh format checks the same set.
exec "$(dirname "$0")/check_style.sh" fix "$@"
