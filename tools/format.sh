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
  # One clang-format per core, each over a share of the files; --dry-run -Werror names the
  # files (and lines) that differ and fails.
  if ! printf '%s\0' "${files[@]}" |
    xargs -0 -n 16 -P "$(nproc 2>/dev/null || echo 2)" "$clang_format" --style=file --dry-run -Werror \
      2>/tmp/gwrl-format-check.$$; then
    grep -o '^[^:]*:' /tmp/gwrl-format-check.$$ | sort -u | sed 's/:$//; s/^/  /' >&2
    rm -f /tmp/gwrl-format-check.$$
    echo 'format.sh: the files above are not formatted with .clang-format (run tools/format.sh)' >&2
    exit 1
  fi
  rm -f /tmp/gwrl-format-check.$$
  echo "format.sh: ${#files[@]} files formatted"
else
  "$clang_format" --style=file -i "${files[@]}"
fi
