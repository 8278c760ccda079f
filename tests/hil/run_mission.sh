#!/usr/bin/env bash
# ctest: one host-in-the-loop mission over vcan (in the VM where the kernel
# has no CAN), judged against the same seed flown in-process with the
# planning time charged.
# usage: run_mission.sh SOURCE_DIR BUILD_DIR OUT_DIR [fly options...]
set -euo pipefail
src="$1" build="$2" out="$3"
shift 3
rm -rf "$out"
mkdir -p "$out"
# The reference flies without the bus faults (they act on a bus only).
reference=() skip=0
for arg in "$@"; do
  if [ "$skip" = 1 ]; then skip=0; continue; fi
  case "$arg" in --bus-drop|--bus-corrupt|--bus-flood) skip=1; continue ;; esac
  reference+=("$arg")
done
"$build/sim_host/dqp-sim" fly "${reference[@]}" --charge-plan-time --quiet --report "$out/in-process.json" > "$out/in-process.txt" || true
set +e
# DQP_HIL_ARCH=aarch64 with DQP_HIL_BUILD=<the jetson-nano build>: the
# Cortex-A57 VM with that build's dqp-node and dqp-sim.
bash "$src/toolchains/vm/hil.sh" "${DQP_HIL_ARCH:-x86_64}" "${DQP_HIL_BUILD:-$build}" "$out" "$@"
rc=$?
set -e
/usr/bin/python3 "$src/tests/hil/check_mission.py" "$out" "$rc" "$@"
