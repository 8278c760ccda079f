#!/usr/bin/env bash
# ctest deploy.dqp_can_up_meets_a_classic_controllers_driver: dqp-can-up and
# dqp-node against a CAN controller with a real kernel driver, not vcan: the
# x86_64 VM with QEMU's emulated Kvaser PCI card (an SJA1000, classic CAN
# only; Debian's kernel drives it with kvaser_pci). What a user whose adapter
# cannot do CAN FD meets:
#   - dqp-can-up takes can0 for a controller (not a virtual bus), asks for
#     the bit rates with `fd on`, and exits 2 with the driver's refusal;
#   - the rest of its request, the arbitration rate and the restart after
#     bus-off, is what the driver takes (set without `fd on`, read back);
#   - dqp-node, on that interface up as classic CAN, exits 2 and says why.
# The CAN FD branch itself runs in deploy.the_documented_steps_work (vcan):
# QEMU's one CAN FD controller (ctucan_pci) has no driver in Debian's kernel.
#
# usage: run_can_controller.sh SOURCE_DIR BUILD_DIR OUT_DIR
set -euo pipefail
src="$(cd "$1" && pwd -P)"
build="$(cd "$2" && pwd -P)"
rm -rf "$3" && mkdir -p "$3"
out="$(cd "$3" && pwd -P)"
node="$build/targets/host/dqp-node"
[ -x "$node" ] || { echo "no $node: build host-release first" >&2; exit 1; }

cat > "$out/vm-run.sh" <<VM
#!/bin/bash
set -u
fails=0
check() { if [ "\$1" = 0 ]; then echo "ok    \$2"; else echo "FAIL  \$2"; fails=\$((fails + 1)); fi; }
details="\$(ip -details link show can0 2>&1)"
case "\$details" in *" can "*) ok=0 ;; *) ok=1 ;; esac
check \$ok "can0 is a CAN controller: \$(printf '%s' "\$details" | sed -n 's/^ *\(can .*\)/\1/p' | head -1)"

said="\$(bash $src/targets/deploy/dqp-can-up can0 2>&1)"; rc=\$?
case "\$said" in *"can0: the controller refused bitrate 1000000 dbitrate 5000000 fd on ("*"a classic CAN controller cannot"*) ok=0 ;; *) ok=1 ;; esac
[ "\$rc" = 2 ] || ok=1
check \$ok "dqp-can-up can0: exit \$rc, '\$said'"

ip link set can0 type can bitrate 1000000 restart-ms 100
details="\$(ip -details link show can0)"
case "\$details" in *"restart-ms 100"*"bitrate 1000000"*) ok=0 ;; *) ok=1 ;; esac
check \$ok "the same bit rate and restart-ms without fd on: the driver took them (\$(printf '%s' "\$details" | grep -o 'restart-ms [0-9]*\|bitrate [0-9]*' | head -2 | tr '\n' ' '))"

ip link set can0 up
said="\$($node --can can0 --insecure --area 0,0,30,30 --duration 1 2>&1)"; rc=\$?
case "\$said" in *"is not CAN FD (mtu 16"*"dqp-can-up can0 (fd on"*) ok=0 ;; *) ok=1 ;; esac
[ "\$rc" = 2 ] || ok=1
check \$ok "dqp-node --can can0 (classic, up): exit \$rc, '\$said'"
exit \$fails
VM
chmod +x "$out/vm-run.sh"
bash "$src/toolchains/vm/make-vm.sh" x86_64 "$build/vm/x86_64"
set +e
DQP_VM_CAN_CONTROLLER=kvaser_pci bash "$src/toolchains/vm/run-in-vm.sh" x86_64 "$build/vm/x86_64" "$out" 300
rc=$?
set -e
cat "$out/vm-run.log" 2>/dev/null || true
[ "$rc" = 0 ] || { echo "$rc check(s) failed (console: $out/vm-console.log)"; exit 1; }
