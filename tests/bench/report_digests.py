#!/usr/bin/env python3
"""Digests of dqp-sim's plan and mission reports over a fixed matrix of runs,
for "this change alters no decision": every report field except times and
sizes, hashed per run.

    report_digests.py DQP_SIM OUT.json [--ignore FIELD ...]
                                                  runs the matrix, writes {run: {digest,
                                                  length_m, min_clearance_m, success,
                                                  ignored}}; --ignore also leaves out
                                                  each report field named FIELD (for a
                                                  change that alters a work count but
                                                  no decision: q_updates)
    report_digests.py --compare A.json B.json     exit 0 when every run agrees,
                                                  else 1 and the runs that differ
    report_digests.py --no-worse A.json B.json    for a change that may alter decisions:
                                                  exit 0 when no run of B fails where A
                                                  succeeded or is longer than A's (1 mm);
                                                  prints every run that differs and how
                                                  its length and clearance moved

Two files compare only when they left out the same fields; a file this
version did not write is refused (exit 2), as is a bad command line.

The matrix: plan on both paper worlds at 1, 0.5 and 0.25 m with every core
planner, recommended and paper mode, two seeds, and dynamic-q's switches;
fly on both worlds at 1 and 0.5 m with both sensors and every core planner;
dynamic-q's refinement switches, ten more seeds, and missions with a noisy
LIDAR, wind, 4 moves, no sweeping, no margin, another speed; the forest and
the office at 1 and 0.5 m.
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import subprocess
import sys
import tempfile

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Fields that measure the machine, not the decisions.
MACHINE_FIELDS = ("_ms", "wall_time", "static_bytes", "bytes", "cpu", "instructions")

PLANNERS = ["dynamic-q", "fixed-q:300", "astar", "astar4", "rrt", "pso"]


def runs():
    out = []
    for world in ("indoor", "outdoor"):
        for res in ("1", "0.5", "0.25"):
            for planner in PLANNERS:
                for mode in ([], ["--paper"]):
                    if mode and res == "0.25":
                        continue  # the paper's step limit fails these plans by design (README)
                    for seed in ("1", "2"):
                        out.append(["plan", "--world", world, "--resolution", res, "--planner", planner, "--seed", seed] + mode)
        for extra in (["--moves", "4"], ["--sweeping", "off"], ["--q-init", "uniform"], ["--tighten", "off"],
                      ["--risk-weight", "1"], ["--robot-radius", "0.3"]):
            out.append(["plan", "--world", world, "--resolution", "0.5", "--planner", "dynamic-q"] + extra)
        for extra in (["--risk-zone", "0.5"], ["--prune-margin", "off"], ["--extra-knots", "off"], ["--spline", "off"],
                      ["--spline-repair", "off"], ["--episode-replay", "off"], ["--risk-discount", "off"]):
            out.append(["plan", "--world", world, "--resolution", "0.5", "--planner", "dynamic-q"] + extra)
        for seed in range(3, 13):
            out.append(["plan", "--world", world, "--resolution", "0.5", "--planner", "dynamic-q", "--seed", str(seed)])
        for res in ("1", "0.5"):
            for sensor in ("lidar", "paper"):
                for planner in ("dynamic-q", "fixed-q:300", "astar", "rrt", "pso"):
                    out.append(["fly", "--world", world, "--resolution", res, "--sensor", sensor, "--planner", planner])
                out.append(["fly", "--world", world, "--resolution", res, "--sensor", sensor, "--planner", "dynamic-q", "--paper"])
        for extra in (["--lidar-noise", "0.3", "--lidar-dropout", "0.2"], ["--wind", "2"], ["--moves", "4"],
                      ["--sweeping", "off"], ["--margin", "0"], ["--speed", "3"]):
            out.append(["fly", "--world", world, "--resolution", "0.5", "--planner", "dynamic-q"] + extra)
    for world in (os.path.join(SOURCE, "tests", "budget", "worlds", "forest-100x100.json"),
                  os.path.join(SOURCE, "tests", "bench", "worlds", "office-3x3.json")):
        for res in ("1", "0.5"):
            for planner in ("dynamic-q", "fixed-q:300", "astar"):
                for seed in ("1", "2"):
                    out.append(["plan", "--world", world, "--resolution", res, "--planner", planner, "--seed", seed])
    return out


def decisions(value, ignored=()):
    """The report without the fields that measure the machine (any key holding
    one of MACHINE_FIELDS) and without the fields named in `ignored`."""
    if isinstance(value, dict):
        return {k: decisions(v, ignored) for k, v in value.items()
                if not any(f in k for f in MACHINE_FIELDS) and k not in ignored}
    if isinstance(value, list):
        return [decisions(v, ignored) for v in value]
    return value


def digest(sim, args, ignored=()):
    """The run's digest and what says how good its path is: the plan's
    trajectory length (a mission's flown length), its least clearance and
    whether it succeeded."""
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, "report.json")
        quiet = ["--quiet"] if args[0] == "fly" else []
        done = subprocess.run([sim] + args + ["--report", report] + quiet, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, timeout=600)
        if not os.path.exists(report):
            return {"digest": f"no report (exit {done.returncode}: {done.stderr.strip()[:200]})", "success": False,
                    "ignored": sorted(ignored)}
        with open(report) as f:
            fields = json.load(f)
    text = json.dumps(decisions(fields, ignored), sort_keys=True)
    fly = args[0] == "fly"
    return {"digest": f"exit {done.returncode} " + hashlib.sha256(text.encode()).hexdigest()[:16],
            "length_m": fields.get("flown_length_m" if fly else "path_length_m"),
            "min_clearance_m": fields.get("min_clearance_m"),
            "success": bool(fields.get("success" if fly else "ok")), "ignored": sorted(ignored)}


def run_matrix(sim, out_path, ignored=()):
    if not os.access(sim, os.X_OK):
        print(f"report_digests.py: {sim} is not an executable dqp-sim", file=sys.stderr)
        return 2
    matrix = runs()
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        futures = {pool.submit(digest, sim, args, ignored): " ".join(args) for args in matrix}
        for n, future in enumerate(concurrent.futures.as_completed(futures), 1):
            results[futures[future]] = future.result()
            if n % 20 == 0 or n == len(matrix):
                print(f"{n} / {len(matrix)} runs", file=sys.stderr)
    with open(out_path, "w") as f:
        json.dump(dict(sorted(results.items())), f, indent=1)
    print(f"{len(results)} digests written to {out_path}")
    return 0


class RefusedFile(Exception):
    pass


def load(path):
    """A file run_matrix wrote: {run: {digest, length_m, min_clearance_m,
    success, ignored}}."""
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        raise RefusedFile(f"{path}: {e}")
    if not isinstance(data, dict) or not data or not all(isinstance(v, dict) and "ignored" in v for v in data.values()):
        raise RefusedFile(f"{path}: not a digest file of this version of report_digests.py (run the matrix again)")
    return data


def load_pair(a_path, b_path):
    a, b = load(a_path), load(b_path)
    ignored = {json.dumps(v["ignored"]) for v in list(a.values()) + list(b.values())}
    if len(ignored) > 1:
        raise RefusedFile(f"{a_path} and {b_path} left out different fields ({', '.join(sorted(ignored))})")
    return a, b


def compare(a_path, b_path):
    a, b = load_pair(a_path, b_path)
    differ = [k for k in sorted(set(a) | set(b)) if (a.get(k) or {}).get("digest") != (b.get(k) or {}).get("digest")]
    for k in differ:
        print(f"differs: {k}: {(a.get(k) or {}).get('digest')} / {(b.get(k) or {}).get('digest')}")
    print(f"{len(a) - len(differ)} of {len(a)} runs agree" + ("" if not differ else f", {len(differ)} differ"))
    return 1 if differ else 0


def no_worse(a_path, b_path):
    """How the runs whose decisions changed moved: length, clearance, success."""
    a, b = load_pair(a_path, b_path)
    if set(a) != set(b):
        print("the two files hold different runs", file=sys.stderr)
        return 2
    worse, shorter, longer, closer, same = [], 0, 0, 0, 0
    for k in sorted(a):
        old, new = a[k], b[k]
        if old["digest"] == new["digest"]:
            same += 1
            continue
        if old["success"] and not new["success"]:
            worse.append(f"fails now: {k}")
            continue
        if not (old["success"] and new["success"]):
            print(f"{k}: success {old['success']} -> {new['success']}")
            continue
        dl = new["length_m"] - old["length_m"]
        dc = new["min_clearance_m"] - old["min_clearance_m"]
        shorter += dl < 0
        longer += dl > 0
        closer += dc < 0
        print(f"{k}: length {old['length_m']:.4f} -> {new['length_m']:.4f} m ({dl:+.4f}), "
              f"clearance {old['min_clearance_m']:.4f} -> {new['min_clearance_m']:.4f} m ({dc:+.4f})")
        if dl > 1e-3:
            worse.append(f"longer by {dl:.4f} m: {k}")
    changed = len(a) - same
    print(f"{same} of {len(a)} runs agree; of the {changed} that differ {shorter} are shorter, {longer} longer, "
          f"{closer} nearer an obstacle")
    for w in worse:
        print(w)
    return 1 if worse else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--compare", nargs=2, metavar=("A", "B"))
    p.add_argument("--no-worse", nargs=2, metavar=("A", "B"))
    p.add_argument("--ignore", action="append", default=[], metavar="FIELD")
    p.add_argument("files", nargs="*", metavar="DQP_SIM OUT.json")
    args = p.parse_args()
    try:
        if args.compare and not (args.no_worse or args.files or args.ignore):
            return compare(*args.compare)
        if args.no_worse and not (args.compare or args.files or args.ignore):
            return no_worse(*args.no_worse)
    except RefusedFile as e:
        print(f"report_digests.py: {e}", file=sys.stderr)
        return 2
    if len(args.files) == 2 and not (args.compare or args.no_worse):
        return run_matrix(args.files[0], args.files[1], tuple(args.ignore))
    p.error("give DQP_SIM OUT.json [--ignore FIELD ...], --compare A B or --no-worse A B")


if __name__ == "__main__":
    sys.exit(main())
