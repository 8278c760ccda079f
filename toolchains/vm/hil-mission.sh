#!/usr/bin/env bash
# One host-in-the-loop mission on a SocketCAN bus: dqp-node plans, dqp-sim
# plays vehicle and LIDAR, candump records the bus. Runs where vcan exists:
# inside the VM (hil.sh puts it there) or on a host whose kernel has vcan.
#
# usage: hil-mission.sh BUILD_DIR OUT_DIR [dqp-sim fly options...]
# Writes OUT_DIR/bus.log (candump -L: replay it with canplayer), fly.json,
# fly.svg, trace.csv, fly.txt (the simulator's output), node.json (the node's
# figures), node.txt, node-binary.txt (the dqp-node flown), node-args.txt
# (the node's flight options: what `dqp-replay` needs), bus.key (the run's bus key: `dqp-replay --key`),
# bus-stats.json. Exits with dqp-sim fly's exit code.
#
# The bus is authenticated: a new key per run (dqp-can keygen) for the node
# and the vehicle end.
#
# DQP_HIL_HEAP_COUNTER, DQP_HIL_LIDAR: see start_node below. DQP_HIL_NODE: see node= below.
# DQP_HIL_RESTART_NODE_AT=T: kill dqp-node (SIGKILL) T seconds after the start
# and start it again 1.5 s later, as a supervisor would (the node-crash fault
# test: the vehicle's own 500 ms hold must act); node.json is then the
# restarted node's, node-first.txt the killed one's output.
set -uo pipefail
build="${1:?usage: hil-mission.sh BUILD_DIR OUT_DIR [fly options]}"
out="${2:?usage: hil-mission.sh BUILD_DIR OUT_DIR [fly options]}"
shift 2
iface="${DQP_HIL_IFACE:-vcan0}"
sim="$build/sim_host/dqp-sim"
# DQP_HIL_NODE: the dqp-node to fly (the aarch64 test's: the one of the
# unpacked deployment bundle); else the build's own.
node="${DQP_HIL_NODE:-$build/targets/host/dqp-node}"
[ -x "$node" ] || node="$build/targets/jetson/dqp-node"  # the jetson build (aarch64 VM)
can="$build/sim_host/dqp-can"
die() { printf 'hil: error: %s\n' "$*" >&2; exit 2; }
for b in "$sim" "$node" "$can"; do [ -x "$b" ] || die "$b not built"; done
mkdir -p "$out"

if ! ip link show "$iface" >/dev/null 2>&1; then
  ip link add dev "$iface" type vcan 2>/dev/null || die "cannot create $iface (ip link add dev $iface type vcan: needs root and the vcan module)"
fi
# iproute2's ip, or (in the aarch64 VM) busybox's, whose ifconfig sets the mtu.
ip link set "$iface" mtu 72 2>/dev/null || ifconfig "$iface" mtu 72 || die "cannot make $iface CAN FD (ip link set $iface mtu 72)"
ip link set up "$iface" || die "cannot bring $iface up"

node_args="$("$sim" fly "$@" --node-args)" || exit 2
printf '%s\n' "$node_args" > "$out/node-args.txt"
# The bus log and the trace go to local scratch space while the mission flies
# (in the VM the run folder is a 9p share: writing it costs the emulator
# time), then to OUT_DIR.
scratch="$(mktemp -d)"
"$can" keygen "$scratch/bus.key" 2>/dev/null || die "cannot write the run's bus key"
candump -L "$iface" > "$scratch/bus.log" &
dump=$!
# The node loop at SCHED_FIFO (root here) on CPU 0, the planner thread on
# the last CPU, so a plan never shares a CPU with the loop that sends the
# setpoints; the simulator takes what is left.
planner_cpu=$(( $(nproc) - 1 ))
# DQP_HIL_HEAP_COUNTER=<libdqp_heap_counter.so>: the node runs under the heap
# budget's malloc interposer; node-heap.json counts what its flight loop allocated.
# A static dqp-node (the Jetson boards') has no loader to preload into.
heap=()
if [ -n "${DQP_HIL_HEAP_COUNTER:-}" ]; then
  file "$node" 2>/dev/null | grep -q 'statically linked' && die "DQP_HIL_HEAP_COUNTER: $node is statically linked: the malloc interposer cannot attach"
  heap=(env "LD_PRELOAD=$DQP_HIL_HEAP_COUNTER" "DQP_HEAP_REPORT=$out/node-heap.json")
