#!/usr/bin/env python3
"""The table "W against world, resolution and obstacle count" of
docs/dynamic-iterations.md: known-map plans (`dqp-sim plan --report`, seed 1)
of the paper's worlds and of 100 x 100 m forests of 25 to 800 trees
(tests/budget/make_forest.py), at 1, 0.5 and 0.25 m, in the recommended mode
and in paper mode. Prints Markdown.

usage: window_table.py DQP-SIM WORK_DIR"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FORESTS = [25, 50, 100, 200, 444, 800]


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


def plan(sim, world, resolution, paper, report):
    cmd = [sim, "plan", "--world", world, "--resolution", str(resolution), "--report", report]
    if paper:
        cmd.append("--paper")
    if subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE).returncode not in (0, 1):
        fail(f"window_table.py: {' '.join(cmd)} failed")
    return json.load(open(report))


def main():
    if len(sys.argv) != 3:
        fail(__doc__)
    sim, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    worlds = [("indoor", "indoor"), ("outdoor", "outdoor")]
    for trees in FORESTS:
        path = os.path.join(work, f"forest{trees}.json")
        subprocess.run([sys.executable, os.path.join(HERE, "..", "budget", "make_forest.py"), path, str(trees)], check=True)
        worlds.append((f"forest, {trees} trees", path))
    print("| world | cell m | obstacles | covered share of tiles | expected spacing m | measured spacing m "
          "| complexity | W | episodes | length m | paper mode: W | episodes | length m |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, world in worlds:
        for resolution in (1, 0.5, 0.25):
            rec = plan(sim, world, resolution, False, os.path.join(work, "rec.json"))
            pap = plan(sim, world, resolution, True, os.path.join(work, "paper.json"))
            t = rec["complexity_terms"]
            paper_length = f"{pap['path_length_m']:.2f}" if pap["ok"] else "no path"
            print(f"| {name} | {resolution} | {t['obstacles']} | {t['density']:.3f} | {t['avg_distance_expected_m']:.2f} "
                  f"| {t['avg_distance_current_m']:.2f} | {t['complexity']:.1f} | {rec['window']} | {rec['episodes']} "
                  f"| {rec['path_length_m']:.2f} | {pap['window']} | {pap['episodes']} | {paper_length} |", flush=True)


if __name__ == "__main__":
    main()
