#!/usr/bin/env python3
"""The table "W in missions" of docs/dynamic-iterations.md: in-process
missions (`dqp-sim fly --report`) of both paper worlds, both sensors, the
recommended and the paper mode, seeds 1..N. Per row: distinct values of W in
a mission (mean, min), mean W over all plans, goal reached, flown length and
plan time per (re)plan. Prints Markdown.

usage: window_missions.py DQP-SIM WORK_DIR [SEEDS (default 20)]"""
import json
import os
import statistics
import subprocess
import sys


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


def fly(sim, world, sensor, mode, seed, report):
    cmd = [sim, "fly", "--quiet", "--world", world, "--sensor", sensor, "--seed", str(seed), "--report", report]
    if mode == "paper":
        cmd.append("--paper")
    if subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE).returncode not in (0, 1):
        fail(f"window_missions.py: {' '.join(cmd)} failed")
    return json.load(open(report))


def main():
    if len(sys.argv) not in (3, 4):
        fail(__doc__)
    sim, work = sys.argv[1], sys.argv[2]
    seeds = int(sys.argv[3]) if len(sys.argv) == 4 else 20
    os.makedirs(work, exist_ok=True)
    print("| world | sensor | mode | distinct W per mission: mean (min) | mean W | goal | flown m | plan ms per (re)plan |")
    print("|---|---|---|---|---|---|---|---|")
    for world in ("indoor", "outdoor"):
        for sensor in ("paper", "lidar"):
            for mode in ("recommended", "paper"):
                distinct, windows, goals, flown, plan_ms = [], [], 0, [], []
                for seed in range(1, seeds + 1):
                    r = fly(sim, world, sensor, mode, seed, os.path.join(work, f"{world}-{sensor}-{mode}-{seed}.json"))
                    ws = [p["window"] for p in r["plans"] if "complexity_terms" in p]
                    distinct.append(len(set(ws)))
                    windows += ws
                    goals += r["reached_goal"]
                    flown.append(r["flown_length_m"])
                    plan_ms.append(r["plan_ms"]["mean"])
                print(f"| {world} | {sensor} | {mode} | {statistics.mean(distinct):.2f} ({min(distinct)}) "
                      f"| {statistics.mean(windows):.1f} | {goals}/{seeds} | {statistics.mean(flown):.2f} "
                      f"| {statistics.mean(plan_ms):.2f} |", flush=True)


if __name__ == "__main__":
    main()
