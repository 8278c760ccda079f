#!/bin/sh
# install.sh: puts this bundle onto the board (run as root from the unpacked
# folder): the programs under @DQP_PREFIX@, the systemd units, /etc/dqp/node.env
# (an existing one is kept), the bus key, the system user dqp; then enables
# the units where systemd runs. docs/deploy.md (README.md here) has the steps.
#
# usage: sudo ./install.sh [--key FILE] [--root DIR]
#   --key FILE  the bus key (64 hex digits, the vehicle's copy's twin):
#               installed as /etc/dqp/bus.key, mode 600, owned by dqp
#   --root DIR  install under DIR instead of / (an image being prepared):
#               the units enabled there (systemctl --root), no user created
set -eu
die() { printf 'install.sh: %s\n' "$*" >&2; exit 2; }
say() { printf 'install.sh: %s\n' "$*"; }
here="$(cd "$(dirname "$0")" && pwd)"
root="" key=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,12p' "$0" | cut -c3-; exit 0 ;;
    --key) [ $# -ge 2 ] || die "--key needs a file"; key="$2"; shift 2 ;;
    --root) [ $# -ge 2 ] || die "--root needs a folder"; root="${2%/}"; shift 2 ;;
    *) die "unknown argument '$1' (usage: install.sh [--key FILE] [--root DIR])" ;;
  esac
done
[ -z "$root" ] || [ -d "$root" ] || die "--root $root: no such folder"
[ -z "$key" ] || [ -f "$key" ] || die "--key $key: no such file"
if [ -n "$key" ]; then
  tr -d ' \n' < "$key" | grep -qE '^[0-9a-fA-F]{64}$' || die "--key $key: not 64 hex digits (make one with: dqp-can keygen FILE)"
fi
[ -n "$root" ] || [ "$(id -u)" -eq 0 ] || die "run as root (sudo ./install.sh), or give --root DIR"
[ -x "$here/bin/dqp-node" ] || die "$here/bin/dqp-node missing: run install.sh from the unpacked bundle"

prefix="$root@DQP_PREFIX@"
mkdir -p "$prefix/bin" "$prefix/sbin" "$prefix/share/dqp" "$root/etc/dqp" "$root/etc/systemd/system"
# Each program beside its old copy, then renamed over it: a running node
# keeps its old file (overwriting it in place fails: "Text file busy").
put_program() {
  { cp "$1" "$2.new" && chmod 755 "$2.new" && mv -f "$2.new" "$2"; } || die "cannot install $2"
}
put_program "$here/bin/dqp-node" "$prefix/bin/dqp-node"
put_program "$here/sbin/dqp-can-up" "$prefix/sbin/dqp-can-up"
cp "$here"/share/dqp/* "$prefix/share/dqp/"
cp "$here/README.md" "$prefix/README.md"
cp "$here"/lib/systemd/system/dqp-*.service "$root/etc/systemd/system/"
say "programs in $prefix, units in $root/etc/systemd/system"
if [ -f "$root/etc/dqp/node.env" ]; then
  cp "$here/share/dqp/node.env" "$root/etc/dqp/node.env.new"
  say "kept your $root/etc/dqp/node.env (this bundle's is beside it: node.env.new)"
else
  cp "$here/share/dqp/node.env" "$root/etc/dqp/node.env"
  say "wrote $root/etc/dqp/node.env: set the mission area (--area) in DQP_NODE_ARGS"
fi

if [ -z "$root" ]; then
  if ! id dqp >/dev/null 2>&1; then
    useradd --system --user-group --no-create-home --home-dir /nonexistent --shell /usr/sbin/nologin dqp \
      || die "cannot create the system user dqp (useradd)"
    say "created the system user dqp"
  fi
else
  say "--root: no user created; on the board: useradd --system --user-group --no-create-home --shell /usr/sbin/nologin dqp"
fi
if [ -n "$key" ]; then
  cp "$key" "$root/etc/dqp/bus.key"
  chmod 600 "$root/etc/dqp/bus.key"
  [ -n "$root" ] || chown dqp:dqp /etc/dqp/bus.key
  say "bus key in $root/etc/dqp/bus.key (mode 600)"
elif [ ! -f "$root/etc/dqp/bus.key" ]; then
  say "no bus key yet: dqp-node will not start until /etc/dqp/bus.key exists (install.sh --key FILE)"
fi

if [ -n "$root" ] && command -v systemctl >/dev/null; then
  systemctl --root="$root" enable dqp-can.service dqp-node.service || die "systemctl --root=$root enable failed"
  say "enabled at boot in $root"
elif [ -z "$root" ] && [ -d /run/systemd/system ]; then
  systemctl daemon-reload
  systemctl enable dqp-can.service dqp-node.service
  if systemctl is-active --quiet dqp-node; then
    say "enabled at boot; the running node is the old one until: systemctl restart dqp-node"
  else
    say "enabled at boot; start now with: systemctl start dqp-node"
  fi
else
  say "systemd is not running here: on the board run systemctl daemon-reload; systemctl enable --now dqp-node"
fi
