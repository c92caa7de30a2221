#!/usr/bin/env bash
# Renders the same environment states with two gwrl binaries and compares the PNG files and
# states.json byte for byte: the check that a change to a renderer or to the Factory scene
# (assets/factory/scene.json) leaves the images as they were, or shows which ones moved.
#   tools/compare_renders.sh OLD_GWRL NEW_GWRL [ENV] [COUNT] [SEED]
# ENV defaults to factory, COUNT to 64, SEED to 1. Exit status 0 when every file is equal.
set -euo pipefail

if [ $# -lt 2 ]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
old="$1" new="$2" env="${3:-factory}" count="${4:-64}" seed="${5:-1}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
"$old" render --env "$env" --seed "$seed" --count "$count" --out "$dir/old" >/dev/null
"$new" render --env "$env" --seed "$seed" --count "$count" --out "$dir/new" >/dev/null
differ=0
for f in "$dir"/old/*; do
  name="$(basename "$f")"
  if ! cmp -s "$f" "$dir/new/$name"; then
    echo "differs: $name"
    differ=$((differ + 1))
  fi
done
files=$(find "$dir/old" -type f | wc -l)
if [ "$differ" -eq 0 ]; then
  echo "identical: $files files ($count $env frames of seed $seed and states.json)"
else
  echo "$differ of $files files differ"
  exit 1
fi
