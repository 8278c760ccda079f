#!/usr/bin/env python3
"""docs/results.md from one run: every campaign the page shows, at one commit.

    results.py run DQP_SIM DQP_MICRO WORK_DIR [--quick]   runs what WORK_DIR lacks, then renders
    results.py render WORK_DIR OUT.md [--images DIR]         renders what WORK_DIR holds

`run` keeps each campaign's files in WORK_DIR and skips those already there, so
an interrupted run goes on where it stopped (a campaign is redone only when its
files are deleted). It refuses to mix binaries: every file in WORK_DIR must come
from the same commit. `--quick` runs each campaign on 2 seeds and without the
OMPL peers: a check that the page renders, not a result (the page says so).
The full run takes about an hour on a 2-core machine and should have it to
itself: times are wall clock.

The page's prose is in this file beside the code that fills in its numbers, so
a sentence and the figures it cites change together."""

import argparse
import json
import re
import os
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
import ablation  # noqa: E402  (the rows and the plot)

FOREST = os.path.join(SOURCE, "tests", "budget", "worlds", "forest-100x100.json")
OFFICE = os.path.join(HERE, "worlds", "office-3x3.json")
# Reference lengths (the paper's notes: an any-angle search on a 0.1 m raster, robot radius 0.4 m).
SHORTEST = {"indoor": 34.44, "outdoor": 45.55}
# The paper's own rows (Table "Statistical Analysis"): planner -> (length m, complete %, time s).
PAPER_Q = {
    "indoor": {"fixed-q:150": (36.54, 60, 1.01), "fixed-q:300": (35.46, 100, 0.84), "fixed-q:500": (35.39, 100, 0.93),
               "dynamic-q": (35.37, 100, 0.74)},
    "outdoor": {"fixed-q:800": (47.90, 49, 2.91), "fixed-q:1000": (47.56, 80, 2.77), "fixed-q:1500": (47.09, 100, 2.68),
                "dynamic-q": (47.12, 100, 2.29)},
}
Q_PLANNERS = {w: ",".join(p for p in PAPER_Q[w]) for w in PAPER_Q}
CORE_PLANNERS = "astar,rrt,pso"
OMPL_PLANNERS = "ompl-rrtconnect,ompl-rrtstar,ompl-informed-rrtstar,ompl-bitstar"
COUNTED_OMPL = "ompl-rrtconnect,ompl-rrtstar"  # the anytime peers plan to their limit: no count of their own
KNOWN_MAPS = [("indoor", "indoor"), ("outdoor", "outdoor"), ("forest 100 x 100 m (444 trees)", FOREST),
              ("office 3 x 3 rooms (tests/bench/worlds/office-3x3.json)", OFFICE)]


def fail(message):
    print(f"results.py: {message}", file=sys.stderr)
    sys.exit(2)


# ---------------------------------------------------------------- running

class Run:
    """One results run: where its files go, how many seeds, what it has done."""

    def __init__(self, sim, micro, work, quick):
        self.sim, self.micro, self.work, self.quick = sim, micro, work, quick
        self.seeds = 2 if quick else 100
        self.started = time.time()
        self.ompl = not quick and "ompl-rrtconnect" in subprocess.run(
            [sim, "bench", "--help"], capture_output=True, text=True).stdout

    def path(self, *parts):
        return os.path.join(self.work, *parts)

    def say(self, what):
        minutes = (time.time() - self.started) / 60
        print(f"[{minutes:5.1f} min] {what}", file=sys.stderr, flush=True)

    def bench(self, name, args, svg=False):
        """dqp-sim bench ... --json WORK/name.json, unless that file exists."""
        out = self.path(name + ".json")
        if os.path.exists(out):
            self.say(f"{name}: kept from an earlier run")
            return
        self.say(f"{name}: dqp-sim bench {' '.join(args)}")
        os.makedirs(os.path.dirname(out), exist_ok=True)
        partial = out + ".partial"
        cmd = [self.sim, "bench", "--quiet", "--jobs", "2", "--json", partial] + args
        if svg:
            cmd += ["--svg", self.path(name + ".svg")]
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode not in (0, 1) or not os.path.exists(partial):  # 1: some missions incomplete
            fail(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()[-400:]}")
        os.replace(partial, out)

    def capture(self, name, cmd):
        """A script's Markdown (its stdout) to WORK/name.md, unless that file exists."""
        out = self.path(name + ".md")
        if os.path.exists(out):
            self.say(f"{name}: kept from an earlier run")
            return
        self.say(f"{name}: {' '.join(os.path.basename(c) for c in cmd[:2])} ...")
        os.makedirs(os.path.dirname(out), exist_ok=True)
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            fail(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()[-400:]}")
        with open(out + ".partial", "w") as f:
            f.write(done.stdout)
        os.replace(out + ".partial", out)