fi
# DQP_HIL_LIDAR=rplidar: the node reads its own LIDAR, an RPLIDAR the
# simulator plays on a pseudo-terminal (dqp-sim fly --rplidar-pty), instead
# of scans on the bus; the simulator starts first, to make the device.
# DQP_HIL_LIDAR=sim: the node ray-casts the world itself, from the ROS map
# of its truth (dqp-sim fly --truth-map), and drops the bus's scans.
lidar_node=() lidar_sim=()
case "${DQP_HIL_LIDAR:-bus}" in
  bus) ;;
  rplidar) lidar_sim=(--rplidar-pty "$scratch/rplidar") lidar_node=(--lidar "rplidar:$scratch/rplidar") ;;
  sim)
    "$sim" fly "$@" --truth-map "$scratch/world.yaml" || die "dqp-sim fly --truth-map failed"
    lidar_node=(--lidar "sim:$scratch/world.yaml") ;;
  *) die "DQP_HIL_LIDAR=$DQP_HIL_LIDAR: bus, rplidar or sim" ;;
esac
start_node() {
  # shellcheck disable=SC2086  # node_args is a word list by design
  "${heap[@]}" "$node" --can "$iface" --key "$scratch/bus.key" $node_args "${lidar_node[@]}" --realtime 20 --cpu 0 --planner-cpu "$planner_cpu" --exit-when-done --report "$out/node.json" > "$1" 2>&1 &
  node_pid=$!
}
start_sim() {
  "$sim" fly "$@" --bus "$iface" --key "$scratch/bus.key" --report "$out/fly.json" --svg "$out/fly.svg" --trace "$scratch/trace.csv" \
    --bus-log "$out/bus.log" "${lidar_sim[@]}" --quiet > "$out/fly.txt" 2>&1 &
  sim_pid=$!
}
if [ "${#lidar_sim[@]}" -gt 0 ]; then
  start_sim "$@"
  for _ in $(seq 100); do [ -L "$scratch/rplidar" ] && break; sleep 0.1; done
  [ -L "$scratch/rplidar" ] || die "the simulator made no RPLIDAR device at $scratch/rplidar within 10 s"
  start_node "$out/node.txt"
else
  start_node "$out/node.txt"
  start_sim "$@"
fi
printf '%s\n' "$node" > "$out/node-binary.txt"
if [ -n "${DQP_HIL_RESTART_NODE_AT:-}" ]; then
  sleep "$DQP_HIL_RESTART_NODE_AT"
  kill -KILL "$node_pid" 2>/dev/null && wait "$node_pid" 2>/dev/null
  mv "$out/node.txt" "$out/node-first.txt"
  sleep 1.5
  printf 'hil: killed dqp-node (SIGKILL) at %s s, started it again 1.5 s later\n' "$DQP_HIL_RESTART_NODE_AT" >&2
  start_node "$out/node.txt"
fi
wait "$sim_pid"
rc=$?
# The node leaves a second after the mission ends; give it ten.
for _ in $(seq 100); do kill -0 "$node_pid" 2>/dev/null || break; sleep 0.1; done
kill -TERM "$node_pid" 2>/dev/null
wait "$node_pid"
sleep 0.2
kill -INT "$dump" 2>/dev/null
wait "$dump" 2>/dev/null
mv "$scratch/bus.log" "$scratch/trace.csv" "$scratch/bus.key" "$out/" && rmdir "$scratch"
"$can" stats "$out/bus.log" > "$out/bus-stats.json" || rc=2
exit "$rc"
