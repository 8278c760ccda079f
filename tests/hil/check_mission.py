"""Judges one host-in-the-loop run (tests/hil/run_mission.sh): the mission
reached the goal without collision over the bus, flew at most 15 % longer than
the longest of the in-process flights of the same seed with fixed planning
latencies from 0 to 0.8 s, kept setpoints flowing (largest gap at most two
periods plus the node's longest loop step in CPU time), every frame id on the bus is in the DBC; with --unplug, the node held
within 200 ms and the mission resumed. Prints the numbers it judged.

Why the longest of several latencies: over the bus a replan takes effect when
the node's planner thread is done, in real time (about 12x slower in the VM),
so the vehicle is elsewhere when it does. Indoors that decides whether the
vehicle commits to the dead end east of the long wall or not: in-process
latencies of 0 to 0.8 s give 38.5 to 45.6 m on one seed, and a bound between
the two routes failed one bus run in four. Each latency's flight is
deterministic, so the bound is the same every run; a bus run longer than every
route a planner of such speed takes is a fault of the bus path (late or lost
setpoints), not a route choice."""
import json
import os
import re
import sys

out, rc, args = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
failures = []
# Bus faults (tests/hil/CMakeLists.txt): the mission must still reach the goal
# with the faults counted; the route may differ, so its length is not judged.
restarted = os.path.exists(f"{out}/node-first.txt")
faults = [f for f in ("--bus-drop", "--bus-corrupt", "--bus-flood", "--bus-attack") if f in args] + (["restart"] if restarted else [])


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def load(name):
    with open(f"{out}/{name}") as f:
        return json.load(f)


fly = load("fly.json")
references = sorted((load(name) for name in os.listdir(out) if re.fullmatch(r"in-process-.+\.json", name)),
                    key=lambda r: r["flown_length_m"])
check(len(references) >= 2 and all(r["reached_goal"] for r in references),
      f"{len(references)} in-process reference flights, every one at the goal")
if not references:
    sys.exit(1)
ref = references[-1]
latencies = sorted(r["plan_latency_s"] for r in references)
stats = load("bus-stats.json")
node = load("node.json")
check(rc == 0, f"dqp-sim fly --bus exited {rc}: {fly.get('end_reason', '')}")
check(fly["reached_goal"] and fly["collisions"] == 0,
      f"goal reached over the bus, {fly['collisions']} collisions, min clearance {fly['min_clearance_m']:.2f} m")
ratio = fly["flown_length_m"] / ref["flown_length_m"] - 1
check(ratio <= 0.15 or faults, f"flown {fly['flown_length_m']:.2f} m over the bus vs the longest in-process route "
      f"{ref['flown_length_m']:.2f} m (latencies {latencies[0]:g}-{latencies[-1]:g} s: {references[0]['flown_length_m']:.2f} to "
      f"{ref['flown_length_m']:.2f} m): {100 * ratio:+.1f} % (limit +15 %" + (", not judged under faults" if faults else "") + ")")
print(f"      plans over the bus: {node['plans']}, {node['plan_ms']['mean']:.1f} ms mean / {node['plan_ms']['max']:.1f} ms max; "
      f"in-process: {len(ref['plans'])}, {ref['plan_ms']['mean']:.1f} / {ref['plan_ms']['max']:.1f} ms")

# The heap budget, where the node ran under its malloc interposer: dqp-node's
# flight loop (and its planner thread) allocated nothing.
if os.path.exists(f"{out}/node-heap.json"):
    heap = load("node-heap.json")
    check(heap["watched_spans"] >= 1 and heap["allocations_in_spans"] == 0,
          f"dqp-node allocated {heap['allocations_in_spans']} times in flight ({heap['bytes_in_spans']} bytes), "
          f"{heap['allocations_outside']} at start-up and exit (budget heap.allocations_after_startup: 0)")

# The setpoint gap while the mission flew: from the node's first setpoint after
# the start command to the end of the simulator's run (the log goes on a little).
frames = []
with open(f"{out}/bus.log") as f:
    for line in f:
        m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#", line)
        if m:
            frames.append((float(m.group(1)), int(m.group(2), 16)))