def run_paper_mode(r):
    for world in ("indoor", "outdoor"):
        r.bench(f"paper_mode/{world}", ["--mode", "fly", "--world", world, "--sensor", "paper", "--paper", "--resolution",
                                        "1", "--reps", str(r.seeds), "--planners", Q_PLANNERS[world]])


def run_ablation(r):
    seeds = str(r.seeds)
    r.capture("ablation/table", [sys.executable, os.path.join(HERE, "ablation.py"), r.sim, r.path("ablation"),
                                 r.path("ablation", "ablation.svg"), seeds])


def campaign_planners(r, world, counted):
    ompl = (COUNTED_OMPL if counted else OMPL_PLANNERS) if r.ompl else ""
    return ",".join(p for p in (CORE_PLANNERS, Q_PLANNERS[world], ompl) if p)


def run_reproduction(r):
    for world in ("indoor", "outdoor"):
        for sensor in ("paper", "lidar"):
            base = ["--mode", "fly", "--world", world, "--sensor", sensor]
            r.bench(f"campaign/{world}-{sensor}", base + ["--reps", str(r.seeds), "--planners",
                                                          campaign_planners(r, world, False)], svg=True)
    for world in ("indoor", "outdoor"):
        for sensor in ("paper", "lidar"):
            if r.quick and (world, sensor) != ("indoor", "paper"):
                continue  # valgrind is slow: the quick run counts one campaign
            planners = "astar,dynamic-q" if r.quick else campaign_planners(r, world, True)
            r.bench(f"instructions/{world}-{sensor}", ["--mode", "fly", "--world", world, "--sensor", sensor, "--reps",
                                                       "1", "--instructions", "1", "--planners", planners])


def run_known_maps(r):
    for _, world in KNOWN_MAPS:
        for resolution in ("1", "0.5"):
            stem = os.path.splitext(os.path.basename(world))[0]
            r.bench(f"known_maps/{stem}-{resolution}", ["--mode", "plan", "--world", world, "--resolution", resolution,
                                                        "--reps", str(r.seeds), "--planners", "astar,dynamic-q"])


EFFICIENCY_ROWS = [(mode, world, resolution) for mode in ("recommended", "paper")
                   for world in ("indoor", "outdoor") for resolution in ("1", "0.5")]


def run_efficiency(r):
    for mode, world, resolution in EFFICIENCY_ROWS:
        seeds = r.seeds if mode == "recommended" or r.quick else 20  # paper mode's checkpoints retrain thousands
        args = ["--mode", "plan", "--world", world, "--resolution", resolution, "--reps", str(seeds), "--planners",
                "dynamic-q", "--efficiency"] + (["--paper"] if mode == "paper" else [])
        r.bench(f"efficiency/{mode}-{world}-{resolution}", args)


def run_micro(r):
    out = r.path("micro.json")
    if os.path.exists(out):
        r.say("micro: kept from an earlier run")
        return
    r.say("micro: dqp-micro")
    repetitions = ["--benchmark_min_time=0.01", "--benchmark_repetitions=1"] if r.quick else [
        "--benchmark_repetitions=5"]
    done = subprocess.run([r.micro, "--benchmark_format=json", f"--benchmark_out={out}.partial"] + repetitions,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        fail(f"dqp-micro: exit {done.returncode}: {done.stderr.strip()[-400:]}")
    os.replace(out + ".partial", out)


def run_spline(r):
    r.capture("spline/table", [sys.executable, os.path.join(HERE, "spline_study.py"), r.sim, "--reps", str(r.seeds)])


# Among movers: each built-in world with movers beside its static world,
# plain replanning and with the reflex, the same seeds.
MOVER_WORLDS = [("indoor-people", "indoor"), ("outdoor-drones", "outdoor")]
REFLEX = {"plain": "0", "reflex": "-1"}


def run_movers(r):
    for pair in MOVER_WORLDS:
        for world in pair:
            for label, gap in REFLEX.items():
                r.bench(f"movers/{world}-{label}", ["--mode", "fly", "--world", world, "--resolution", "0.5", "--reps",
                                                    str(r.seeds), "--planners", "dynamic-q,astar", "--reflex-gap", gap])


CAMPAIGNS = [run_paper_mode, run_ablation, run_reproduction, run_known_maps, run_efficiency, run_micro, run_spline,
             run_movers]


def run(a):
    for tool in (a.sim, a.micro):
        if not os.access(tool, os.X_OK):
            fail(f"{tool}: not an executable")
    os.makedirs(a.work, exist_ok=True)
    marker = os.path.join(a.work, "run.json")
    meta = json.load(open(marker)) if os.path.exists(marker) else {}
    if meta and meta.get("quick") != a.quick:
        fail(f"{a.work} holds a {'quick' if meta['quick'] else 'full'} run: give another WORK_DIR")
    r = Run(a.sim, a.micro, a.work, a.quick)
    if not a.quick and not r.ompl:
        fail(f"{a.sim} has no OMPL peers: build it with OMPL (./dqp bench builds it so) or give --quick")
    meta.setdefault("started", time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))
    meta["quick"] = a.quick
    for campaign in CAMPAIGNS:
        campaign(r)
        check_one_commit(a.work)
    meta["seconds"] = meta.get("seconds", 0) + round(time.time() - r.started)
    with open(marker, "w") as f:
        json.dump(meta, f, indent=1)
    r.say("every campaign done")


