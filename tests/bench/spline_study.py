#!/usr/bin/env python3
"""The paper's spline study (its Table splineStats) with dqp's planners, on a
known map: spline alone, A*, and A* with the spline, on a small world with
simple obstacles (18 x 15 m) and a large complex one (100 x 100 m forest).

"Spline alone" is a cubic spline through control points placed by an
optimiser: dqp's PSO (Plannie's: 5 control points, cost L * (1 + 100 *
violation)), 100 seeds. A* is deterministic; its rows are timed over 20 runs
(median). Prints a Markdown table; every number comes from `dqp-sim bench`.

usage: spline_study.py DQP_SIM [--reps N] [--resolution R]"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
WORLDS = [
    ("small 18 x 15 m", os.path.join(HERE, "worlds", "spline-small-18x15.json"), (2.43, 19.96), (0.01, 19.83), (0.01, 18.88)),
    ("large 100 x 100 m", os.path.join(SOURCE, "tests", "budget", "worlds", "forest-100x100.json"), None, (2.15, 170.06),
     (2.22, 157.8)),
]


def bench(sim, world, planner, reps, resolution, options):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.json")
        cmd = [sim, "bench", "--quiet", "--mode", "plan", "--world", world, "--planners", planner, "--reps", str(reps),
               "--resolution", str(resolution), "--json", out] + options
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            sys.exit(f"spline_study: {' '.join(cmd)} failed: {done.stderr.strip()}")
        with open(out) as f:
            return json.load(f)["planners"][0]


def complete_runs(summary):
    return [r for r in summary["runs"] if r["exit_code"] == 0]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sim")
    p.add_argument("--reps", type=int, default=100, help="PSO seeds (default 100)")
    p.add_argument("--resolution", type=float, default=1.0, help="planning grid, m (default 1, as Plannie)")
    a = p.parse_args()
    print(f"| world | type | complete | time ms (median) | length m | paper: time s | paper: length m |")
    print("|---|---|---|---|---|---|---|")
    for name, world, paper_spline, paper_astar, paper_both in WORLDS:
        def paper(cell):
            return ("inf", "inf") if cell is None else (f"{cell[0]:.2f}", f"{cell[1]:.2f}")

        pso = bench(a.sim, world, "pso", a.reps, a.resolution, ["--paper"])
        ok = complete_runs(pso)
        length = f"{sum(r['path_length_m'] for r in ok) / len(ok):.2f} (mean)" if ok else "-"
        pct = 100.0 * len(ok) / len(pso["runs"])
        ps = paper(paper_spline)
        print(f"| {name} | spline alone (PSO, paper parameters) | {pct:.0f} % | {pso['plan_ms']['median']:.2f} | {length} | {ps[0]} | {ps[1]} |")
        polyline = bench(a.sim, world, "astar", 20, a.resolution, ["--paper", "--spline", "off"])
        spline = bench(a.sim, world, "astar", 20, a.resolution, ["--paper"])
        ours = bench(a.sim, world, "astar", 20, a.resolution, [])
        first = lambda s: s["runs"][0]
        pa, pb = paper(paper_astar), paper(paper_both)
        print(f"| {name} | A* (grid path) | 100 % | {polyline['plan_ms']['median']:.2f} | {first(polyline)['raw_length_m']:.2f} | {pa[0]} | {pa[1]} |")
        print(f"| {name} | A* + pruning (Algorithm 2), polyline | 100 % | {polyline['plan_ms']['median']:.2f} | {first(polyline)['pruned_length_m']:.2f} | | |")
        def fell_back(s):
            n = first(s)["spline_fallback_segments"]
            return f" ({n} spline piece{'s' if n != 1 else ''} too close: polyline)" if n else ""

        print(f"| {name} | **A* with spline** (pruning + spline, `--paper`) | 100 % | {spline['plan_ms']['median']:.2f} | {first(spline)['path_length_m']:.2f}{fell_back(spline)} | {pb[0]} | {pb[1]} |")
        print(f"| {name} | A* with dqp's refinement (default: + tightening, extra knots, repair) | 100 % | {ours['plan_ms']['median']:.2f} | {first(ours)['path_length_m']:.2f}{fell_back(ours)} | | |")


if __name__ == "__main__":
    main()
