#!/usr/bin/env bash
# check_format.sh [--fix]: fails (exit 1, naming each file) when a tracked C++ source differs from
# what clang-format makes of it under the tree's .clang-format; --fix rewrites them instead.
set -euo pipefail
cd "$(dirname "$0")/../.."
format=$(command -v clang-format-14 || command -v clang-format || true)
[ -n "$format" ] || { echo "check_format: clang-format is missing (deploy/install-deps.sh installs it)" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find engine orchestrator tests -name '*.[ch]pp')
if [ "${1:-}" = "--fix" ]; then
  "$format" -i --style=file "${files[@]}"
  exit 0
fi
status=0
for f in "${files[@]}"; do
  if ! "$format" --style=file "$f" | cmp -s "$f" -; then
    echo "not formatted: $f (tests/format/check_format.sh --fix)"
    status=1
  fi
done
exit $status