# ---------------------------------------------------------------- reading

def load(work, name):
    path = os.path.join(work, name + ".json")
    if not os.path.exists(path):
        fail(f"{path}: missing (run `results.py run` first)")
    with open(path) as f:
        return json.load(f)


def by_planner(doc):
    return {s["planner"]: s for s in doc["planners"]}


def bench_files(work):
    for folder, _, files in os.walk(work):
        for name in files:
            if name.endswith(".json") and name not in ("run.json", "micro.json"):
                yield os.path.join(folder, name)


def check_one_commit(work):
    """Every bench file of the run from one binary; returns its commit."""
    commits = {}
    for path in bench_files(work):
        with open(path) as f:
            commits.setdefault(json.load(f).get("commit", "unknown"), path)
    if len(commits) > 1:
        fail(f"{work} mixes binaries: " + ", ".join(f"{c} ({p})" for c, p in commits.items()) +
             ": delete the older campaigns' files and run again")
    return next(iter(commits), "unknown")


def complete(s):
    return 100.0 * s["successes"] / max(1, s["seeds"])


def plan_mean(s):
    return s["plan_ms"]["every_plan"]["mean"]


def runs_ok(s):
    return [run for run in s["runs"] if run["exit_code"] == 0]


def pct(a, b):
    return 100.0 * (a - b) / b


# ---------------------------------------------------------------- tables

def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def mission_row(s):
    L, P, any_ok = s["length_m"], s["plan_ms"]["every_plan"], s["successes"] > 0
    mib = lambda v: f"{v:.2f}"
    return [f"`{s['planner']}`", f"{complete(s):.0f} %", f"{L['mean']:.2f} +- {L['sd']:.2f}" if any_ok else "-",
            f"{L['worst']:.2f}" if any_ok else "-", f"{P['mean']:.2f} +- {P['sd']:.2f}", f"{P['best']:.2f}",
            f"{s['replans_mean']:.1f}", f"{s['episodes_per_plan']:.0f}",
            f"{s['plan_cpu_ms']['mean']:.2f}" if "plan_cpu_ms" in s else "-",
            f"{s['min_clearance_m']:.2f}" if any_ok else "-",
            mib(s["planner_static_bytes"] / 1048576) if "planner_static_bytes" in s else "-",
            mib(s["peak_rss_kb"] / 1024) if "peak_rss_kb" in s else "-"]


MISSION_HEADER = ["planner", "complete", "flown m (mean +- sd)", "worst m", "plan ms per (re)plan (mean +- sd)",
                  "best ms", "replans", "episodes per plan", "CPU ms per plan", "min clearance m", "planner + map MiB",
                  "peak RSS MiB"]


def mission_table(doc):
    return table(MISSION_HEADER, [mission_row(s) for s in doc["planners"]])


# ---------------------------------------------------------------- the page

def machine(work):
    """The machine the run's bench files name (dqp-sim bench records it)."""
    m = load(work, "paper_mode/indoor").get("machine", {})
    return f"{m.get('cpu', 'unknown CPU')}, {m.get('cores', '?')} cores, {m.get('kernel', 'unknown kernel')}"


def header(work, meta, commit):
    quick = ("\n\n**A quick run (2 seeds a row, no OMPL peers): it shows that the page renders, not what dqp "
             "does.**\n\n") if meta["quick"] else ". "
    return f"""# Results

Measured at `{commit[:12]}`: one run of `tests/bench/results.py` (started {meta['started']},
{meta['seconds'] / 60:.0f} min, {machine(work)}, `host-release` build){quick}Regenerate the page with

```
python3 tests/bench/results.py run build/host-release/sim_host/dqp-sim build/host-release/tests/bench/dqp-micro WORK
python3 tests/bench/results.py render WORK docs/results.md --images docs/img
```

Lengths, completeness and episodes are deterministic for a seed (the OMPL
peers' anytime planners excepted: they run to a time limit). Times are wall
clock on whatever machine ran the page, comparable within this page and not
across machines; CPU is the planner thread's CPU time; instructions per plan
are counted by callgrind, which no load or clock changes (docs/budgets.md
holds the budgets built on them). Reference lengths, from the paper's notes
(an independent any-angle search on a 0.1 m raster, robot radius 0.4 m):
indoor (2,2)->(25,18) **{SHORTEST['indoor']} m**, outdoor (2,2)->(36,32)
**{SHORTEST['outdoor']} m**. "Complete" for a mission is the goal reached
with no collision against the truth (clearance at least the robot radius);
for a plan, a trajectory at least the robot radius from the truth.
`--sensor paper` reveals every obstacle in line of sight with no range limit,
as the paper's framework does; `lidar` is the 10 m, 360-beam LIDAR
(docs/mission.md)."""


