#!/usr/bin/env bash
# Shared set-up for ./run.sh and ./test.sh: installs missing Debian packages when run as
# root, then configures and builds gwrl with CMake into build/. Idempotent.
set -euo pipefail

GWRL_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GWRL_BUILD_DIR="${GWRL_BUILD_DIR:-$GWRL_ROOT/build}"
GWRL_BUILD_PACKAGES=(cmake g++ make pkg-config libeigen3-dev libcpp-httplib-dev nlohmann-json3-dev
                     libstb-dev libsqlite3-dev libgtest-dev)

# gwrl_install_packages PKG...: installs the ones not yet installed (root only).
gwrl_install_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "gwrl: missing Debian packages: ${missing[*]} (run as root, or: sudo apt-get install ${missing[*]})" >&2
    return 1
  fi
  echo "gwrl: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

gwrl_build() {
  local jobs
  jobs="$(nproc 2>/dev/null || echo 2)"
  cmake -S "$GWRL_ROOT" -B "$GWRL_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$GWRL_BUILD_DIR" -j "$jobs"
}
