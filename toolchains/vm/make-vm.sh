#!/usr/bin/env bash
# Builds a tiny Linux VM for host-in-the-loop tests on a machine whose own
# kernel has no CAN: Debian's unsigned kernel (it ships vcan, can-raw, can-dev
# as modules) and a busybox initramfs whose /init loads them, mounts the host's
# root read-only over virtio-9p and runs one script there (see run-in-vm.sh).
# For a foreign ARCH (aarch64 on an x86_64 host) the host's programs cannot
# run in the VM: the initramfs then carries its own arm64 userland (busybox,
# bash, candump, the C/C++ runtime and yaml-cpp, from arm64-sysroot.sh and
# the cross compiler's libraries) and binds the host's folders beside it.
#
# usage: make-vm.sh ARCH OUTDIR      ARCH: x86_64 or aarch64
# Writes OUTDIR/vmlinuz and OUTDIR/initramfs.cpio.gz; does nothing when they
# are newer than this script and init.sh.
set -euo pipefail
arch="${1:?usage: make-vm.sh ARCH OUTDIR}"
out="${2:?usage: make-vm.sh ARCH OUTDIR}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
die() { printf 'make-vm: error: %s\n' "$*" >&2; exit 2; }

case "$arch" in
  x86_64) deb_arch=amd64 ;;
  aarch64) deb_arch=arm64 ;;
  *) die "unknown ARCH '$arch' (x86_64 or aarch64)" ;;
esac

if [ -f "$out/vmlinuz" ] && [ -f "$out/initramfs.cpio.gz" ] &&
   [ "$out/initramfs.cpio.gz" -nt "$here/make-vm.sh" ] && [ "$out/initramfs.cpio.gz" -nt "$here/init.sh" ]; then
  exit 0
fi
for tool in apt-get dpkg depmod cpio gzip; do
  command -v "$tool" >/dev/null || die "$tool not found (./dqp setup hil installs it)"
done
busybox="/bin/busybox"
sysroot=""
if [ "$arch" != "$(uname -m)" ]; then
  sysroot="${DQP_ARM64_SYSROOT:-$here/../../build/sysroot-arm64}"
  [ "$arch" = aarch64 ] || die "no userland for a foreign $arch VM"
  bash "$here/../arm64-sysroot.sh" "$sysroot"
  busybox="$sysroot/root/bin/busybox"
fi

work="$out/work"
rm -rf "$work"
mkdir -p "$work/deb" "$work/root"
# The newest plain kernel image of that architecture in the package lists.
find_kernel() { apt-cache search --names-only "^linux-image-[0-9.]+-[0-9]+-${deb_arch}-unsigned\$" | awk '{print $1}' | sort -V | tail -1; }
pkg="$(find_kernel)"
if [ -z "$pkg" ] && [ "$(id -u)" -eq 0 ]; then
  apt-get update -qq >/dev/null 2>&1 || true  # empty package lists on a fresh machine
  pkg="$(find_kernel)"
fi
[ -n "$pkg" ] || die "no linux-image-*-${deb_arch}-unsigned package in the apt lists (run apt-get update)"
printf 'make-vm: %s kernel from %s\n' "$arch" "$pkg" >&2
(cd "$work/deb" && apt-get download "$pkg:$deb_arch" >/dev/null 2>&1 || apt-get download "$pkg" >/dev/null) \
  || die "apt-get download $pkg failed"
dpkg -x "$work"/deb/linux-image-*.deb "$work/kernel"
kver="$(ls "$work/kernel/lib/modules")"
# The modules the VM needs, with what they depend on (from depmod's list).
depmod -b "$work/kernel" "$kver"
moddir="lib/modules/$kver"
# overlay, autofs4 and binfmt_misc: the systemd boot of init.sh (dqp.systemd=1);
# kvaser_pci: the emulated SJA1000 of run-in-vm.sh (DQP_VM_CAN_CONTROLLER).
wanted=(vcan can-raw can-dev can-isotp kvaser_pci 9p 9pnet_virtio virtio_pci virtio_mmio overlay autofs4 binfmt_misc)
mkdir -p "$work/root/$moddir"
declare -A seen=()
add_module() {
  local name="$1" line path dep
  line="$(grep -E "(^|/)${name//-/[-_]}\.ko(\.[a-z]+)?:" "$work/kernel/$moddir/modules.dep" || true)"
  [ -n "$line" ] || return 0   # built into this kernel
  path="${line%%:*}"
  [ -z "${seen[$path]:-}" ] || return 0
  seen[$path]=1
  for dep in ${line#*:}; do add_module "$(basename "${dep%%.ko*}")"; done
  mkdir -p "$work/root/$moddir/$(dirname "$path")"
  cp "$work/kernel/$moddir/$path" "$work/root/$moddir/$path"
}
for m in "${wanted[@]}"; do add_module "$m"; done
cp "$work/kernel/$moddir"/modules.{order,builtin} "$work/root/$moddir/" 2>/dev/null || true
depmod -b "$work/root" "$kver"

mkdir -p "$work/root"/{bin,dev,proc,sys,host,tmp}
cp "$busybox" "$work/root/bin/busybox"
if [ -n "$sysroot" ]; then
  # The arm64 userland: bash, candump, and the libraries the cross-built
  # dqp-node and dqp-sim load, at Debian's arm64 paths.
  lib="$work/root/lib/aarch64-linux-gnu"
  mkdir -p "$lib" "$work/root/usr/bin" "$work/root/usr/lib" "$work/root/etc"
  cp -a "$sysroot/root/bin/bash" "$work/root/bin/bash"
  cp -a "$sysroot/root/usr/bin/candump" "$work/root/usr/bin/"
  cp -a "$sysroot"/root/lib/aarch64-linux-gnu/libtinfo.so.6* "$sysroot"/root/usr/lib/aarch64-linux-gnu/libyaml-cpp.so.0.7* "$lib/"
  for l in ld-linux-aarch64.so.1 libc.so.6 libm.so.6 libgcc_s.so.1 libpthread.so.0 libdl.so.2 librt.so.1 libstdc++.so.6; do
    cp -aL "/usr/aarch64-linux-gnu/lib/$l" "$lib/$l" || die "/usr/aarch64-linux-gnu/lib/$l missing (g++-aarch64-linux-gnu installs it)"
  done
  ln -sf aarch64-linux-gnu/ld-linux-aarch64.so.1 "$work/root/lib/ld-linux-aarch64.so.1"
  ln -sf /lib/aarch64-linux-gnu "$work/root/usr/lib/aarch64-linux-gnu"
  ln -sf /bin/bash "$work/root/usr/bin/bash"
  echo "$arch" > "$work/root/etc/dqp-own-userland"
fi
cp "$here/init.sh" "$work/root/init"
chmod +x "$work/root/init" "$work/root/bin/busybox"
(cd "$work/root" && find . | cpio -o -H newc --quiet | gzip -1) > "$out/initramfs.cpio.gz.tmp"
cp "$(ls "$work"/kernel/boot/vmlinuz-* | head -1)" "$out/vmlinuz"
mv "$out/initramfs.cpio.gz.tmp" "$out/initramfs.cpio.gz"
rm -rf "$work"
printf 'make-vm: %s ready (%s, %s)\n' "$out" "$kver" "$(du -h "$out/initramfs.cpio.gz" | cut -f1)" >&2