def paper_mode_section(work):
    parts = ["""## The paper's claim under the paper's method

Paper mode (`--paper`: the paper's Q-learning and refinement, nothing else
but the spline's check; docs/q-learning.md) at the paper's 1 m cells with
the paper's sensor, the paper's episode settings beside dynamic iterations,
one mission per seed (`bench --mode fly --sensor paper --paper --resolution 1`)."""]
    for world in ("indoor", "outdoor"):
        doc = load(work, f"paper_mode/{world}")
        parts.append(f"{world.capitalize()}, {doc['planners'][0]['seeds']} seeds:\n\n" + mission_table(doc))
        parts.append(paper_mode_findings(world, by_planner(doc)))
    return "\n\n".join(parts)


def paper_mode_findings(world, s):
    dyn = s["dynamic-q"]
    paper_len = PAPER_Q[world]["dynamic-q"][0]
    fixed = [p for p in PAPER_Q[world] if p != "dynamic-q"]
    completeness = ", ".join(f"`{p}` {complete(s[p]):.0f} % (the paper {PAPER_Q[world][p][1]} %)" for p in fixed)
    slower = [p for p in fixed if plan_mean(s[p]) <= plan_mean(dyn)]
    speed = ("below every fixed setting's" if not slower else
             "not below " + ", ".join(f"`{p}`'s ({plan_mean(s[p]):.2f} ms)" for p in slower))
    return (f"- dynamic-q flies {dyn['length_m']['mean']:.2f} m ({pct(dyn['length_m']['mean'], paper_len):+.1f} % on the "
            f"paper's {paper_len} m), {complete(dyn):.0f} % complete (the paper 100 %), "
            f"{dyn['episodes_per_plan']:.0f} episodes a plan.\n"
            f"- The fixed settings: {completeness}.\n"
            f"- dynamic-q's plan time, {plan_mean(dyn):.2f} ms per (re)plan, is {speed} (the paper: the quickest Q "
            f"setting, {PAPER_Q[world]['dynamic-q'][2]} s).")


def ablation_section(work):
    with open(os.path.join(work, "ablation", "table.md")) as f:
        rows = f.read().strip()
    return f"""## Ablation: from the paper's method to the recommended mode

dynamic-q missions with the paper's sensor, one row per setting, each row
adding one change to the row above (`tests/bench/ablation.py`, which runs
`bench --mode fly` per row). The first row is `--paper --resolution 1`;
"recommended mode, 1 m" is the default with `--resolution 1`, so it also adds
what no switch names (W x 0.2, the tie-break toward the goal, the
best-episode fallback, three plan attempts, the pruning's risk cost and
look-ahead, the step cap); the last row is the default. Plot: [flown length
per row](img/ablation.svg).

{rows}

{ablation_findings(work)}"""


def ablation_findings(work):
    lines = []
    for world in ("indoor", "outdoor"):
        rows = [json.load(open(os.path.join(work, "ablation", f"{world}-{k}.json")))["planners"][0]
                for k in range(len(ablation.STEPS))]
        steps = [(ablation.STEPS[k][0].replace("`", ""), rows[k - 1], rows[k]) for k in range(1, len(rows))]
        by_length = min(steps, key=lambda t: t[2]["length_m"]["mean"] - t[1]["length_m"]["mean"])
        by_time = min(steps, key=lambda t: plan_mean(t[2]) / max(1e-9, plan_mean(t[1])))
        lines.append(f"- {world.capitalize()}: the change that shortens the flight most is \"{by_length[0]}\" "
                     f"({by_length[1]['length_m']['mean']:.2f} -> {by_length[2]['length_m']['mean']:.2f} m); the one "
                     f"that saves most plan time is \"{by_time[0]}\" ({plan_mean(by_time[1]):.2f} -> "
                     f"{plan_mean(by_time[2]):.2f} ms); from the first row to the last: "
                     f"{rows[0]['length_m']['mean']:.2f} -> {rows[-1]['length_m']['mean']:.2f} m, "
                     f"{plan_mean(rows[0]):.2f} -> {plan_mean(rows[-1]):.2f} ms, {complete(rows[0]):.0f} -> "
                     f"{complete(rows[-1]):.0f} % complete.")
    return "\n".join(lines)


