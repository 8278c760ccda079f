#!/usr/bin/env bash
# Host-in-the-loop: runs hil-mission.sh directly when this kernel has vcan,
# otherwise inside the VM of make-vm.sh (Debian's kernel with vcan, busybox
# initramfs, the host's root shared read-only). Set DQP_HIL_VM=1 to use the
# VM even where the host has vcan.
#
# usage: hil.sh ARCH BUILD_DIR OUT_DIR [dqp-sim fly options...]
set -euo pipefail
arch="${1:?usage: hil.sh ARCH BUILD_DIR OUT_DIR [fly options]}"
# Physical paths (pwd -P): the VM mounts the host's folders by their real
# names, which a path through a symbolic link is not.
build="$(cd "${2:?}" && pwd -P)"
mkdir -p "${3:?}"
out="$(cd "$3" && pwd -P)"
shift 3
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"

# The run writes its report, picture and trace into OUT_DIR; a --report,
# --svg or --trace of the user's gets a copy of that file at the end.
die() { printf 'hil: error: %s\n' "$*" >&2; exit 2; }
copies=() fly_args=() prev=""
for arg in "$@"; do
  case "$prev" in
    --report) copies+=("fly.json=$arg"); prev=""; continue ;;
    --svg) copies+=("fly.svg=$arg"); prev=""; continue ;;
    --trace) copies+=("trace.csv=$arg"); prev=""; continue ;;
  esac
  case "$arg" in
    --report|--svg|--trace) prev="$arg"; continue ;;
    --report=*) copies+=("fly.json=${arg#*=}"); continue ;;
    --svg=*) copies+=("fly.svg=${arg#*=}"); continue ;;
    --trace=*) copies+=("trace.csv=${arg#*=}"); continue ;;
  esac
  fly_args+=("$arg")
done
[ -z "$prev" ] || die "$prev needs a file name"
for c in "${copies[@]}"; do
  dest="${c#*=}"
  [ -d "$(dirname "$dest")" ] || die "${dest}: its folder does not exist"
done
set -- "${fly_args[@]}"

host_has_vcan() {
  [ "$arch" = "$(uname -m)" ] || return 1
  [ "${DQP_HIL_VM:-0}" != 1 ] || return 1
  modprobe -q vcan 2>/dev/null || true
  /usr/bin/python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2>/dev/null || return 1
  ip link show vcan0 >/dev/null 2>&1 || ip link add dev vcan0 type vcan 2>/dev/null
}

SECONDS=0
if host_has_vcan; then
  printf 'hil: this kernel has vcan: running on the host\n' >&2
  set +e
  bash "$here/hil-mission.sh" "$build" "$out" "$@"
  rc=$?
  set -e
else
  vm="$build/vm/$arch"
  bash "$here/make-vm.sh" "$arch" "$vm"
  printf 'hil: no CAN in this kernel: booting the %s VM (no KVM: about 12x slower than native)\n' "$arch" >&2
  {
    printf '#!/bin/bash\n# written by hil.sh: the mission inside the VM\n'
    [ -n "${DQP_HIL_RESTART_NODE_AT:-}" ] && printf 'export DQP_HIL_RESTART_NODE_AT=%q\n' "$DQP_HIL_RESTART_NODE_AT"
    [ -n "${DQP_HIL_HEAP_COUNTER:-}" ] && printf 'export DQP_HIL_HEAP_COUNTER=%q\n' "$DQP_HIL_HEAP_COUNTER"
    [ -n "${DQP_HIL_NODE:-}" ] && printf 'export DQP_HIL_NODE=%q\n' "$DQP_HIL_NODE"
    [ -n "${DQP_HIL_LIDAR:-}" ] && printf 'export DQP_HIL_LIDAR=%q\n' "$DQP_HIL_LIDAR"
    printf 'exec bash %q %q %q' "$here/hil-mission.sh" "$build" "$out"
    [ $# -eq 0 ] || printf ' %q' "$@"  # printf with no argument would still print ''
    printf '\n'
  } > "$out/vm-run.sh"
  # The mission runs in real time: allow its --max-time (default 300 s) plus boot and shutdown.
  max_time=300 prev=""
  for arg in "$@"; do
    [ "$prev" = "--max-time" ] && max_time="${arg%.*}"
    case "$arg" in --max-time=*) max_time="${arg#--max-time=}"; max_time="${max_time%.*}" ;; esac
    prev="$arg"
  done
  # One virtual CPU: without KVM each one is a host thread, and with two of
  # them beside the emulator's own I/O thread on a 2-core host, the host
  # scheduler now and then parks the node loop's CPU for 20-40 ms (seen as
  # 46 ms setpoint gaps). With one, the node loop at SCHED_FIFO preempts the
  # planner and the simulator inside the VM, and the host has a core to spare.
  set +e
  DQP_VM_CPUS="${DQP_VM_CPUS:-1}" bash "$here/run-in-vm.sh" "$arch" "$vm" "$out" $((max_time + 180))
  rc=$?
  set -e
  [ -s "$out/vm-run.log" ] && cat "$out/vm-run.log" >&2
fi
[ -f "$out/fly.txt" ] && cat "$out/fly.txt"
for c in "${copies[@]}"; do
  if [ -f "$out/${c%%=*}" ]; then cp "$out/${c%%=*}" "${c#*=}"; else printf 'hil: no %s to copy to %s\n' "${c%%=*}" "${c#*=}" >&2; rc=1; fi
done
printf 'hil: %s, exit %d, wall %d s; bus log %s (replay: canplayer -I %s)\n' "$out" "$rc" "$SECONDS" \
  "$out/bus.log" "$out/bus.log" >&2
exit "$rc"
