#!/usr/bin/env python3
"""The paper's results table (Table "Statistical Analysis": unknown worlds, 100
runs per planner) with dqp's campaign beside it, row by row.

Reads `dqp-sim bench --mode fly --json` files of one world (several files,
for example one run per planner group, are merged by planner name) and prints
Markdown: the paper's columns (its figures, copied from the paper's notes; the
outdoor dynamic-Q CPU is the paper's 451.17, not NOTES' 413.7), then ours from
the same missions: complete %, flown m mean +- sd, plan ms per (re)plan mean
+- sd and best, the planner thread's CPU ms per plan, the instructions per
plan (callgrind, from a `bench --instructions K` JSON given with
--instructions: the first K seeds; "-" for the anytime OMPL peers, which plan
until their time limit), peak RSS of a run's process, the planner's and map's
bytes.

usage: paper_table.py indoor|outdoor CAMPAIGN.json [MORE.json ...] [--instructions COUNTED.json]"""
import json
import sys

# planner in dqp -> (paper's name, distance, avg time s, best s, memory MB, CPU MHz, complete %)
PAPER = {
    "indoor": {
        "astar": ("A*", "35.22 +- 0", "0.80 +- 0.06", "0.12", "0.98", "685.6", "100"),
        "rrt": ("RRT", "35.35 +- 1.02", "0.96 +- 0.22", "0.42", "1.01", "504.4", "65"),
        "pso": ("PSO", "48.49 +- 11.43", "1.50 +- 1.81", "0.18", "4.43", "244.9", "31"),
        "fixed-q:150": ("Q 150", "36.54 +- 0.85", "1.01 +- 0.10", "0.75", "1.09", "520.1", "60"),
        "fixed-q:300": ("Q 300", "35.46 +- 1.26", "0.84 +- 0.22", "0.21", "1.03", "448.7", "100"),
        "fixed-q:500": ("Q 500", "35.39 +- 1.22", "0.93 +- 0.25", "0.13", "0.98", "439.7", "100"),
        "dynamic-q": ("Q dynamic", "35.37 +- 1.17", "0.74 +- 0.17", "0.08", "1.01", "413.7", "100"),
    },
    "outdoor": {
        "astar": ("A*", "45.67 +- 0", "0.96 +- 0.42", "0.03", "2.26", "656.1", "100"),
        "rrt": ("RRT", "48.34 +- 1.74", "0.20 +- 0.09", "0.11", "2.26", "401.7", "71"),
        "pso": ("PSO", "51.06 +- 7.09", "3.09 +- 3.61", "0.32", "2.20", "400.8", "71"),
        "fixed-q:800": ("Q 800", "47.90 +- 0.18", "2.91 +- 0.18", "2.61", "3.48", "305.7", "49"),
        "fixed-q:1000": ("Q 1000", "47.56 +- 1.08", "2.77 +- 1.30", "1.03", "1.13", "520.9", "80"),
        "fixed-q:1500": ("Q 1500", "47.09 +- 1.45", "2.68 +- 1.10", "0.63", "1.06", "646.9", "100"),
        "dynamic-q": ("Q dynamic", "47.12 +- 1.42", "2.29 +- 1.14", "0.31", "1.22", "451.17", "100"),
    },
}


def main():
    if len(sys.argv) < 3 or sys.argv[1] not in PAPER:
        sys.exit(__doc__)
    world = sys.argv[1]
    args = sys.argv[2:]
    counted = {}  # planner -> instructions_per_plan, from the --instructions file
    if "--instructions" in args:
        at = args.index("--instructions")
        if at + 1 >= len(args):
            sys.exit(__doc__)
        with open(args[at + 1]) as f:
            doc = json.load(f)
        for s in doc.get("planners", [doc]):
            if "instructions_per_plan" in s:
                counted[s["planner"]] = s["instructions_per_plan"]
        del args[at:at + 2]
    ours = {}
    for path in args:
        with open(path) as f:
            doc = json.load(f)
        for s in doc.get("planners", [doc]):
            ours[s["planner"]] = s
    print("| planner | paper: distance m | paper: time s (mean +- sd) | paper: best s | paper: memory MB | paper: CPU MHz "
          "| paper: complete % | ours: complete % | ours: flown m (mean +- sd) | ours: plan ms (mean +- sd) | ours: best ms "
          "| ours: CPU ms per plan |" + (" ours: M instructions per plan |" if counted else "") +
          " ours: peak RSS MB | ours: planner + map MB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if counted else ""))
    names = list(PAPER[world]) + sorted(p for p in ours if p not in PAPER[world])
    for name in names:
        paper = PAPER[world].get(name, (name,) + ("",) * 6)
        row = [f"{paper[0]} (`{name}`)" if name in PAPER[world] else f"`{name}`"] + list(paper[1:])
        s = ours.get(name)
        if s is None:
            row += ["not run"] + [""] * (7 if counted else 6)
        else:
            n = max(1, s["seeds"])
            L, P = s["length_m"], s["plan_ms"]["every_plan"]
            row += [f"{100.0 * s['successes'] / n:.0f}",
                    f"{L['mean']:.2f} +- {L['sd']:.2f}" if s["successes"] else "-",
                    f"{P['mean']:.2f} +- {P['sd']:.2f}", f"{P['best']:.2f}",
                    f"{s['plan_cpu_ms']['mean']:.2f}" if "plan_cpu_ms" in s else "-"]
            if counted:
                c = counted.get(name)
                row += [f"{c['mean'] / 1e6:.2f}" if c else "-"]
            row += [
                    f"{s['peak_rss_kb'] / 1024:.1f}" if "peak_rss_kb" in s else "-",
                    f"{s['planner_static_bytes'] / 1e6:.1f}" if "planner_static_bytes" in s else "-"]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