def known_map_row(label, resolution, astar, dyn):
    a_len = astar["runs"][0]["path_length_m"] if runs_ok(astar) else float("nan")
    ok = runs_ok(dyn)
    lengths = [run["path_length_m"] for run in ok]
    windows = [run["window"] for run in ok]
    over = sum(1 for v in lengths if v > a_len * 1.02)
    worst = max(lengths) if lengths else float("nan")
    return [label, resolution, f"{a_len:.2f}", f"{astar['plan_ms']['median']:.2f}",
            f"{len(ok)} / {dyn['seeds']}", f"{statistics.mean(lengths):.2f}, {worst:.2f}" if lengths else "-",
            f"{pct(worst, a_len):+.2f} %", f"{over} of {dyn['seeds']}", f"{dyn['episodes_per_plan']:.0f}",
            f"{statistics.mean(windows):.0f}" if windows else "-", f"{dyn['plan_ms']['median']:.2f}",
            str(sum(1 for run in ok if run["from_best_episode"])), f"{dyn['min_clearance_m']:.2f}"]


def known_maps_section(work):
    rows = []
    for label, world in KNOWN_MAPS:
        stem = os.path.splitext(os.path.basename(world))[0]
        for resolution in ("1", "0.5"):
            s = by_planner(load(work, f"known_maps/{stem}-{resolution}"))
            rows.append(known_map_row(label, resolution, s["astar"], s["dynamic-q"]))
    header_cells = ["world", "cell m", "A* m", "A* ms (median)", "dynamic-q complete", "dynamic-q m (mean, worst)",
                    "worst vs A*", "seeds over A* + 2 %", "episodes (mean)", "W (mean)", "dynamic-q ms (median)",
                    "best-episode paths", "min clearance m"]
    return f"""## Known maps: dynamic-q against A*

Plans of a map known from the start (`bench --mode plan --planners astar,dynamic-q`),
the recommended mode, one plan per seed, each in a process of its own. The
office has 3 x 3 rooms of 10 m joined by 2 m doorways at staggered
positions, so many routes through the doors are about as long as each other;
the forest is 100 x 100 m with 444 trees at the paper's outdoor density
(tests/budget/worlds/forest-100x100.json). A* is deterministic: one length.
"Best-episode paths" are plans whose greedy walk still looped when the
window W stopped training and that returned the best training episode
instead (loops cut out; docs/dynamic-iterations.md).

{table(header_cells, rows)}"""


def instructions_table(work, quick):
    campaigns = [(w, s) for w in ("indoor", "outdoor") for s in ("paper", "lidar")]
    counted = {}
    for world, sensor in campaigns:
        path = os.path.join(work, "instructions", f"{world}-{sensor}.json")
        if os.path.exists(path) or not quick:
            for p, s in by_planner(load(work, f"instructions/{world}-{sensor}")).items():
                counted.setdefault(p, {})[(world, sensor)] = s
    rows = []
    for planner, cells in counted.items():
        row = [f"`{planner}`"]
        for key in campaigns:
            s = cells.get(key)
            c = s.get("instructions_per_plan") if s else None
            mark = "*" if c and c["runs_counted_elsewhere"] else ""
            row.append(f"{c['mean'] / 1e6:.1f} +- {c['sd'] / 1e6:.1f}{mark} ({c['plans']} plans; CPU "
                       f"{s['plan_cpu_ms']['mean']:.2f} ms)" if c else ("-" if s else ""))
        rows.append(row)
    return table(["planner"] + [f"{w}, {'paper sensor' if s == 'paper' else '10 m LIDAR'}" for w, s in campaigns], rows)


def paper_table(work, world):
    counted = os.path.join(work, "instructions", f"{world}-paper.json")
    cmd = [sys.executable, os.path.join(HERE, "paper_table.py"), world, os.path.join(work, "campaign", f"{world}-paper.json")]
    done = subprocess.run(cmd + (["--instructions", counted] if os.path.exists(counted) else []),
                          capture_output=True, text=True)
    if done.returncode != 0:
        fail(f"paper_table.py {world}: {done.stderr.strip()}")
    return done.stdout.strip()


SENSOR_NAMES = {"paper": "the paper's sensor", "lidar": "the 10 m LIDAR"}


