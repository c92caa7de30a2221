#!/usr/bin/env bash
# Builds the Dockerfile with buildah and checks the image, without a registry: makes a local
# debian:12 base image with debootstrap when there is none, builds gwrl's image, runs its
# entry point (`gwrl serve`) and checks /api/health, runs a smoke experiment inside it, and
# prints the image's size. As root, with Debian's buildah and debootstrap; the build stage
# reaches Debian's mirror through the host's network. Takes long (a full build): not part
# of ./test.sh. Usage: tools/container_check.sh [IMAGE_TAG]   (default gwrl:latest)
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
image="${1:-gwrl:latest}"
base=debian:12
buildah=(buildah --storage-driver vfs)
work="$(mktemp -d "${TMPDIR:-/var/tmp}/gwrl-container.XXXXXX")"
container=""
server_pid=""
cleanup() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
  fi
  if [ -n "$container" ]; then "${buildah[@]}" rm "$container" >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

step() { echo "== $(date -u +%H:%M:%S) $*"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

for tool in buildah debootstrap; do
  command -v "$tool" >/dev/null || fail "needs $tool (apt-get install $tool)"
done
[ "$(id -u)" -eq 0 ] || fail "run as root (buildah's chroot isolation and debootstrap need it)"

# The base image: Debian 12 minbase from debootstrap, made an image by FROM scratch + ADD.
if "${buildah[@]}" inspect --type image "$base" >/dev/null 2>&1; then
  step "base image $base present"
else
  step "no $base image: debootstrap --variant=minbase bookworm"
  start=$SECONDS
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian >"$work/debootstrap.log" 2>&1 ||
    fail "debootstrap failed: $(tail -n 5 "$work/debootstrap.log")"
  tar -C "$work/rootfs" -cf "$work/rootfs.tar" .
  rm -rf "$work/rootfs"
  printf 'FROM scratch\nADD rootfs.tar /\n' >"$work/Dockerfile.base"
  "${buildah[@]}" build --quiet --isolation chroot -f "$work/Dockerfile.base" -t "$base" "$work" >/dev/null
  rm -f "$work/rootfs.tar"
  step "made $base in $((SECONDS - start)) s"
fi

step "buildah build $image"
start=$SECONDS
"${buildah[@]}" build --isolation chroot --network host --pull=never -t "$image" -f "$repo/Dockerfile" \
  "$repo" >"$work/build.log" 2>&1 || fail "the image build failed: $(tail -n 20 "$work/build.log")"
step "built in $((SECONDS - start)) s; its last lines:"
tail -n 3 "$work/build.log"

# The image's entry point, run as `docker run IMAGE --port 0` would (a free port: this
# machine may already serve 8080).
mapfile -t entrypoint < <("${buildah[@]}" inspect --type image \
  --format '{{range .OCIv1.Config.Entrypoint}}{{println .}}{{end}}' "$image" | sed '/^$/d')
step "entry point: ${entrypoint[*]}"
container="$("${buildah[@]}" from --pull=never "$image")"
"${buildah[@]}" run --isolation chroot --network host "$container" -- "${entrypoint[@]}" --port 0 \
  >"$work/serve.log" 2>&1 &
buildah_pid=$!
port=""
for _ in $(seq 300); do
  port="$(sed -n 's|^gwrl: serving http://[^:]*:\([0-9]*\)/.*|\1|p' "$work/serve.log")"
  [ -n "$port" ] && break
  kill -0 "$buildah_pid" 2>/dev/null || break
  sleep 0.1
done
[ -n "$port" ] || fail "the entry point did not start serving: $(cat "$work/serve.log")"
# buildah run's chroot isolation runs gwrl as its descendant: stop gwrl itself, by pid.
for _ in $(seq 50); do
  server_pid="$(ps -e -o pid=,ppid=,comm= | awk -v root="$buildah_pid" '
    { parent[$1] = $2; name[$1] = $3 }
    END { for (p in name) if (name[p] == "gwrl") { q = p; while (q in parent && q != root) q = parent[q];
                                                  if (q == root) print p } }' | head -n 1)"
  [ -n "$server_pid" ] && break
  sleep 0.1
done
[ -n "$server_pid" ] || fail "found no gwrl process under buildah run ($buildah_pid)"
head -n 1 "$work/serve.log"
exec 3<>"/dev/tcp/127.0.0.1/$port"
printf 'GET /api/health HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
reply="$(cat <&3)"
exec 3<&-
step "GET /api/health: $(echo "$reply" | head -n 1 | tr -d '\r') $(echo "$reply" | tail -n 1)"
[[ "$reply" == *'"ok":true'* ]] || fail "/api/health answered: $reply"
kill "$server_pid"
wait "$buildah_pid" || true
server_pid=""

step "smoke run in the image"
start=$SECONDS
"${buildah[@]}" run --isolation chroot "$container" -- /gwrl run --preset smoke --data /data --quiet \
  >"$work/smoke.log" 2>&1 || fail "the smoke run failed: $(tail -n 20 "$work/smoke.log")"
tail -n 2 "$work/smoke.log"
step "smoke run done in $((SECONDS - start)) s"

step "image $image:"
"${buildah[@]}" images --format '{{.Name}}:{{.Tag}} {{.ID}} {{.Size}}' "$image"
"${buildah[@]}" run --isolation chroot "$container" -- /gwrl --version
echo "PASS"
