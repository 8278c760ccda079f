#!/usr/bin/env bash
# ctest: one host-in-the-loop mission over vcan (in the VM where the kernel
# has no CAN), judged against the same seed flown in-process with a range of
# fixed planning latencies (check_mission.py says why).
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
# Over the bus a plan takes effect when the node's planner thread is done
# (tens to hundreds of ms in the emulated CPU), so the route may be any that
# a planner of such latencies flies: each latency's flight is deterministic.
for latency in 0 0.05 0.1 0.2 0.4 0.8; do
  "$build/sim_host/dqp-sim" fly "${reference[@]}" --plan-latency "$latency" --quiet \
    --report "$out/in-process-$latency.json" > "$out/in-process-$latency.txt" || true
done
set +e
# DQP_HIL_ARCH=aarch64 with DQP_HIL_BUILD=<the jetson-nano build>: the
# Cortex-A57 VM with that build's dqp-node and dqp-sim.
bash "$src/toolchains/vm/hil.sh" "${DQP_HIL_ARCH:-x86_64}" "${DQP_HIL_BUILD:-$build}" "$out" "$@"
rc=$?
set -e
/usr/bin/python3 "$src/tests/hil/check_mission.py" "$out" "$rc" "$@"