def reproduction_section(work, quick):
    docs = {(w, s): load(work, f"campaign/{w}-{s}") for w in ("indoor", "outdoor") for s in ("paper", "lidar")}
    seeds = docs[("indoor", "paper")]["planners"][0]["seeds"]
    parts = [f"""## The paper's experiment, reproduced

Every planner on both worlds with both sensors, {seeds} missions each (seeds
from 1), 0.5 m cells, 2 m/s, the recommended Q-learning mode, each mission
in a process of its own (`bench --mode fly --world W --sensor S`); the
instructions per plan counted under callgrind on seed 1 (`bench
--instructions 1`). The OMPL peers plan on the same map with the same exact
clearance test and the same refinement, 50 ms per plan, the RRT family with
the paper's 5 m steering distance. Columns: plan ms per (re)plan, mean +- sd
over every plan of every mission, best the quickest plan; CPU the planner
thread's CPU per plan; peak RSS of the run's whole dqp-sim process (only
the OMPL peers' heap adds to what every dqp planner shares); planner + map
the fixed storage of one plan (for OMPL the object only: its trees are on
the heap). The paper's memory (MB) and CPU (MHz) are psutil readings of its
laptop, not comparable one to one."""]
    for world in ("indoor", "outdoor"):
        parts.append(f"### {world.capitalize()}, the paper's sensor, beside the paper's table\n\n" + paper_table(work, world))
    parts.append(reproduction_findings(docs))
    parts.append("""### Instructions per plan (callgrind)

`bench --instructions K` runs each planner's first K seeds again under
callgrind with the same command line and counts inside every plan job
(`dqp::run_plan_job`; a retried plan's attempts are one job), checking that
the run under valgrind flew the same mission (a count from one that did not
is marked `*`). RRTConnect stops at its first solution, so its limit is
raised 100x for the count; RRT*, Informed RRT* and BIT* plan until their
limit whatever the machine, so they have no count ("-"). M instructions per
plan, mean +- sd over the plans of the mission, and the CPU ms per plan of
the same mission timed natively beside it.

""" + instructions_table(work, quick))
    parts.append("### Every column")
    for (world, sensor), doc in docs.items():
        parts.append(f"{world.capitalize()}, {SENSOR_NAMES[sensor]} ([every run and plan](img/campaign-{world}-{sensor}.svg)):"
                     f"\n\n" + mission_table(doc))
    return "\n\n".join(parts)


def reproduction_findings(docs):
    lines = ["### What the campaign shows\n"]
    for world in ("indoor", "outdoor"):
        s = by_planner(docs[(world, "paper")])
        near = sorted((p for p in s if s[p]["successes"] and s[p]["length_m"]["mean"] <= SHORTEST[world] * 1.03),
                      key=lambda p: s[p]["length_m"]["mean"])
        lines.append(f"- **Distance, {world}, the paper's sensor**: within 3 % of the {SHORTEST[world]} m shortest: " +
                     (", ".join(f"`{p}` {s[p]['length_m']['mean']:.2f}" for p in near) or "none") + "; beyond: " +
                     (", ".join(f"`{p}` {s[p]['length_m']['mean']:.2f}" for p in s if p not in near and s[p]["successes"])
                      or "none") + ".")
    for (world, sensor), doc in docs.items():
        s = by_planner(doc)
        dyn = plan_mean(s["dynamic-q"])
        fixed = [p for p in PAPER_Q[world] if p != "dynamic-q" and p in s]
        below = all(dyn < plan_mean(s[p]) for p in fixed)
        lines.append(f"- **Time, {world}, {SENSOR_NAMES[sensor]}**: dynamic-q {dyn:.2f} ms per (re)plan, "
                     f"{'below' if below else 'not below'} every fixed setting (" +
                     ", ".join(f"`{p}` {plan_mean(s[p]):.2f}" for p in fixed) + f"); A* {plan_mean(s['astar']):.2f} ms; "
                     "complete below 100 %: " + (", ".join(f"`{p}` {complete(s[p]):.0f} %" for p in s
                                                          if complete(s[p]) < 100) or "none") + ".")
    lines.append("- In the paper, dynamic-Q has the lowest mean time indoors and is beaten only by RRT outdoors. "
                 "Compiled, an A* expansion costs about what one training step does and A* needs far fewer: what the "
                 "paper timed in Python was dominated by the interpreter's per-step cost, which a graph search and a "
                 "learner pay alike. Between the Q-learners the paper's finding is the line above.")
    return "\n".join(lines)


def efficiency_section(work):
    rows = []
    for mode, world, resolution in EFFICIENCY_ROWS:
        s = load(work, f"efficiency/{mode}-{world}-{resolution}")["planners"][0]
        e = s.get("iteration_efficiency")  # absent when no plan found a path
        ok = runs_ok(s)
        windows = [run["window"] for run in ok]
        measured = [f"{e['enough_mean']:.1f}", f"{e['mean']:.2f}", f"{e['best']:.2f} / {e['worst']:.2f}",
                    e["runs_without_greedy_path"]] if e else ["-"] * 4
        rows.append([world, f"{resolution} m", mode, f"{len(ok)} / {s['seeds']}",
                     f"{statistics.mean(windows):.0f}" if windows else "-", f"{s['episodes_per_plan']:.0f}"] + measured +
                    [f"{s['length_m']['mean']:.2f}" if ok else "-"])
    return f"""## Iteration efficiency

Known-map plans, each retrained with checkpoints on its seed (`bench --mode
plan --planners dynamic-q --efficiency`): episodes used / the fewest after
which the greedy path is, and stays, collision-free and within 5 % of its
final length (docs/dynamic-iterations.md). Paper mode's rows take 20 seeds:
its checkpoints retrain thousands of episodes. A plan that finds no path
within the planner's caps (episodes, steps) counts as incomplete and has no
efficiency. A run whose greedy walk still
loops when W stops training has no such count (it returns its best
training episode); the efficiency is over the others.

{table(["world", "cells", "Q mode", "complete", "W (mean)", "episodes used (mean)", "enough (mean)",
        "efficiency used / enough (mean)", "best / worst", "runs without a greedy path", "length m"], rows)}

{efficiency_failures(work)}"""


