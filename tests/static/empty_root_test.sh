#!/usr/bin/env bash
# The static gwrl in an empty root: a directory holding only the binary and a data
# directory (no /etc, /dev, /proc, /lib), entered with chroot (as root) or unshare's
# user namespace plus chroot. Checks --version, a smoke run, and `serve` answering
# /api/health on 127.0.0.1 and on localhost (which a static glibc cannot look up).
# Usage: empty_root_test.sh GWRL_BINARY VERSION. Exit 77 (skipped) only when no chroot
# is possible here.
set -euo pipefail

binary="$1"
version="$2"
skip=77
root="$(mktemp -d "${TMPDIR:-/tmp}/gwrl-empty-root.XXXXXX")"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$root"
}
trap cleanup EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

if readelf -l "$binary" | grep -q 'Requesting program interpreter'; then
  fail "$binary is dynamically linked (see the configure output: cpp-httplib's source package?)"
fi
cp "$binary" "$root/gwrl"
mkdir "$root/data"

# "${in_root[@]}" CMD...: runs CMD inside the empty root, as root or in a user namespace;
# both exec, so the pid of a background one is gwrl's.
if [ "$(id -u)" -eq 0 ] && chroot "$root" /gwrl --version >/dev/null 2>&1; then
  in_root=(chroot "$root")
elif unshare --map-root-user chroot "$root" /gwrl --version >/dev/null 2>&1; then
  in_root=(unshare --map-root-user chroot "$root")
else
  echo "SKIP: neither chroot (root) nor unshare --map-root-user works here" >&2
  exit "$skip"
fi
echo "the root holds: $(cd "$root" && echo *), entered with: ${in_root[0]}"

echo "== --version"
out="$("${in_root[@]}" /gwrl --version)"
echo "$out"
[[ "$out" == *"$version"* ]] || fail "--version printed '$out', not $version"

echo "== run --preset smoke"
out="$("${in_root[@]}" /gwrl run --preset smoke --data /data --quiet 2>&1)" || fail "the smoke run failed: $out"
echo "$out" | sed -n 1,2p
[[ "$out" == *" 0 failed, 0 blocked"* ]] || fail "the smoke run did not finish every stage"

# health HOST: starts `gwrl serve --host HOST --port 0` in the root, reads the port it
# prints, and expects {"ok":true,...} from GET /api/health on 127.0.0.1 (bash's /dev/tcp:
# no HTTP client needed). Stops the server by its pid.
health() {
  local host="$1" log="$root/serve-$1.log" port="" reply=""
  "${in_root[@]}" /gwrl serve --host "$host" --port 0 --data /data >"$log" 2>&1 &
  server_pid=$!
  for _ in $(seq 100); do
    port="$(sed -n 's|^gwrl: serving http://[^:]*:\([0-9]*\)/.*|\1|p' "$log")"
    [ -n "$port" ] && break
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  [ -n "$port" ] || fail "serve --host $host did not start: $(cat "$log")"
  exec 3<>"/dev/tcp/127.0.0.1/$port"
  printf 'GET /api/health HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
  reply="$(cat <&3)"
  exec 3<&-
  echo "$reply" | tail -n 1
  [[ "$reply" == *'"ok":true'* ]] || fail "GET /api/health on --host $host answered: $reply"
  kill "$server_pid"
  wait "$server_pid" || true
  server_pid=""
}

echo "== serve --host 127.0.0.1"
health 127.0.0.1
echo "== serve --host localhost"
health localhost
echo "PASS"
