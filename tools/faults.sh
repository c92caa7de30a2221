#!/usr/bin/env bash
# The long fault-injection run (docs/security.md, "Faults"): 50 SIGKILLs of
# `gwrl run --preset smoke` with resume, then the full-disk and corrupted-cache checks
# (the full-disk ones mount a tmpfs: run as root). ctest runs the same scripts shorter.
#
#   tools/faults.sh [build/bin/gwrl] [KILLS]
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
gwrl="$(realpath "${1:-$src/build/bin/gwrl}")"
kills="${2:-50}"
cd "$src/tests/faults"
/usr/bin/python3 kill_resume.py --gwrl "$gwrl" --kills "$kills"
/usr/bin/python3 disk_faults.py --gwrl "$gwrl"