def efficiency_failures(work):
    """Why the plans of a row that failed did: their statuses, most common first."""
    lines = []
    for mode, world, resolution in EFFICIENCY_ROWS:
        s = load(work, f"efficiency/{mode}-{world}-{resolution}")["planners"][0]
        failed = [run.get("status", "refused") for run in s["runs"] if run["exit_code"] != 0]
        if failed:
            why = ", ".join(f"{failed.count(v)} {v}" for v in sorted(set(failed), key=failed.count, reverse=True))
            lines.append(f"- {world} at {resolution} m, {mode} mode: {len(failed)} of {s['seeds']} plans failed ({why}).")
    return "\n".join(lines) or "- Every plan found a path."


MICRO_ROWS = [  # benchmark name prefix, what it is, its rate counters (name, unit)
    ("q_training/indoor_1m_paper", "Q training, indoor 1 m, paper mode, 300 episodes, cold",
     [("q_training_steps", "training steps/s")]),
    ("q_training/indoor_1m_recommended", "Q training, indoor 1 m, recommended mode",
     [("q_training_steps", "training steps/s"), ("q_updates", "updates/s (with the replay's and sweeps' backups)")]),
    ("q_training/outdoor_05m_recommended", "Q training, outdoor 0.5 m, recommended mode",
     [("q_training_steps", "training steps/s"), ("q_updates", "updates/s")]),
    ("cold_plan/indoor_1m", "cold dynamic-q plan (training, greedy path, refinement), indoor 1 m", [("episodes", "episodes")]),
    ("cold_plan/outdoor_1m", "cold dynamic-q plan, outdoor 1 m", [("episodes", "episodes")]),
    ("astar/indoor_05m", "A*, indoor 0.5 m", [("astar_expansions", "expansions/s")]),
    ("astar/outdoor_025m", "A*, outdoor 0.25 m", [("astar_expansions", "expansions/s")]),
    ("segment_checks/indoor_05m", "segment check (0.5-5 m, robot radius, exact sub-cells), indoor 0.5 m",
     [("segment_checks", "checks/s")]),
    ("segment_checks/outdoor_05m", "segment check, outdoor 0.5 m", [("segment_checks", "checks/s")]),
    ("refine/indoor_05m", "refinement (pruning, spline, checks) of A*'s path, indoor 0.5 m", [("refine_paths", "paths/s")]),
    ("refine/outdoor_05m", "refinement of A*'s path, outdoor 0.5 m", [("refine_paths", "paths/s")]),
    ("scan_update/indoor_05m", "360-beam 10 m scan into an unknown map (rays, sub-cells, layers), indoor 0.5 m",
     [("scans", "scans/s")]),
    ("scan_update/outdoor_05m", "360-beam 10 m scan, outdoor 0.5 m", [("scans", "scans/s")]),
]


def si(value):
    for scale, prefix in ((1e9, " G "), (1e6, " M "), (1e3, " k ")):
        if value >= scale:
            return f"{value / scale:.1f}{prefix}"
    return f"{value:.1f} "


def duration(value, unit):
    """A benchmark's time per call in the largest unit that keeps it above 1."""
    seconds = value * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[unit]
    for scale, name in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us")):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {name}"
    return f"{seconds / 1e-9:.3g} ns"


def micro_section(work):
    with open(os.path.join(work, "micro.json")) as f:
        doc = json.load(f)
    # The median of the repetitions where there are several, else the one run.
    chosen = {}
    for b in doc["benchmarks"]:
        name = b["run_name"]
        if b.get("aggregate_name") == "median" or (b.get("run_type") == "iteration" and name not in chosen):
            chosen[name] = b
    rows = []
    for prefix, label, counters in MICRO_ROWS:
        b = chosen.get(prefix)
        if b is None:
            fail(f"micro.json has no benchmark {prefix}: MICRO_ROWS and tests/bench/micro.cpp disagree")
        rate = "; ".join(f"{b[c]:.0f} {unit}" if c == "episodes" else f"{si(b[c])}{unit}" for c, unit in counters)
        rows.append([label, duration(b["real_time"], b["time_unit"]), rate])
    repetitions = doc["benchmarks"][0].get("repetitions", 1)
    return f"""## Microbenchmarks

The core's inner loops under Google Benchmark (`./dqp bench --micro`,
tests/bench/micro.cpp; one core), the median of {repetitions} repetitions.

{table(["benchmark", "per call", "rate"], rows)}"""


