#!/usr/bin/env bash
# The arm64 (Jetson) packages the project uses beyond the cross compiler,
# unpacked into one folder with apt-get download + dpkg -x (never installed on
# the host): yaml-cpp, to cross-build dqp-sim for the aarch64 host-in-the-loop
# run, and the userland of the aarch64 VM (busybox, bash, candump).
#
# usage: arm64-sysroot.sh OUTDIR
# Writes OUTDIR/root (the unpacked packages) and OUTDIR/.done; does nothing
# when .done is newer than this script. Adds arm64 to dpkg's architectures
# (and refreshes the package lists) when run as root and it is missing.
set -euo pipefail
out="${1:?usage: arm64-sysroot.sh OUTDIR}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
die() { printf 'arm64-sysroot: error: %s\n' "$*" >&2; exit 2; }
packages=(libyaml-cpp-dev libyaml-cpp0.7 busybox-static bash libtinfo6 can-utils)

[ -f "$out/.done" ] && [ "$out/.done" -nt "$here/arm64-sysroot.sh" ] && exit 0
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  [ "$(id -u)" -eq 0 ] || die "dpkg has no arm64 architecture: run as root, or: dpkg --add-architecture arm64 && apt-get update"
  dpkg --add-architecture arm64
  apt-get update -qq >/dev/null || die "apt-get update failed"
fi
if ! apt-cache show "bash:arm64" >/dev/null 2>&1; then
  [ "$(id -u)" -eq 0 ] || die "no arm64 package lists: run apt-get update as root"
  apt-get update -qq >/dev/null || die "apt-get update failed"
fi
rm -rf "$out"
mkdir -p "$out/deb" "$out/root"
for p in "${packages[@]}"; do
  (cd "$out/deb" && apt-get download "$p:arm64" >/dev/null 2>&1) || die "apt-get download $p:arm64 failed"
done
for d in "$out"/deb/*.deb; do dpkg -x "$d" "$out/root"; done
touch "$out/.done"
printf 'arm64-sysroot: %s ready (%s)\n' "$out" "${packages[*]}" >&2
