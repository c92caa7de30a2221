#!/usr/bin/env bash
# Builds gwrl with its tests and runs every one of them through ctest: unit tests,
# trainer smoke runs and the headless-Chromium test of the dashboard.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/tools/setup.sh"
gwrl_install_packages "${GWRL_BUILD_PACKAGES[@]}" chromium
gwrl_enable_deb_src
gwrl_build -DGWRL_BUILD_TESTS=ON
cd "$GWRL_BUILD_DIR"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