def spline_section(work):
    with open(os.path.join(work, "spline", "table.md")) as f:
        rows = f.read().strip()
    return f"""## The paper's spline study

Known maps at 1 m cells as Plannie's (`tests/bench/spline_study.py`). The
paper's maps are not published: the small world is ours
(tests/bench/worlds/spline-small-18x15.json: four round obstacles and a
wall stub, (1.5, 1.5) to (16.5, 13.5)), the large one the 100 x 100 m
forest. "Spline alone" is a cubic spline through control points an
optimiser places, which is what Plannie's PSO is (5 control points, 20
particles, 30 iterations, the paper's coefficients), one plan per seed; A*
is deterministic, its times the median of 20 runs. The paper's "A* with
spline" is shorter than its A* because its A* row is the grid path; a
spline through the pruned nodes is never shorter than the pruned polyline,
and where a piece strays too close to an obstacle the verification keeps
the polyline (the paper does not verify its spline).

{rows}"""


def movers_section(work):
    rows = []
    for pair in MOVER_WORLDS:
        for world in pair:
            for label in REFLEX:
                for st in load(work, f"movers/{world}-{label}")["planners"]:
                    movers = st.get("mover_collisions", {"uav_fault": 0, "mover_fault": 0})
                    shown = st["successes"] > 0
                    rows.append([f"`{world}`", f"`{st['planner']}`", label, f"{complete(st):.0f} %",
                                 movers["uav_fault"] if world != pair[1] else "-",
                                 movers["mover_fault"] if world != pair[1] else "-", st["collisions"],
                                 f"{st['length_m']['mean']:.1f}" if shown else "-",
                                 f"{st['mission_s']['mean']:.1f}" if shown else "-"])
    header_row = ["world", "planner", "replanning", "goal, none of the UAV's doing", "contacts: the UAV's",
                  "contacts: a mover's", "static collisions", "flown m (mean)", "mission s (mean)"]
    return f"""## Among movers

`dqp-sim bench --mode fly --resolution 0.5`, the built-in worlds with movers
(docs/maps.md, "Moving obstacles": walkers at 1.4 m/s indoors, aircraft at
3 m/s in the forest) beside the same worlds without them, plain replanning
(`--reflex-gap 0`, the default) and with the node's reflex (`--reflex-gap
-1`: brake, yield, get out of the way; docs/mission.md), the same seeds.
A mission succeeds when it reaches the goal with no static collision and no
contact of the UAV's doing (it moved toward the mover at more than 0.1
m/s); contacts are counted over all missions, once each.

{table(header_row, rows)}"""


def render(a):
    meta_path = os.path.join(a.work, "run.json")
    if not os.path.exists(meta_path):
        fail(f"{meta_path}: missing: the run is not finished (`results.py run` again goes on where it stopped)")
    with open(meta_path) as f:
        meta = json.load(f)
    commit = check_one_commit(a.work)
    sections = [header(a.work, meta, commit), paper_mode_section(a.work), ablation_section(a.work),
                known_maps_section(a.work), reproduction_section(a.work, meta["quick"]), efficiency_section(a.work),
                micro_section(a.work), spline_section(a.work), movers_section(a.work),
                "Older measurements, which this page supersedes: docs/history/results-earlier.md."]
    page = "\n\n".join(sections) + "\n"
    for number, line in enumerate(page.splitlines(), 1):
        if re.search(r"\b(nan|inf)\b", line) and "paper: " not in line and "| inf |" not in line:
            fail(f"line {number} of the page has a figure that is not a number: {line[:120]}")
    with open(a.out + ".partial", "w") as f:
        f.write(page)
    os.replace(a.out + ".partial", a.out)
    if a.images:
        shutil.copyfile(os.path.join(a.work, "ablation", "ablation.svg"), os.path.join(a.images, "ablation.svg"))
        for w in ("indoor", "outdoor"):
            for s in ("paper", "lidar"):
                shutil.copyfile(os.path.join(a.work, "campaign", f"{w}-{s}.svg"),
                                os.path.join(a.images, f"campaign-{w}-{s}.svg"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run what WORK_DIR lacks")
    r.add_argument("sim")
    r.add_argument("micro")
    r.add_argument("work")
    r.add_argument("--quick", action="store_true", help="2 seeds, no OMPL peers: checks the page, measures nothing")
    g = sub.add_parser("render", help="write the page from WORK_DIR")
    g.add_argument("work")
    g.add_argument("out")
    g.add_argument("--images", help="copy the page's pictures into this folder")
    a = p.parse_args()
    if a.command == "run":
        run(a)
    else:
        render(a)


if __name__ == "__main__":
    main()
