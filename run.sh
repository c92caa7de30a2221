#!/usr/bin/env bash
# Builds gwrl and serves the dashboard on http://localhost:8080 (extra flags go to
# `gwrl serve`, e.g. ./run.sh --port 9000 --data ~/gwrl-data).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/tools/setup.sh"
gwrl_install_packages "${GWRL_BUILD_PACKAGES[@]}"
gwrl_enable_deb_src
gwrl_build -DGWRL_BUILD_TESTS=OFF
exec "$GWRL_BUILD_DIR/bin/gwrl" serve "$@"
