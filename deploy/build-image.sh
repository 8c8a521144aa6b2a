#!/usr/bin/env bash
# Builds the pto-server container image without pulling anything: a root filesystem made of the
# built pto-server and pto (stripped), every shared library they load (from ldd: the dynamic
# loader, gRPC, OMPL, OSMesa with llvmpipe's LLVM, cairo, ...), a shell and sleep for scripts,
# one font for the CLI's pictures, the shipped scenes, /etc/passwd with the user pto (10001) and a
# writable /var/lib/pto; then `podman import` of that tarball and a `podman build` on it with the
# configuration lines of deploy/Containerfile (entrypoint, user, volume, ports, healthcheck).
# Usage: deploy/build-image.sh [BUILD_DIR]   (default build/release; build/dev works too)
# Environment: PTO_IMAGE, the tag (default pto-server:dev).
set -euo pipefail

build="${1:-build/release}"
image="${PTO_IMAGE:-pto-server:dev}"
here="$(cd "$(dirname "$0")/.." && pwd)"
binaries=("$build/server/pto-server" "$build/client/pto")
for b in "${binaries[@]}"; do
  if [ ! -x "$b" ]; then
    echo "build-image: no $b; build it first: cmake --build $build --target pto-server pto -j2" >&2
    exit 2
  fi
done
command -v podman >/dev/null || { echo "build-image: podman is not installed" >&2; exit 2; }

work="$(mktemp -d)"
base=""
# The untagged imported base goes at the end: the image keeps its layer.
trap 'rm -rf "$work"; [ -z "$base" ] || podman rmi "$base" >/dev/null 2>&1 || true' EXIT
root="$work/rootfs"
mkdir -p "$root"
# The host's merged-/usr links (lib -> usr/lib, ...), so that the paths ldd prints hold inside.
for d in bin sbin lib lib64; do
  if [ -L "/$d" ]; then
    mkdir -p "$root/$(readlink "/$d")"
    ln -s "$(readlink "/$d")" "$root/$d"
  fi
done

# put FILE [PATH]: FILE's content (links followed) at PATH inside the root (default: FILE's path).
put() {
  local dest="$root${2:-$1}"
  mkdir -p "$(dirname "$dest")"
  cp -L "$1" "$dest"
}

# The shared libraries ldd names for FILE, the dynamic loader included, one path a line.
libraries() {
  local listed
  listed="$(ldd "$1")"
  if grep -q 'not found' <<<"$listed"; then
    echo "build-image: $1 needs a library this machine lacks:" >&2
    grep 'not found' <<<"$listed" >&2
    exit 2
  fi
  awk '$2 == "=>" && $3 ~ /^\// { print $3 } $1 ~ /^\// { print $1 }' <<<"$listed"
}

put "${binaries[0]}" /usr/local/bin/pto-server
put "${binaries[1]}" /usr/local/bin/pto
if command -v strip >/dev/null; then
  strip --strip-unneeded "$root/usr/local/bin/pto-server" "$root/usr/local/bin/pto"
fi
shell="$(readlink -f /bin/sh)"
put "$shell" /bin/sh
put "$(command -v sleep)" /bin/sleep
# OSMesa's llvmpipe is inside libOSMesa and libLLVM (no driver is opened at run time: checked
# with LD_DEBUG=libs on a rendered plan), so ldd's list is complete.
for f in "${binaries[@]}" "$shell" "$(command -v sleep)"; do libraries "$f"; done | sort -u |
  while read -r lib; do put "$lib"; done

# One font (the CLI writes labels in its pictures) and a fontconfig setup that only knows it.
if command -v fc-match >/dev/null; then
  font="$(fc-match -f '%{file}' sans-serif)"
  [ -f "$font" ] && put "$font" "/usr/share/fonts/$(basename "$font")"
fi
mkdir -p "$root/etc/fonts"
cat > "$root/etc/fonts/fonts.conf" <<'EOF'
<?xml version="1.0"?>
<!DOCTYPE fontconfig SYSTEM "urn:fontconfig:fonts.dtd">
<fontconfig><dir>/usr/share/fonts</dir><cachedir>/tmp/fontconfig</cachedir></fontconfig>
EOF

mkdir -p "$root/usr/share/pto/scenes"
cp "$here"/scenes/*.json "$root/usr/share/pto/scenes/"
cp -r "$here"/scenes/robots "$root/usr/share/pto/scenes/"

cat > "$root/etc/passwd" <<'EOF'
root:x:0:0:root:/root:/usr/sbin/nologin
pto:x:10001:10001:pto-server:/nonexistent:/usr/sbin/nologin
EOF
cat > "$root/etc/group" <<'EOF'
root:x:0:
pto:x:10001:
EOF
printf 'passwd: files\ngroup: files\nhosts: files dns\n' > "$root/etc/nsswitch.conf"
# Podman and Kubernetes mount their own /etc/hosts and /etc/resolv.conf over these.
printf '127.0.0.1 localhost\n::1 localhost\n' > "$root/etc/hosts"
: > "$root/etc/resolv.conf"
mkdir -p "$root/tmp" "$root/var/lib/pto" "$root/root"
chmod 1777 "$root/tmp"
chmod 0750 "$root/var/lib/pto"

# Everything belongs to root but the data directory, which belongs to pto: no need to be root.
tar -C "$root" --numeric-owner --owner=0 --group=0 --exclude=./var/lib/pto -cf "$work/rootfs.tar" .
tar -C "$root" --numeric-owner --owner=10001 --group=10001 -rf "$work/rootfs.tar" ./var/lib/pto

# `podman import` keeps the tarball's owners (a build's ADD would make them all root); a build on
# top adds the configuration lines of deploy/Containerfile, in the docker format because the OCI
# image format has no HEALTHCHECK.
old="$(podman image inspect --format '{{.Id}}' "$image" 2>/dev/null || true)"
base="$(podman import --quiet "$work/rootfs.tar")"
{
  echo "FROM $base"
  sed -n '/^# image configuration:/,$p' "$here/deploy/Containerfile"
} > "$work/Containerfile"
podman build --quiet --layers=false --format docker --pull=never --tag "$image" -f "$work/Containerfile" "$work" >/dev/null
# The previous build of this tag goes (it stays while a container uses it).
if [ -n "$old" ] && [ "$old" != "$(podman image inspect --format '{{.Id}}' "$image")" ]; then
  podman rmi "$old" >/dev/null 2>&1 || true
fi
size="$(podman image inspect --format '{{.Size}}' "$image")"
echo "build-image: $image from $build: $((size / 1000000)) MB ($(find "$root" -name '*.so*' | wc -l) shared libraries)"
