#!/usr/bin/env python3
"""From the paper's method to the recommended mode, one change at a time
(docs/results.md, "Ablation"): dynamic-q missions with the paper's sensor on
both paper worlds, N seeds a row, each row adding one extra to the row above.
Runs `dqp-sim bench --mode fly` per row and world, prints a Markdown table
(completeness, flown length mean +- sd and worst, plan time per (re)plan,
episodes and W per plan) and writes an SVG of length and plan time per row.

usage: ablation.py DQP-SIM WORK_DIR OUT.svg [SEEDS (default 100)]"""
import json
import os
import statistics
import subprocess
import sys

# (row, options added to the row above). The first row is the paper's method.
STEPS = [
    ("paper mode, 1 m (`--paper --resolution 1`)", ["--paper", "--resolution", "1"]),
    ("+ 0.15 m margin in missions", ["--margin", "0.15"]),
    ("+ 8 moves", ["--moves", "8"]),
    ("+ potential initialisation", ["--q-init", "potential"]),
    ("+ episode replay", ["--episode-replay", "on"]),
    ("+ prioritised sweeping", ["--sweeping", "on"]),
    ("+ warm start", ["--warm-start", "on"]),
    ("+ risk discount", ["--risk-discount", "on"]),
    ("+ refinement extras (prune margin, tightening, knots, spline repair)",
     ["--prune-margin", "on", "--tighten", "on", "--extra-knots", "on", "--spline-repair", "on"]),
    ("recommended mode, 1 m (the rest: W x 0.2, tie-break, best-episode fallback, retries, pruning rules, step cap)",
     None),
    ("recommended mode, 0.5 m (the default)", None),
]


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


def row_options(index):
    if index == len(STEPS) - 2:
        return ["--resolution", "1"]
    if index == len(STEPS) - 1:
        return ["--resolution", "0.5"]
    options = []
    for _, added in STEPS[: index + 1]:
        options += added
    return options


def run_row(sim, work, world, index, seeds):
    out = os.path.join(work, f"{world}-{index}.json")
    cmd = [sim, "bench", "--mode", "fly", "--quiet", "--world", world, "--sensor", "paper", "--reps", str(seeds),
           "--jobs", "2", "--planners", "dynamic-q", "--json", out] + row_options(index)
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode not in (0, 1):
        fail(f"ablation.py: {' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()[-300:]}")
    summary = json.load(open(out))["planners"][0]
    windows = [p["window"] for r in summary["runs"] for p in r.get("plans", []) if p.get("window", 0) > 0]
    return summary, (statistics.mean(windows) if windows else 0.0)


def plot(rows, path):
    width, height, left, top = 900, 60 + 26 * len(STEPS) * 2 + 40, 430, 40
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif">',
           '<rect width="100%" height="100%" fill="white"/>',
           '<text x="10" y="20" font-size="13">Ablation: flown length (bar, mean; tick: worst) per row, '
           'paper sensor, dynamic-q</text>']
    lo, hi = 33.0, max(r[2]["length_m"]["worst"] for r in rows) + 1.0
    scale = (width - left - 30) / (hi - lo)
    for k, (world, index, s, _) in enumerate(rows):
        y = top + k * 26
        mean, worst = s["length_m"]["mean"], s["length_m"]["worst"]
        colour = "#4363d8" if world == "indoor" else "#3cb44b"
        svg.append(f'<text x="{left - 6}" y="{y + 14}" font-size="10" text-anchor="end">{world}: {STEPS[index][0].replace("`", "")[:64]}</text>')
        svg.append(f'<rect x="{left}" y="{y + 3}" width="{(mean - lo) * scale:.1f}" height="14" fill="{colour}"/>')
        svg.append(f'<line x1="{left + (worst - lo) * scale:.1f}" y1="{y}" x2="{left + (worst - lo) * scale:.1f}" '
                   f'y2="{y + 20}" stroke="#000"/>')
        svg.append(f'<text x="{left + (mean - lo) * scale + 4:.1f}" y="{y + 14}" font-size="10" fill="#fff">'
                   f'{mean:.2f}</text>' if mean - lo > 4 else "")
    svg.append(f'<text x="{left}" y="{height - 10}" font-size="11">{lo:.0f} m .. {hi:.0f} m</text>')
    svg.append("</svg>")
    with open(path, "w") as out:
        out.write("\n".join(svg) + "\n")


def main():
    if len(sys.argv) not in (4, 5):
        fail(__doc__)
    sim, work, svg = sys.argv[1], sys.argv[2], sys.argv[3]
    seeds = int(sys.argv[4]) if len(sys.argv) == 5 else 100
    os.makedirs(work, exist_ok=True)
    print("| world | row | complete | flown m (mean +- sd) | worst m | plan ms per (re)plan | episodes per plan | mean W |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for world in ("indoor", "outdoor"):
        for index in range(len(STEPS)):
            s, mean_w = run_row(sim, work, world, index, seeds)
            rows.append((world, index, s, mean_w))
            length = s["length_m"]
            print(f"| {world} | {STEPS[index][0]} | {100 * s['successes'] // s['seeds']} % | {length['mean']:.2f} +- "
                  f"{length['sd']:.2f} | {length['worst']:.2f} | {s['plan_ms']['every_plan']['mean']:.2f} "
                  f"| {s['episodes_per_plan']:.0f} | {mean_w:.0f} |", flush=True)
    plot(rows, svg)


if __name__ == "__main__":
    main()
