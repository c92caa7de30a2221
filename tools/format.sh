#!/usr/bin/env bash
# Formats gwrl's C++ sources with the checked-in .clang-format (Debian's clang-format 14):
# the files named, or every tracked .cpp/.h; with --check [FILES], lists those that differ
# from it and fails.
set -euo pipefail
clang_format="${CLANG_FORMAT:-clang-format}"
if ! command -v "$clang_format" >/dev/null 2>&1; then
  echo "format.sh: $clang_format not found (apt-get install clang-format)" >&2
  exit 77  # ctest's `format` test counts this as skipped
fi
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
if [ $# -gt 0 ]; then
  files=("$@")
else
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  mapfile -t files < <(git ls-files '*.cpp' '*.h')
fi
if [ $check -eq 1 ]; then
  bad=()
  for f in "${files[@]}"; do
    "$clang_format" --style=file "$f" | cmp -s - "$f" || bad+=("$f")
  done
  if [ ${#bad[@]} -gt 0 ]; then
    printf 'format.sh: not formatted with .clang-format (run tools/format.sh):\n' >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format.sh: ${#files[@]} files formatted"
else
  "$clang_format" --style=file -i "${files[@]}"
fi
