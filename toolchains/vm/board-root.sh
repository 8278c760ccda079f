#!/usr/bin/env bash
# The root file system of an emulated Jetson: Debian 12's arm64 systemd,
# sudo, useradd, iproute2, can-utils, procps and the base tools, unpacked
# with apt-get download + dpkg -x (never installed on the host), with the
# files their maintainer scripts would have written (users, PAM). The
# aarch64 VM boots it as PID 1 on a writable overlay (init.sh, dqp.systemd=):
# the board of the deployment test (tests/deploy).
#
# usage: board-root.sh OUTDIR
# Writes OUTDIR/root and OUTDIR/.done; does nothing when .done is newer than
# this script.
set -euo pipefail
out="${1:?usage: board-root.sh OUTDIR}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
die() { printf 'board-root: error: %s\n' "$*" >&2; exit 2; }
[ -f "$out/.done" ] && [ "$out/.done" -nt "$here/board-root.sh" ] && exit 0

# What the documented steps use on the board, and what that needs.
wanted=(base-files base-passwd bash dash coreutils debianutils util-linux mount tar gzip sed grep findutils
        procps iproute2 can-utils sudo passwd login libcap2-bin systemd libpam-modules libpam-runtime)
# Pulled in by the maintainer scripts' tools, not by what runs.
unwanted='^(perl|perl-base|perl-modules-.*|libperl.*|usrmerge|usr-is-merged|dpkg|debconf|cdebconf|debconf-2.0|install-info|libdebian-installer4|libnewt0.52|libslang2|libtextwrap1|libfile-find-rule-perl|libnumber-compare-perl|libtext-glob-perl|init-system-helpers|readline-common)$'
dpkg --print-foreign-architectures | grep -qx arm64 || die "dpkg has no arm64 architecture (toolchains/arm64-sysroot.sh adds it)"
mapfile -t packages < <(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
    --no-replaces --no-enhances "${wanted[@]/%/:arm64}" 2>/dev/null |
  sed -n 's/^\([a-z0-9][a-z0-9.+-]*\):arm64$/\1/p' | sort -u | grep -Ev "$unwanted")
[ "${#packages[@]}" -gt 20 ] || die "apt-cache found too few arm64 packages (${#packages[@]}): run apt-get update"
rm -rf "$out"
mkdir -p "$out/deb" "$out/root"
(cd "$out/deb" && apt-get download "${packages[@]/%/:arm64}" >/dev/null 2>&1) || die "apt-get download of the arm64 board packages failed"
for d in "$out"/deb/*.deb; do dpkg -x "$d" "$out/root"; done
r="$out/root"

# What the maintainer scripts would have done.
cp "$r/usr/share/base-passwd/passwd.master" "$r/etc/passwd"
cp "$r/usr/share/base-passwd/group.master" "$r/etc/group"
sed 's/:.*/:*:19000:0:99999:7:::/' "$r/etc/passwd" > "$r/etc/shadow"
sed 's/^\([^:]*\):.*/\1:*::/' "$r/etc/group" > "$r/etc/gshadow"
chmod 640 "$r/etc/shadow" "$r/etc/gshadow"
printf 'passwd: files\ngroup: files\nshadow: files\nhosts: files\n' > "$r/etc/nsswitch.conf"
echo jetson > "$r/etc/hostname"
printf '127.0.0.1\tlocalhost\n127.0.1.1\tjetson\n' > "$r/etc/hosts"
: > "$r/etc/machine-id"
ln -sf dash "$r/bin/sh"
ln -sf /proc/self/mounts "$r/etc/mtab"
# pam-auth-update's result for pam_unix alone.
printf 'auth\t[success=1 default=ignore]\tpam_unix.so nullok\nauth\trequisite\tpam_deny.so\nauth\trequired\tpam_permit.so\n' > "$r/etc/pam.d/common-auth"
printf 'account\t[success=1 new_authtok_reqd=done default=ignore]\tpam_unix.so\naccount\trequisite\tpam_deny.so\naccount\trequired\tpam_permit.so\n' > "$r/etc/pam.d/common-account"
printf 'password\t[success=1 default=ignore]\tpam_unix.so obscure yescrypt\npassword\trequisite\tpam_deny.so\npassword\trequired\tpam_permit.so\n' > "$r/etc/pam.d/common-password"
for s in common-session common-session-noninteractive; do
  printf 'session\t[default=1]\tpam_permit.so\nsession\trequisite\tpam_deny.so\nsession\trequired\tpam_permit.so\nsession\trequired\tpam_unix.so\n' > "$r/etc/pam.d/$s"
done
mkdir -p "$r/run" "$r/tmp" "$r/proc" "$r/sys" "$r/dev" "$r/var/log/journal" "$r/root"
chmod 1777 "$r/tmp"
touch "$out/.done"
printf 'board-root: %s ready (%d arm64 packages, %s)\n' "$r" "${#packages[@]}" "$(du -sh "$r" | cut -f1)" >&2
