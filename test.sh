#!/usr/bin/env bash
# Builds gwrl with its tests (and, with clang, the libFuzzer targets in build/fuzz) and runs
# every one of them through ctest: unit tests, trainer smoke runs, the headless-Chromium test
# of the dashboard, bounded fuzzing and fault injection.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/tools/setup.sh"
gwrl_install_packages "${GWRL_BUILD_PACKAGES[@]}" chromium clang clang-format libclang-rt-14-dev \
  slurm-wlm munge
gwrl_enable_deb_src
gwrl_build -DGWRL_BUILD_TESTS=ON
# The fuzz targets are built here, not inside ctest, so the tests alone stay bounded.
"$GWRL_ROOT/tools/fuzz.sh" --build-only --build-dir "$GWRL_BUILD_DIR/fuzz" || [ $? -eq 77 ]
cd "$GWRL_BUILD_DIR"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
