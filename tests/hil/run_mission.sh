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
  case "$arg" in --bus-drop|--bus-corrupt|--bus-flood|--bus-attack) skip=1; continue ;; esac
  reference+=("$arg")
done
# Over the bus a plan takes effect when the node's planner thread is done
# (tens to hundreds of ms in the emulated CPU), so the route may be any that
# a planner of such latencies flies: each latency's flight is deterministic.
for latency in 0 0.05 0.1 0.2 0.4 0.8; do
  "$build/sim_host/dqp-sim" fly "${reference[@]}" --plan-latency "$latency" --quiet \
    --report "$out/in-process-$latency.json" > "$out/in-process-$latency.txt" || true
done
# DQP_HIL_THROUGH_LINK=1: the tree and the run folder reached through
# symbolic links (a checkout under a linked folder), with a --report of the
# caller's: the VM must mount them by their real names, and the run's report
# must be copied to the caller's file.
hil_src="$src" hil_out="$out" copy=()
if [ "${DQP_HIL_THROUGH_LINK:-0}" = 1 ]; then
  ln -sfn "$src" "$out.tree-link"
  ln -sfn "$out" "$out.out-link"
  hil_src="$out.tree-link" hil_out="$out.out-link" copy=(--report "$out/report-copy.json")
fi
# DQP_HIL_BUNDLE=<a board's deployment archive>: the node flown is the one of
# that archive, unpacked into an empty folder of the run (what a board gets).
if [ -n "${DQP_HIL_BUNDLE:-}" ]; then
  [ -f "$DQP_HIL_BUNDLE" ] || { echo "run_mission: no bundle $DQP_HIL_BUNDLE (build the board's dqp-bundle)" >&2; exit 1; }
  mkdir "$out/bundle"
  tar xzf "$DQP_HIL_BUNDLE" -C "$out/bundle"
  DQP_HIL_NODE="$out/bundle/$(basename "$DQP_HIL_BUNDLE" .tar.gz)/bin/dqp-node"
  export DQP_HIL_NODE
  [ -x "$DQP_HIL_NODE" ] || { echo "run_mission: the bundle has no bin/dqp-node" >&2; exit 1; }
fi
set +e
# DQP_HIL_ARCH=aarch64 with DQP_HIL_BUILD=<the jetson-nano build>: the
# Cortex-A57 VM with that build's dqp-sim (and dqp-node, unless a bundle's).
bash "$hil_src/toolchains/vm/hil.sh" "${DQP_HIL_ARCH:-x86_64}" "${DQP_HIL_BUILD:-$build}" "$hil_out" "$@" "${copy[@]}"
rc=$?
set -e
if [ -n "${DQP_HIL_NODE:-}" ] && [ "$(cat "$out/node-binary.txt" 2>/dev/null)" != "$DQP_HIL_NODE" ]; then
  echo "run_mission: the mission flew $(cat "$out/node-binary.txt" 2>/dev/null || echo 'no node'), not the bundle's $DQP_HIL_NODE" >&2
  rc=1
fi
if [ "${#copy[@]}" -gt 0 ] && ! cmp -s "$out/fly.json" "$out/report-copy.json"; then
  echo "run_mission: the caller's --report is not a copy of the run's fly.json" >&2
  rc=1
fi
/usr/bin/python3 "$src/tests/hil/check_mission.py" "$out" "$rc" "$@"