t_start = next(t for t, i in frames if i == 0x210)
t_end = t_start + fly["mission_time_s"]
flying = [t for t, i in frames if i == 0x100 and t_start <= t <= t_end]
vehicle = [t for t, i in frames if i == 0x200 and t_start - 0.1 <= t <= t_end + 0.1]
raw_gap, node_gap, at = 0.0, 0.0, 0.0
for a, b in zip(flying, flying[1:]):
    # The emulator sometimes stops the whole VM for a few tens of ms: then the
    # vehicle's 50 Hz state stops too. That part of a gap is the machine's, not
    # the node's: what the vehicle also missed, beyond its own 20 ms period.
    inside = [a] + [t for t in vehicle if a < t < b] + [b]
    stalled = max(0.0, max(y - x for x, y in zip(inside, inside[1:])) - 0.020)
    raw_gap = max(raw_gap, b - a)
    if b - a - stalled > node_gap:
        node_gap, at = b - a - stalled, a - t_start
# A step of the node loop (a scan into the map, mostly) delays the setpoint
# due behind it by the CPU time it takes: tens of ms on the emulated CPU, a
# few on a board (its own budget, loop_step_ms). That CPU time is allowed on
# top of two periods; time the loop waited on anything else is not.
step_cpu = node["largest_loop_step_cpu_ms"] * 1e-3
gap_limit = 0.040 + step_cpu
check(node_gap <= gap_limit or restarted, f"largest gap between setpoint frames in flight: {node_gap * 1e3:.1f} ms at t = {at:.1f} s "
      f"(limit {gap_limit * 1e3:.1f} ms = two periods + the node's longest step, {step_cpu * 1e3:.1f} ms of CPU); "
      f"on the bus, counting stops of the whole VM too: {raw_gap * 1e3:.1f} ms; "
      f"{len(flying)} setpoints in {t_end - t_start:.1f} s" + (" (not judged: the node was killed)" if restarted else ""))
print(f"      bus load {stats['bus_load_percent']:.2f} % of 1 / 5 Mbit/s CAN FD; frames/s: " +
      ", ".join(f"{k} {v['per_s']:.1f}" for k, v in sorted(stats["messages"].items())))

with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs", "dqp.dbc")) as f:
    dbc_ids = {int(m.group(1)) for m in re.finditer(r"^BO_ (\d+) ", f.read(), re.M)}
# The fault tests put unknown identifiers on the bus themselves: 0x400-0x4FF
# (--bus-corrupt) and 0x7FF (--bus-flood); nothing else may be unknown.
injected_ids = (set(range(0x400, 0x500)) if "--bus-corrupt" in args else set()) | ({0x7FF} if "--bus-flood" in args else set())
unknown = sorted({i for _, i in frames} - dbc_ids - injected_ids)
check(not unknown, f"every frame id of the log is in docs/dqp.dbc ({len({i for _, i in frames})} ids)" +
      (f"; not in it: {[hex(i) for i in unknown]}" if unknown else ""))
injected = fly["bus"].get("injected_faults", {})
counted = (f"node rejected {node['rejected_frames']} frames, dropped {node['dropped_scans']} scans, took "
           f"{node.get('partial_scans', 0)} with segments missing, lost {node.get('lost_frames', 0)} frames to full queues; "
           f"injected: {injected}")
if "--bus-corrupt" in args or "--bus-flood" in args:
    check(node["rejected_frames"] > 0, "the damaged or unknown frames were counted: " + counted)
elif "--bus-drop" in args:
    check(node.get("partial_scans", 0) + node["dropped_scans"] > 0, "the lost frames show in the scan counters: " + counted)
elif restarted or "--bus-attack" in args:
    print("      " + counted)  # the rogue's scan segments are rejected: judged below
else:
    check(node["rejected_frames"] == 0 and node["dropped_scans"] == 0 and node.get("partial_scans", 0) == 0, counted)
if restarted:
    holds = fly["bus"]["vehicle_holds"]
    check(holds >= 1, f"the vehicle held {holds} time(s) when the node's heartbeat stopped, and the restarted node flew on")
if "--bus-flood" in args:
    flood = injected.get("flood_frames", 0)
    check(flood > 0, f"{flood} flood frames sent at the bus's full rate")
