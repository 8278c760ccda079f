#!/usr/bin/env bash
# Runs RUN_DIR/vm-run.sh inside the host-in-the-loop VM (make-vm.sh) and exits
# with its exit code. The VM sees the host's root read-only and RUN_DIR
# read-write at the same paths, so host binaries run there unchanged; it has
# vcan0 up as a CAN FD bus. Output of the script: RUN_DIR/vm-run.log.
#
# usage: run-in-vm.sh ARCH VMDIR RUN_DIR [TIMEOUT_S]
# DQP_VM_CPUS sets the virtual CPUs (default: as many as the host has).
set -euo pipefail
arch="${1:?usage: run-in-vm.sh ARCH VMDIR RUN_DIR [TIMEOUT_S]}"
vm="${2:?}"
run_dir="$(cd "${3:?}" && pwd)"
timeout_s="${4:-900}"
die() { printf 'run-in-vm: error: %s\n' "$*" >&2; exit 2; }
[ -f "$run_dir/vm-run.sh" ] || die "$run_dir/vm-run.sh not found"
case "$run_dir" in *[[:space:]]*) die "the run folder's path must not contain spaces: $run_dir" ;; esac
rm -f "$run_dir/vm-exit" "$run_dir/vm-run.log"
case "$arch" in
  x86_64) qemu=(qemu-system-x86_64 -M pc -cpu max) console=ttyS0 ;;
  aarch64) qemu=(qemu-system-aarch64 -M virt -cpu cortex-a57) console=ttyAMA0 ;;
  *) die "unknown ARCH '$arch'" ;;
esac
# DQP_VM_SYSTEM_ROOT=PATH: the VM boots the systemd of that folder of the
# host's (/: the host's own; an arm64 board's root, board-root.sh, in the
# aarch64 VM) as PID 1 on a writable overlay of it, and runs the script as
# its default unit (init.sh); no /etc/fstab is mounted (fstab=0).
systemd_boot=()
if [ -n "${DQP_VM_SYSTEM_ROOT:-}" ]; then
  [ -x "${DQP_VM_SYSTEM_ROOT%/}/lib/systemd/systemd" ] || die "DQP_VM_SYSTEM_ROOT=$DQP_VM_SYSTEM_ROOT has no lib/systemd/systemd"
  systemd_boot=("dqp.systemd=$DQP_VM_SYSTEM_ROOT" fstab=0 systemd.unit=dqp-vm-run.service systemd.show_status=0)
fi
# DQP_VM_CAN_CONTROLLER=kvaser_pci: the VM also has an emulated Kvaser PCI
# card (an SJA1000: a classic CAN controller with a real driver, can0) on a
# QEMU CAN bus of its own.
controller=()
case "${DQP_VM_CAN_CONTROLLER:-}" in
  '') ;;
  kvaser_pci) controller=(-object "can-bus,id=canbus0" -device "kvaser_pci,canbus=canbus0") ;;
  *) die "DQP_VM_CAN_CONTROLLER=$DQP_VM_CAN_CONTROLLER: only kvaser_pci is known" ;;
esac
command -v "${qemu[0]}" >/dev/null || die "${qemu[0]} not found (./dqp setup hil installs it)"
# No KVM here: TCG, one host thread per virtual CPU.
timeout --foreground -k 10 "$timeout_s" "${qemu[@]}" -accel tcg,thread=multi -smp "${DQP_VM_CPUS:-$(nproc)}" -m 2048 "${controller[@]}" \
  -nographic -no-reboot -kernel "$vm/vmlinuz" -initrd "$vm/initramfs.cpio.gz" \
  -append "console=$console quiet loglevel=3 panic=-1 dqp.run=$run_dir ${systemd_boot[*]}" \
  -fsdev local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot \
  -fsdev local,id=rundir,path="$run_dir",security_model=none -device virtio-9p-pci,fsdev=rundir,mount_tag=rundir \
  > "$run_dir/vm-console.log" 2>&1 || { rc=$?; [ "$rc" -ne 124 ] || die "the VM did not finish within ${timeout_s} s (console: $run_dir/vm-console.log)"; }
[ -f "$run_dir/vm-exit" ] || die "the VM stopped without running the script (console: $run_dir/vm-console.log): $(tail -3 "$run_dir/vm-console.log" | tr '\n' ' ')"
exit "$(cat "$run_dir/vm-exit")"
