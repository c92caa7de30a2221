#!/usr/bin/env bash
# Shared set-up for ./run.sh and ./test.sh: installs missing Debian packages and enables
# Debian's source packages when run as root, then configures and builds gwrl with CMake
# into build/ (CMake fetches cpp-httplib's source package there: cmake/GwrlHttplib.cmake).
# Idempotent.
set -euo pipefail

GWRL_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GWRL_BUILD_DIR="${GWRL_BUILD_DIR:-$GWRL_ROOT/build}"
# dpkg-dev: dpkg-source, which verifies and unpacks cpp-httplib's source package.
# libcpp-httplib-dev: the shared-library fallback when that source package cannot be had.
GWRL_BUILD_PACKAGES=(cmake g++ make pkg-config dpkg-dev libeigen3-dev libcpp-httplib-dev
                     nlohmann-json3-dev libstb-dev libsqlite3-dev libgtest-dev)
GWRL_DEB_SRC_LIST=/etc/apt/sources.list.d/gwrl-deb-src.sources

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

# gwrl_deb_src_entries: deb822 deb-src stanzas for the repositories of this Debian release
# (its suite and suite-updates/-security) that carry cpp-httplib, with their mirrors.
gwrl_deb_src_entries() {
  local codename keyring=/usr/share/keyrings/debian-archive-keyring.gpg
  codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
  [ -n "$codename" ] || return 0
  apt-cache policy libcpp-httplib-dev 2>/dev/null |
    awk -v c="$codename" '$2 ~ /^[a-z+]+:\/\// { split($3, sc, "/");
      if (sc[1] == c || index(sc[1], c "-") == 1) print $2, sc[1], sc[2] }' | sort -u |
    while read -r uri suite component; do
      printf 'Types: deb-src\nURIs: %s\nSuites: %s\nComponents: %s\n' "$uri" "$suite" "$component"
      if [ -f "$keyring" ]; then echo "Signed-By: $keyring"; fi
      echo
    done
}

# gwrl_enable_deb_src: makes `apt-get source cpp-httplib` work, for CMake's static build,
# by adding deb-src entries and updating the package lists (root only; nothing to do when
# the source package is already known). A failure here only costs the static link.
gwrl_enable_deb_src() {
  [[ "$(apt-cache showsrc cpp-httplib 2>/dev/null)" == *"Package: cpp-httplib"* ]] && return 0
  [ "$(id -u)" -eq 0 ] || return 0  # CMake then says in one line that it links the shared library
  local entries
  entries="$(gwrl_deb_src_entries)"
  if [ -z "$entries" ]; then  # no package lists yet (an image that removed them)
    apt-get update -qq || true
    entries="$(gwrl_deb_src_entries)"
    [ -n "$entries" ] || return 0
  fi
  echo "gwrl: enabling Debian source packages in $GWRL_DEB_SRC_LIST" >&2
  printf '# Written by gwrl'"'"'s tools/setup.sh: Debian source packages, for cpp-httplib.\n%s\n' \
    "$entries" >"$GWRL_DEB_SRC_LIST"
  apt-get update -qq || echo "gwrl: apt-get update failed; cpp-httplib's source package may be unavailable" >&2
}

gwrl_build() {
  local jobs
  jobs="$(nproc 2>/dev/null || echo 2)"
  cmake -S "$GWRL_ROOT" -B "$GWRL_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$GWRL_BUILD_DIR" -j "$jobs"
}