# The node's own LIDAR (DQP_HIL_LIDAR=rplidar): its sweeps are the node's
# scans, about one per turn of the flight (10 Hz), with no garbage on a
# healthy device, and no scan crossed the bus. No restart in flight: one
# needs a second of silence, which would have made the node hold (500 ms
# without a scan); the device that goes when the simulator exits, a second
# before the node does, may be restarted once.
if "rplidar" in node:
    rp = node["rplidar"]
    turns = fly["mission_time_s"] * 10.0
    check(rp["sweeps_taken"] == node["scans"] and rp["sweeps_taken"] >= 0.8 * turns and node["failsafe_holds"] == 0
          and rp["restarts"] <= 1 and rp["bad_samples"] == 0,
          f"the node's RPLIDAR gave {rp['sweeps_taken']} sweeps in {fly['mission_time_s']:.1f} s of flight, all taken "
          f"({node['scans']} scans), {node['failsafe_holds']} holds in flight; {rp['restarts']} restarts (after the "
          f"flight: at most 1), {rp['bad_samples']} bad samples")
    check(not any(m.startswith("SCAN") for m in stats["messages"]), "no scan on the bus: " + ", ".join(sorted(stats["messages"])))
# The node's world LIDAR (DQP_HIL_LIDAR=sim): its sweeps at 10 Hz are the
# node's scans; the vehicle's on the bus are dropped.
if "world_lidar" in node:
    wl = node["world_lidar"]
    turns = fly["mission_time_s"] * 10.0
    check(wl["sweeps_taken"] == node["scans"] and wl["sweeps_taken"] >= 0.8 * turns and wl["bus_scans_dropped"] > 0,
          f"the node ray-cast {wl['sweeps_taken']} sweeps in {fly['mission_time_s']:.1f} s of flight, all taken "
          f"({node['scans']} scans); it dropped the bus's {wl['bus_scans_dropped']}")
# The bus is authenticated in every run: nothing of the vehicle's own is
# refused, and the node's report says it checked.
check(node.get("authenticated") is True, "the node flew with the run's bus key")
attack = fly["bus"].get("attack", {})
forged, segments, replayed = (attack.get(k, 0) for k in ("forged_frames", "forged_scan_segments", "replayed_frames"))
refused = (f"node refused {node['unauthentic_frames']} unauthentic and {node['stale_frames']} stale frames, rejected "
           f"{node['rejected_frames']}, lost {node.get('lost_frames', 0)}; the rogue sent {forged} forged ({segments} of them "
           f"scan segments) and replayed {replayed}")
if "--bus-attack" in args:
    # The forged scan's segments cannot be checked without an authentic META:
    # they are rejected as segments of no scan; every other forgery is unauthentic.
    check(forged > segments > 0 and replayed == 2, "the rogue sent its frames: " + refused)
    check(node["unauthentic_frames"] <= forged - segments <= node["unauthentic_frames"] + node.get("lost_frames", 0)
          and node["rejected_frames"] >= segments and node["stale_frames"] == replayed,
          "each rogue frame was refused and counted: " + refused)
else:
    check(node["unauthentic_frames"] == 0 and node["stale_frames"] == 0, "no frame of the vehicle's was refused: " + refused)

if "--unplug" in args:
    t0, dur = (float(x) for x in args[args.index("--unplug") + 1].split(","))
    # VEHICLE_STATE carries the simulated time it was sent at (bytes 0-3, ms):
    # the last one before the unplug and the first one after it, in bus time.
    states, holds = [], []
    with open(f"{out}/bus.log") as f:
        for line in f:
            m = re.match(r"\((\d+\.\d+)\) \S+ (200|100)##.(\w+)", line)
            if not m:
                continue
            data = bytes.fromhex(m.group(3))
            if m.group(2) == "200":
                states.append((float(m.group(1)), int.from_bytes(data[0:4], "little") * 1e-3))
            elif data[16:22] == b"\0" * 6:  # a setpoint without velocity: a hold
                holds.append(float(m.group(1)))
    last_state = max(bus for bus, sim in states if sim < t0)
    resumed = min(bus for bus, sim in states if sim >= t0 + dur - 1e-6)
    missing_from = last_state + 0.020  # when the next state was due
    hold_at = next((t for t in holds if t > last_state), None)
    check(hold_at is not None and hold_at - missing_from <= 0.200,
          f"no state for {resumed - last_state:.2f} s: hold setpoint {1e3 * (hold_at - missing_from):.0f} ms after the first "
          f"missing state (limit 200 ms; {1e3 * (hold_at - last_state):.0f} ms after the last one)" if hold_at else "no hold setpoint")
    check(node["failsafe_holds"] >= 1, f"the node entered its failsafe hold {node['failsafe_holds']} time(s)")

print(f"{len(failures)} failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)
