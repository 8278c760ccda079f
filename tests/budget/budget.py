#!/usr/bin/env python3
"""The per-board memory and timing budgets: measure each figure, compare it
with the limit in the board file, say so in one line.

  budget.py check NAME --build-info B [--limit L]   one budget; exit 1 when over
  budget.py prove NAME --build-info B               the check, run with its limit
                                                    below the actual value, must fail
  budget.py table --build-info B [--json OUT]       every budget of the board
  budget.py instructions --sim DQP_SIM --out F      callgrind over the reference
                                                    scenarios (one dump per plan, and
                                                    one per scan of the node loop)

B is the build tree's budget/build-info.json (written by CMake): the board
file, the binaries, the object folders and the tools of that tree's
toolchain. docs/budgets.md explains every budget. Only the standard library.
"""
import argparse
import concurrent.futures
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile

# ---------------------------------------------------------------- board file


def read_board(path):
    entries = {}
    with open(path) as f:
        for number, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            m = re.match(r"^([a-z0-9_.]+)\s*=\s*(.+)$", line)
            if not m:
                sys.exit(f"{path}:{number}: not 'key = value': {line}")
            entries[m.group(1)] = m.group(2).strip()
    return entries


def number(text, where="--limit"):
    try:
        return float(text) if re.search(r"[.eE]|nan|inf", text, re.I) else int(text)
    except ValueError:
        sys.exit(f"{where} = {text}: not a number")


# ------------------------------------------------------------- measurements
# Each returns (actual, unit, detail): actual a number, detail a short text.


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def static_ram(info):
    """Allocated, writable sections of the linked dqp-node: .data, .bss and
    their kin (.tbss, .data.rel.ro, .got, .init_array...)."""
    out = run([info["readelf"], "-SW", info["node"]])
    if out.returncode != 0:
        sys.exit(f"readelf failed on {info['node']}: {out.stderr.strip()}")
    total, parts = 0, {}
    for line in out.stdout.splitlines():
        m = re.match(r"^\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)\s+[0-9a-f]+\s+([A-Z]*)", line)
        if m and "W" in m.group(3) and "A" in m.group(3):
            size = int(m.group(2), 16)
            total += size
            parts[m.group(1)] = size
    if not parts:
        sys.exit(f"no writable section found in {info['node']}: readelf output not understood")
    main = ", ".join(f"{k} {v}" for k, v in sorted(parts.items(), key=lambda kv: -kv[1])[:3])
    return total, "bytes", f"{main} (all writable sections)"


def glibc_version(text, where):
    """'2.27' as 2027: versions compare as numbers (2.4 is older than 2.27)."""
    m = re.fullmatch(r"\s*(\d+)\.(\d+)\s*", str(text))
    if not m:
        sys.exit(f"{where}: '{text}' is not a glibc version (major.minor, e.g. 2.27)")
    return int(m.group(1)) * 1000 + int(m.group(2))


def is_dynamic(info, path):
    out = run([info["readelf"], "-lW", path])
    if out.returncode != 0:
        sys.exit(f"readelf failed on {path}: {out.stderr.strip()}")
    return "Requesting program interpreter" in out.stdout


def bundle_programs(info):
    """The ELF programs of the board's deployment bundle (info["bundle"], a
    .tar.gz; none for a board without one), unpacked into a temporary folder:
    [(name in the archive, path)] and the folder to remove."""
    if not info.get("bundle"):
        return [], None
    if not os.path.isfile(info["bundle"]):
        sys.exit(f"no bundle {info['bundle']}: build the board's dqp-bundle target")
    folder = tempfile.mkdtemp(prefix="dqp-bundle-")
    programs = []
    with tarfile.open(info["bundle"]) as archive:
        for member in archive.getmembers():
            if not member.isfile():
                continue
            data = archive.extractfile(member).read()
            if data[:4] == b"\x7fELF":
                path = os.path.join(folder, f"{len(programs)}-{os.path.basename(member.name)}")
                with open(path, "wb") as f:
                    f.write(data)
                programs.append((member.name, path))
    return programs, folder


def glibc_needed(info, path):
    """(newest GLIBC_x.y version the ELF needs as a number, the symbols of
    that version); (0, []) for a static program or one with no versioned
    glibc symbol."""
    if not is_dynamic(info, path):
        return 0, []
    out = run([info["readelf"], "-VW", path])
    if out.returncode != 0:
        sys.exit(f"readelf -V failed on {path}: {out.stderr.strip()}")
    versions = sorted({glibc_version(f"{a}.{b}", path) for a, b in re.findall(r"Name: GLIBC_(\d+)\.(\d+)", out.stdout)})
    if not versions:
        return 0, []
    newest = versions[-1]
    tag = f"GLIBC_{newest // 1000}.{newest % 1000}"
    symbols = run([info["objdump"], "-T", path]).stdout.splitlines()
    return newest, sorted({line.split()[-1] for line in symbols if re.search(rf"\b{tag}\b", line)})


def glibc_newest(info):
    """The newest GLIBC_x.y symbol version that dqp-node and every program of
    the board's bundle need from the board's C library; 0 where all are
    static."""
    programs, folder = bundle_programs(info)
    try:
        worst, worst_name, worst_symbols, dynamic = 0, "", [], []
        for name, path in [("dqp-node", info["node"])] + programs:
            newest, symbols = glibc_needed(info, path)
            if is_dynamic(info, path):
                dynamic.append(name)
            if newest > worst:
                worst, worst_name, worst_symbols = newest, name, symbols
    finally:
        if folder:
            shutil.rmtree(folder)
    count = f"{len(programs)} program{'s' if len(programs) != 1 else ''}"
    checked = f"dqp-node and the bundle's {count}" if info.get("bundle") else "dqp-node"
    if not dynamic:
        return 0, "glibc", f"{checked}: all statically linked, needing no C library of the board's"
    if worst == 0:
        return 0, "glibc", f"{checked}: dynamically linked ({', '.join(dynamic)}), with no versioned glibc symbol"
    return worst, "glibc", f"{checked}: the newest needed by {worst_name}: {', '.join(worst_symbols[:5]) or '?'}"


def memory_report(info):
    cmd = info["emulator"] + [info["node"], "--memory"]
    out = run(cmd)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def object_size(item):
    def measure(info):
        report = memory_report(info)
        if item not in report["bytes"]:
            sys.exit(f"dqp-node --memory has no item '{item}'")
        return report["bytes"][item], "bytes", f"sizeof, from dqp-node --memory ({report['board']})"

    return measure


def stack_files(info, ext):
    files = []
    for folder in info["stack_dirs"]:
        files += glob.glob(os.path.join(folder, "**", "*" + ext), recursive=True)
    if not files:
        sys.exit(f"no *{ext} files under {info['stack_dirs']}: is the tree built with GCC (-fstack-usage)?")
    return files


def largest_frame(info):
    worst, where, dynamic = 0, "", []
    for path in stack_files(info, ".su"):
        with open(path) as f:
            for line in f:
                parts = line.rstrip("\n").split("\t")
                if len(parts) != 3:
                    continue
                size, kind = int(parts[1]), parts[2]
                if "dynamic" in kind and "bounded" not in kind:
                    dynamic.append(parts[0])
                if size > worst:
                    worst, where = size, parts[0]
    if dynamic:
        return float("inf"), "bytes", f"unbounded (dynamic) frames: {', '.join(dynamic[:3])}"
    return worst, "bytes", f"in {where}"


def read_call_graph(info):
    """Nodes (title -> frame bytes, label) and edges from GCC's -fcallgraph-info=su."""
    frames, labels, edges = {}, {}, {}
    node_re = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge_re = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for path in stack_files(info, ".ci"):
        with open(path) as f:
            for line in f:
                m = node_re.match(line)
                if m:
                    title, label = m.group(1), m.group(2)
                    # A file-local function is titled "file:name": keep the name.
                    name = title.split(":")[-1] if ":" in title and not title.startswith("_Z") else title
                    size = re.search(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)", label)
                    if size:
                        frames[name] = int(size.group(1))
                        labels[name] = label.split("\\n")[0]
                    continue
                m = edge_re.match(line)
                if m:
                    src = m.group(1).split(":")[-1] if not m.group(1).startswith("_Z") else m.group(1)
                    dst = m.group(2).split(":")[-1] if not m.group(2).startswith("_Z") else m.group(2)
                    edges.setdefault(src, set()).add(dst)
    return frames, labels, edges


def deepest_path(info, roots):
    """Worst-case stack depth from the roots: frame sizes summed along the
    deepest call path of the compiler's call graph. An indirect (virtual)
    call counts as the deepest of the virtual functions in the graph that the
    linked dqp-node has in its vtables (the implementations it can call);
    functions outside the graph (libc, libm, libstdc++) count 0 and are named."""
    frames, labels, edges = read_call_graph(info)
    in_node = vtable_functions(info["readelf"], info["nm"], info["node"])
    virtuals = [f for f, label in labels.items() if label.startswith("virtual ") and f in in_node]
    memo, outside, on_path = {}, set(), []

    def depth(fn):
        if fn in memo:
            return memo[fn]
        if fn in on_path:
            cycle = " -> ".join(labels.get(f, f) for f in on_path[on_path.index(fn):] + [fn])
            raise RecursionError(f"recursion, no bound: {cycle}")
        if fn == "__indirect_call":
            # Each call site is one placeholder: the deepest implementation
            # not already on this path (a virtual reaching itself again would
            # need the same object to call back into itself).
            best = (0, [])
            for v in virtuals:
                if v not in on_path:
                    d, path = depth(v)
                    if d > best[0]:
                        best = (d, [v] + path)
            return best
        if fn not in frames:
            outside.add(fn)
            return 0, []
        on_path.append(fn)
        best = (0, [])
        for callee in edges.get(fn, ()):
            d, path = depth(callee)
            if d > best[0]:
                best = (d, [callee] + path)
        on_path.pop()
        memo[fn] = (frames[fn] + best[0], best[1])
        return memo[fn]

    found = [r for r in frames if any(r.startswith(p) for p in roots)]
    if not found:
        sys.exit(f"no root {roots} in the call graph")
    try:
        results = [(depth(r), r) for r in found]
    except RecursionError as e:
        return float("inf"), "bytes", str(e)
    (worst, path), root = max(results)
    chain = [root] + path
    shown = " > ".join("::".join(short_name(f).split("::")[-2:]) for f in chain if f != "__indirect_call")
    libs = sorted(o for o in outside if not o.startswith("_Z"))
    return worst, "bytes", f"{len(chain)} calls: {shown}; not seen: {', '.join(libs[:6])}{'...' if len(libs) > 6 else ''}"


def stack_path(roots):
    return lambda info: deepest_path(info, roots)


FORBIDDEN = re.compile(
    r"^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|memalign|valloc|pvalloc|strdup|strndup|"
    r"_Znw\w*|_Zna\w*|_Zdl\w*|_Zda\w*|__cxa_allocate_exception|__cxa_throw|__cxa_rethrow|_ZSt\d+__throw_\w+)$"
)


def forbidden(symbol):
    return FORBIDDEN.match(symbol.split("@")[0]) is not None  # versioned: malloc@GLIBC_2.2.5


def heap_symbol_refs(nm, files, dynamic=False):
    """Allocator and exception symbols that objects or archives (nm -u), or a
    linked program's dynamic imports (nm -D -u), reference."""
    refs = []
    for path in files:
        out = run([nm, "-D", "-u", path] if dynamic else [nm, "-u", path])
        if out.returncode != 0:
            sys.exit(f"{nm} failed on {path}: {out.stderr.strip()}")
        member = os.path.basename(path)
        for line in out.stdout.splitlines():
            line = line.strip()
            if line.endswith(":"):
                member = line[:-1]
                continue
            sym = line.split()[-1] if line else ""
            if sym and forbidden(sym):
                refs.append(f"{member}: {demangle(sym.split('@')[0])}{'@' + sym.split('@', 1)[1] if '@' in sym else ''}")
    return sorted(set(refs))


_demangled = {}


def demangle(sym):
    if sym not in _demangled:
        out = run(["c++filt", sym])
        _demangled[sym] = out.stdout.strip() if out.returncode == 0 else sym
    return _demangled[sym]


def heap_symbols(info):
    """The onboard objects (core, hal's onboard backends, the flight loop),
    dqp-node's own objects, and the linked dqp-node's imports (a static
    dqp-node holds the C library's allocator itself: its objects say what
    it calls), whose start-up is as allocation-free as its flight."""
    objects = info["onboard_archives"] + info["node_objects"]
    dynamic = is_dynamic(info, info["node"])
    refs = heap_symbol_refs(info["nm"], objects)
    if dynamic:
        refs += heap_symbol_refs(info["nm"], [info["node"]], dynamic=True)
    names = ", ".join(os.path.basename(a) for a in objects + [info["node"]])
    if refs:
        return len(refs), "references", "; ".join(refs[:4])
    if not dynamic:
        return 0, "references", f"none in {names} (statically linked: its objects checked)"
    imports = len([l for l in run([info["nm"], "-D", "-u", info["node"]]).stdout.splitlines() if l.strip()])
    return 0, "references", f"none in {names} (the ELF's {imports} imports)"


# An implementation dqp-node links but never flies with: InlineExecutor,
# the node loop's default executor (the simulator's in-process plans); the
# node gives it the planner thread. Counting it would also make a false
# cycle: InlineExecutor::start runs the plan job itself.
NOT_IN_FLIGHT = re.compile(r"\bInlineExecutor::")


def vtable_functions(readelf, nm, elf):
    """Mangled names of the functions in the dqp:: vtables of a linked ELF
    (read from its RELATIVE relocations), less NOT_IN_FLIGHT: what an
    indirect call of the node in flight can reach."""
    vtables, by_address = [], {}
    for line in run([nm, "-S", "--defined-only", elf]).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3].startswith("_ZTVN3dqp"):
            vtables.append((int(parts[0], 16), int(parts[1], 16)))
        if len(parts) >= 3 and parts[-2] in "tTwW":
            by_address[int(parts[0], 16)] = parts[-1]
    targets = set()
    for line in run([readelf, "-rW", elf]).stdout.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[2].endswith("_RELATIVE"):
            offset, addend = int(parts[0], 16), int(parts[-1], 16)
            if any(lo <= offset < lo + size for lo, size in vtables) and addend in by_address:
                targets.add(by_address[addend])
    return {t for t in targets if not NOT_IN_FLIGHT.search(demangle(t))}


def short_name(mangled):
    """A demangled name without its parameter list, for call chains."""
    name = demangle(mangled.replace("@plt", ""))
    depth, cut = 0, len(name)
    for i, ch in enumerate(name):  # the first '(' at template depth 0 that is not "(anonymous namespace)"
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth -= 1
        elif ch == "(" and depth == 0 and not name.startswith("(anonymous", i):
            cut = i
            break
    return name[:cut]


def heap_runtime(info):
    """Allocations inside the watched spans of two missions, each under the
    malloc interposer: the node loop over the loopback CAN port with the
    planner thread (a unit test of this board's build, under qemu-user for
    aarch64), and, where this tree has the simulator, an in-process dqp-sim
    mission."""
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("loopback node mission", info["unit_tests"] + ["--gtest_filter=" + info["heap_test"]])]
        if info.get("sim"):
            cases.append(("in-process mission", [info["sim"], "fly", "--world", "indoor", "--quiet"]))
        for name, cmd in cases:
            report = os.path.join(tmp, "heap.json")
            env = dict(os.environ)
            full = list(cmd)
            if info["emulator"]:
                full = info["emulator"] + ["-E", "LD_PRELOAD=" + info["heap_counter"], "-E", "DQP_HEAP_REPORT=" + report] + full
            else:
                env.update(LD_PRELOAD=info["heap_counter"], DQP_HEAP_REPORT=report)
            out = run(full, env=env)
            if out.returncode != 0:
                sys.exit(f"{name}: {' '.join(full)} failed ({out.returncode}): {(out.stdout + out.stderr).strip()[-300:]}")
            if not os.path.exists(report):
                sys.exit(f"{name}: the interposer wrote no report (was it preloaded?)")
            with open(report) as f:
                r = json.load(f)
            if r["watched_spans"] == 0:
                sys.exit(f"{name}: no watched span: the heap watch marks did not reach the interposer")
            runs.append((name, r))
    total = sum(r["allocations_in_spans"] for _, r in runs)
    detail = "; ".join(
        f"{name}: {r['allocations_in_spans']} in {r['watched_spans']} spans"
        + (f" (first from {r['first_caller']})" if r["allocations_in_spans"] else f", {r['allocations_outside']} at start-up/exit")
        for name, r in runs
    )
    return total, "allocations", detail


# Reference scenarios of the timing budget: one in-process mission each
# ("fly": every replan counted), or one plan on the known map ("plan", the
# whole world known at once: what a replan costs once the map is complete),
# the planner's defaults (dynamic-q), seed 1. Instructions are counted on the
# host's x86_64 build (valgrind has no aarch64-on-x86 mode).
SCENARIOS = {
    "indoor_1m": ("fly", ["--world", "indoor", "--resolution", "1"]),
    "outdoor_1m": ("fly", ["--world", "outdoor", "--resolution", "1"]),
    "indoor_1m_known": ("plan", ["--world", "indoor", "--resolution", "1"]),
    "outdoor_1m_known": ("plan", ["--world", "outdoor", "--resolution", "1"]),
    "indoor_0.5m": ("fly", ["--world", "indoor", "--resolution", "0.5"]),
    "outdoor_0.5m": ("fly", ["--world", "outdoor", "--resolution", "0.5"]),
    "forest100_0.5m": ("fly", ["--world", "@SOURCE@/tests/budget/worlds/forest-100x100.json", "--resolution", "0.5"]),
    # Among movers, with the reflex: the map frees cells, holds for passages
    # and the reflex asks for replans from where it let the vehicle go.
    "indoor_people_0.5m": ("fly", ["--world", "indoor-people", "--resolution", "0.5", "--reflex-gap", "-1"]),
    "outdoor_drones_0.5m": ("fly", ["--world", "outdoor-drones", "--resolution", "0.5", "--reflex-gap", "-1"]),
}
PLAN_FUNCTION = "dqp::run_plan_job(dqp::PlanJob&)"  # a mission's plan jobs
# The node loop's handling of its inputs (a scan into the map, mostly), less
# the plans an input starts (in-process they run inline; on a board, on the
# planner thread): collected inside the first only, with a dump before and
# after each plan to leave the plans out.
INPUT_FUNCTION = "dqp::NodeLoop::take(dqp::NodeInput const&)"
SCAN_FUNCTION = "dqp::Mission::on_scan(dqp::Scan const&)"  # one dump per scan: the states between ride along
LOOP_STEP_SCENARIOS = ["indoor_0.5m", "outdoor_0.5m", "forest100_0.5m", "indoor_people_0.5m"]
KNOWN_MAP_FUNCTION = "dqp::plan_path(*"  # dqp-sim plan's one plan (run_plan_job calls it too)
# The refinement every planner's path goes through (pruning, tightening,
# spline, verification), on A*'s path of the known map: the path dqp-micro's
# refine/ benchmarks refine.
REFINE_FUNCTION = "dqp::PathRefiner::refine(*"
REFINE_SCENARIOS = {
    "indoor_0.5m_known": ["--world", "indoor", "--resolution", "0.5", "--planner", "astar"],
    "outdoor_0.5m_known": ["--world", "outdoor", "--resolution", "0.5", "--planner", "astar"],
}
# Q-learning's update loop: instructions inside QPlanner::train (episodes,
# repeats, replay, sweeps, settle) per Q-value it computed (the plan's
# q_updates), on the known map, in paper mode and in the recommended mode.
TRAIN_FUNCTION = "void dqp::QPlanner::train<*"
UPDATE_SCENARIOS = {
    "paper_indoor_1m_known": ["--world", "indoor", "--resolution", "1", "--paper"],
    "indoor_0.5m_known": ["--world", "indoor", "--resolution", "0.5"],
}


def dump_summary(path):
    """A callgrind dump's instruction count and what triggered it."""
    with open(path) as f:
        text = f.read()
    m = re.search(r"^summary: (\d+)", text, re.M)
    trigger = re.search(r"^desc: Trigger: (.*)$", text, re.M)
    return int(m.group(1)) if m else 0, trigger.group(1) if trigger else ""


def plan_counts(counted):
    """The counts of the dumps (dump_summary's) that counted anything."""
    return [n for n, _ in counted if n > 0]


def loop_step_counts(counted):
    """One count per scan: what was collected up to a dump after the scan,
    less the dumps that end with a plan."""
    counts, pending = [], 0
    for n, trigger in counted:
        if trigger == f"--dump-after={PLAN_FUNCTION}":
            continue  # the plan itself
        pending += n
        if trigger == f"--dump-after={SCAN_FUNCTION}":
            counts.append(pending)
            pending = 0
    return counts


def callgrind_run(sim, command, args, counting):
    """`dqp-sim COMMAND ARGS --seed 1` under callgrind with `counting` (its
    collection options): the dumps (in order) of the run, its exit code and
    stderr, and its report (JSON)."""
    with tempfile.TemporaryDirectory() as work:
        report = os.path.join(work, "out.json")
        quiet = ["--quiet"] if command == "fly" else []
        cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", *counting, f"--callgrind-out-file={work}/cg.%p",
               os.path.abspath(sim), command, *args, "--seed", "1", *quiet, "--report", report]
        out = run(cmd, cwd=work)
        # With --dump-after a file per dump (cg.PID.K, in order; cg.PID holds
        # what is left at the exit); without, the one count in cg.PID.
        dumps = sorted(glob.glob(f"{work}/cg.*.*"), key=lambda p: int(p.rsplit(".", 1)[1])) or glob.glob(f"{work}/cg.*")
        counted = [dump_summary(p) for p in dumps]
        result = {}
        if os.path.exists(report):
            with open(report) as f:
                result = json.load(f)
    return counted, out, result, " ".join(cmd)


def count_plan_instructions(sim, source, name, loop_steps=False):
    command, scenario_args = SCENARIOS[name]
    args = [a.replace("@SOURCE@", source) for a in scenario_args]
    if loop_steps:
        counting = [f"--toggle-collect={INPUT_FUNCTION}", f"--dump-before={PLAN_FUNCTION}",
                    f"--dump-after={PLAN_FUNCTION}", f"--dump-after={SCAN_FUNCTION}"]
    elif command == "fly":
        counting = [f"--toggle-collect={PLAN_FUNCTION}", f"--dump-after={PLAN_FUNCTION}"]
    else:
        counting = [f"--toggle-collect={KNOWN_MAP_FUNCTION}"]  # one plan: the whole count
    counted, out, result, cmd = callgrind_run(sim, command, args, counting)
    if out.returncode not in (0, 1):  # 1: the mission failed, its plans still count
        sys.exit(f"{name}: {cmd} failed: {out.stderr.strip()[-400:]}")
    counts = loop_step_counts(counted) if loop_steps else plan_counts(counted)
    if not counts:
        sys.exit(f"{name}: callgrind counted no {'scan' if loop_steps else 'plan'}")
    if command == "fly":
        outcome = result.get("end_reason") or ("goal reached" if result.get("reached_goal") else "?")
        length = result.get("flown_length_m")
    else:
        outcome = "planned on the known map" if result.get("ok") else f"no path: {result.get('status')}"
        length = result.get("path_length_m")
    return {("scans" if loop_steps else "plans"): len(counts), "mean": sum(counts) / len(counts), "max": max(counts), "each": counts,
            "outcome": outcome, "length_m": length, "command": f"dqp-sim {command} " + " ".join(scenario_args)}


def count_inside_known_map_plan(sim, name, args, function):
    """The instructions inside `function` in one `dqp-sim plan ARGS`, and the plan's report."""
    counted, out, result, cmd = callgrind_run(sim, "plan", args, [f"--toggle-collect={function}"])
    counts = plan_counts(counted)
    if out.returncode != 0 or len(counts) != 1:
        sys.exit(f"{name}: {cmd}: exit {out.returncode}, {len(counts)} counts: {out.stderr.strip()[-400:]}")
    return counts[0], result


def count_refine_instructions(sim, name):
    args = REFINE_SCENARIOS[name]
    count, result = count_inside_known_map_plan(sim, name, args, REFINE_FUNCTION)
    return {"refinements": 1, "mean": count, "max": count, "length_m": result.get("path_length_m"),
            "command": "dqp-sim plan " + " ".join(args)}


def count_update_instructions(sim, name):
    args = UPDATE_SCENARIOS[name]
    count, result = count_inside_known_map_plan(sim, name, args, TRAIN_FUNCTION)
    updates = result.get("q_updates", 0)
    if updates <= 0:
        sys.exit(f"{name}: dqp-sim plan {' '.join(args)} reported {updates} Q-updates")
    return {"instructions": count, "q_updates": updates, "per_update": count / updates,
            "command": "dqp-sim plan " + " ".join(args)}


# The planning workload whose instruction count is compared across
# instruction sets: dqp-digest with the missions' planner.
DIGEST_WORKLOAD = ["6", "dynamic-q"]


def counted_instructions(plugin, board, program, args):
    """Instructions of `program ARGS` on its own instruction set, under
    qemu-user's instruction counter (tests/budget/qemu_insn_count.c)."""
    if not os.path.exists(program):
        sys.exit(f"no {os.path.basename(program)} for {board} at {program}: build that board first (./dqp build {board})")
    with open(program, "rb") as f:
        machine = f.read(20)[18]  # e_machine: 62 x86-64, 183 aarch64
    qemu = {62: ["qemu-x86_64"], 183: ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"]}.get(machine)
    if qemu is None:
        sys.exit(f"{program}: neither x86-64 nor aarch64")
    out = run(qemu + ["-plugin", plugin, program] + args)
    m = re.search(r"^instructions (\d+)$", out.stderr, re.M)
    if out.returncode != 0 or not m:
        sys.exit(f"{' '.join(qemu)} -plugin {plugin} {program}: {out.stderr.strip()[-300:]}")
    return int(m.group(1)), "aarch64" if machine == 183 else "x86_64"


def digest_instructions(plugin, board, digest):
    """Instructions of dqp-digest's dynamic-q plans."""
    return counted_instructions(plugin, board, digest, DIGEST_WORKLOAD)


# Frames dqp-mac-cost seals and verifies: a multiple of its six messages.
MAC_FRAMES = 600


def mac_cost(plugin, board, program):
    """Instructions to seal and verify one authenticated frame on the board's
    instruction set: dqp-mac-cost with MAC_FRAMES frames less with none."""
    frames, isa = counted_instructions(plugin, board, program, [str(MAC_FRAMES)])
    none, _ = counted_instructions(plugin, board, program, ["0"])
    return {"per_frame": (frames - none) / MAC_FRAMES, "frames": MAC_FRAMES, "isa": isa}


def instructions_main(args):
    names = args.scenario or list(SCENARIOS)
    results = {}
    factors = {}
    digests = dict(d.split("=", 1) for d in args.digest or [])
    if digests and "host" not in digests:
        sys.exit("--digest host=PATH is the reference of every other board's ratio")
    if digests:
        reference, _ = digest_instructions(args.plugin, "host", digests["host"])
        for board, path in digests.items():
            count, isa = digest_instructions(args.plugin, board, path)
            factors[board] = {"factor": count / reference, "instructions": count, "isa": isa}
            print(f"{board}: dqp-digest {' '.join(DIGEST_WORKLOAD)}: {count / 1e6:.1f} M {isa} instructions, "
                  f"{count / reference:.3f} x the host's", file=sys.stderr)
    mac = {}
    for item in args.mac_cost or []:
        board, path = item.split("=", 1)
        mac[board] = mac_cost(args.plugin, board, path)
        print(f"{board}: sealing and verifying one frame: {mac[board]['per_frame']:.0f} {mac[board]['isa']} instructions",
              file=sys.stderr)
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        futures = {pool.submit(count_plan_instructions, args.sim, args.source, n): n for n in names}
        steps = {pool.submit(count_plan_instructions, args.sim, args.source, n, True): n
                 for n in LOOP_STEP_SCENARIOS if n in names}
        for fut in concurrent.futures.as_completed(futures):
            n = futures[fut]
            results[n] = fut.result()
            r = results[n]
            print(f"{n}: {r['plans']} plans, mean {r['mean'] / 1e6:.1f} M, worst {r['max'] / 1e6:.1f} M instructions ({r['outcome']})",
                  file=sys.stderr)
        refinements = {n: pool.submit(count_refine_instructions, args.sim, n) for n in REFINE_SCENARIOS}
        updates = {n: pool.submit(count_update_instructions, args.sim, n) for n in UPDATE_SCENARIOS}
        loop_steps = {}
        for fut in concurrent.futures.as_completed(steps):
            n = steps[fut]
            loop_steps[n] = r = fut.result()
            print(f"{n}: node loop, {r['scans']} scans, mean {r['mean'] / 1e6:.2f} M, worst {r['max'] / 1e6:.2f} M instructions",
                  file=sys.stderr)
    with open(args.out, "w") as f:
        json.dump({"isa": "x86_64", "plan_function": PLAN_FUNCTION, "isa_factors": factors, "mac_cost": mac,
                   "digest_workload": "dqp-digest " + " ".join(DIGEST_WORKLOAD), "scenarios": results,
                   "loop_step_functions": [INPUT_FUNCTION, f"less {PLAN_FUNCTION}", f"a dump after each {SCAN_FUNCTION}"],
                   "loop_steps": loop_steps, "refine_function": REFINE_FUNCTION,
                   "refinements": {n: fut.result() for n, fut in refinements.items()},
                   "train_function": TRAIN_FUNCTION,
                   "updates": {n: fut.result() for n, fut in updates.items()}}, f, indent=1)
        f.write("\n")


def counted_on_board(info, section, scenario):
    """The scenario's counts of the instructions file's `section`, the
    board's instruction ratio and its instructions per millisecond."""
    path = info["instructions"]
    if not os.path.exists(path):
        sys.exit(f"no instruction counts at {path}: run the host-release budget tests first (./dqp budget host)")
    with open(path) as f:
        counts = json.load(f)
    if scenario not in counts.get(section, {}):
        sys.exit(f"{path} has no {section} of scenario {scenario}")
    factor = counts.get("isa_factors", {}).get(info["board"], {}).get("factor")
    if factor is None:
        sys.exit(f"{path} has no instruction ratio for {info['board']}: build that board, then ./dqp budget host")
    board = info["board_entries"]
    per_ms = float(board["cpu_mhz"]) * 1e3 * float(board["ipc"])  # instructions per millisecond
    return counts[section][scenario], factor, per_ms


def replan_time(scenario):
    """Estimated worst replan on the board: callgrind's x86_64 instructions
    of the scenario's worst plan, times the board's measured instruction
    ratio (aarch64 per x86_64 on the same planning work), over the board's
    clock times its assumed instructions per cycle."""
    def measure(info):
        r, factor, per_ms = counted_on_board(info, "scenarios", scenario)
        board = info["board_entries"]
        worst, mean = r["max"] * factor, r["mean"] * factor
        deadline = float(board["plan_deadline_ms"])
        isa = "x86_64" if factor == 1.0 else f"x86_64 x {factor:.3f} (this board's ratio)"
        return worst / per_ms, "ms", (
            f"worst {worst / 1e6:.1f} M instructions, mean {mean / 1e6:.1f} M = {mean / per_ms:.1f} ms over "
            f"{r['plans']} plans ({isa}) at {board['cpu_mhz']} MHz x {board['ipc']} IPC; the deadline {deadline:g} ms "
            f"is {deadline * per_ms / 1e6:.0f} M instructions; {r['outcome']}")

    return measure


def loop_step_time(scenario):
    """Estimated worst step of the node loop on the board: the instructions
    it takes for one scan (the map update, the reflex, the replan trigger),
    converted as a replan's are. The setpoint due behind it is that late."""
    def measure(info):
        r, factor, per_ms = counted_on_board(info, "loop_steps", scenario)
        board = info["board_entries"]
        worst, mean = r["max"] * factor, r["mean"] * factor
        isa = "x86_64" if factor == 1.0 else f"x86_64 x {factor:.3f} (this board's ratio)"
        return worst / per_ms, "ms", (
            f"worst {worst / 1e6:.2f} M instructions, mean {mean / 1e6:.2f} M = {mean / per_ms:.2f} ms over "
            f"{r['scans']} scans ({isa}) at {board['cpu_mhz']} MHz x {board['ipc']} IPC")

    return measure


def refine_time(scenario):
    """Estimated refinement of the scenario's path on the board: callgrind's
    x86_64 instructions inside PathRefiner::refine, converted as a replan's."""
    def measure(info):
        r, factor, per_ms = counted_on_board(info, "refinements", scenario)
        board = info["board_entries"]
        isa = "x86_64" if factor == 1.0 else f"x86_64 x {factor:.3f} (this board's ratio)"
        return r["max"] * factor / per_ms, "ms", (
            f"{r['max'] * factor / 1e6:.2f} M instructions ({isa}) at {board['cpu_mhz']} MHz x {board['ipc']} IPC; "
            f"{r['command']}")

    return measure


def update_instructions(scenario):
    """x86_64 instructions per Q-value update of the scenario's plan: callgrind's
    count inside QPlanner::train over the plan's q_updates (the host's ISA,
    measured, not converted: the update loop is not the workload the board
    ratios are measured on)."""
    def measure(info):
        r, _, _ = counted_on_board(info, "updates", scenario)
        return r["per_update"], "instructions", (
            f"{r['instructions'] / 1e6:.2f} M x86_64 instructions inside QPlanner::train for "
            f"{r['q_updates']} Q-updates; {r['command']}")

    return measure


def mac_instructions(info):
    """Instructions to seal and verify one frame on this board's instruction
    set (dqp-mac-cost, counted by the host-release budget tests)."""
    path = info["instructions"]
    if not os.path.exists(path):
        sys.exit(f"no instruction counts at {path}: run the host-release budget tests first (./dqp budget host)")
    with open(path) as f:
        r = json.load(f).get("mac_cost", {}).get(info["board"])
    if r is None:
        sys.exit(f"{path} has no MAC cost for {info['board']}: build that board, then ./dqp budget host")
    per_ms = float(info["board_entries"]["cpu_mhz"]) * 1e3 * float(info["board_entries"]["ipc"])
    return r["per_frame"], "instructions", (
        f"{r['isa']}, seal + verify, mean of the six authenticated messages over {r['frames']} frames; "
        f"{1e3 * r['per_frame'] / per_ms:.1f} us a frame at the board's clock and IPC")


# ------------------------------------------------------------ the budgets


def budgets(entries):
    """Every budget the board file names, with its measurement."""
    table = {
        "static_ram_bytes": static_ram,
        "stack.largest_frame": largest_frame,
        "stack.plan_path": stack_path(["_ZN3dqp3hal10PlanThread5entryEPv", "_ZN3dqp12run_plan_job"]),
        "stack.node_loop_path": stack_path(["_ZN3dqp4node15run_flight_loop"]),
        "heap.symbols": heap_symbols,
        "heap.allocations_after_startup": heap_runtime,
        "mac.instructions_per_frame": mac_instructions,
        "glibc.newest_symbol": glibc_newest,
    }
    out = {}
    for key in entries:
        if not key.startswith("budget."):
            continue
        name = key[len("budget."):]
        if name in table:
            out[name] = table[name]
        elif name.startswith("bytes."):
            out[name] = object_size(name[len("bytes."):])
        elif name.startswith("replan_ms."):
            out[name] = replan_time(name[len("replan_ms."):])
        elif name.startswith("loop_step_ms."):
            out[name] = loop_step_time(name[len("loop_step_ms."):])
        elif name.startswith("refine_ms."):
            out[name] = refine_time(name[len("refine_ms."):])
        elif name.startswith("update_instructions."):
            out[name] = update_instructions(name[len("update_instructions."):])
        else:
            sys.exit(f"{entries['_file']}: unknown budget '{key}' (docs/budgets.md lists them)")
    return out


def load_info(path):
    with open(path) as f:
        info = json.load(f)
    entries = read_board(info["board_file"])
    entries["_file"] = info["board_file"]
    info["board_entries"] = entries
    # Checks of the board file itself: a budget the deadline or the stack would cut first is a contradiction.
    deadline = float(entries["plan_deadline_ms"])
    for key, value in entries.items():
        if key.startswith("budget.replan_ms.") and float(value) > deadline:
            sys.exit(f"{entries['_file']}: {key} = {value} is beyond plan_deadline_ms = {deadline:g}: the deadline cuts first")
    stack = int(entries["planner_stack_kb"]) * 1024
    if int(entries.get("budget.stack.plan_path", 0)) > stack:
        sys.exit(f"{entries['_file']}: budget.stack.plan_path is beyond planner_stack_kb ({stack} bytes)")
    return info


def fmt(value, unit):
    if value == float("inf"):
        return "unbounded"
    if unit == "glibc":
        return "none" if value <= 0 else f"glibc {int(value) // 1000}.{int(value) % 1000}"
    if unit == "ms":
        return f"{value:.2f} ms" if value < 100 else f"{value:.1f} ms"
    return f"{int(value):,} {unit}"


def evaluate(info, name, limit=None):
    entries = info["board_entries"]
    measure = budgets(entries).get(name)
    if measure is None:
        sys.exit(f"{entries['_file']} has no budget.{name}")
    actual, unit, detail = measure(info)
    where = "--limit"
    if limit is None:
        limit, where = entries["budget." + name], f"{entries['_file']}: budget.{name}"
    limit = glibc_version(limit, where) if unit == "glibc" else number(limit, where)
    if limit != limit:  # NaN: every comparison would pass
        sys.exit(f"budget {name}: the limit is not a number")
    ok = actual <= limit
    headroom = ""
    if limit > 0 and actual != float("inf") and unit != "glibc":
        share = 100.0 * (limit - actual) / limit
        headroom = f", headroom {share:.1f} %" if abs(share) < 10 else f", headroom {share:.0f} %"
    line = (f"budget {name} [{info['board']}]: actual {fmt(actual, unit)}, limit {fmt(limit, unit)}{headroom}: "
            f"{'ok' if ok else 'OVER BUDGET'} ({detail})")
    return ok, line, {"budget": name, "actual": actual if actual != float("inf") else None, "limit": limit,
                      "unit": unit, "ok": ok, "detail": detail}


def apply_overrides(info, overrides):
    """--override KEY=JSON replaces one entry of the build info: how the
    planted-violation tests point a check at a planted object or program."""
    for item in overrides or []:
        key, _, value = item.partition("=")
        if key not in info:
            sys.exit(f"--override {key}: no such build-info entry")
        info[key] = json.loads(value)


def check_main(args):
    info = load_info(args.build_info)
    apply_overrides(info, args.override)
    ok, line, _ = evaluate(info, args.name, args.limit)
    print(line)
    return 0 if ok else 1


def prove_main(args):
    """The check with its limit set below the actual value must fail, with its line."""
    info = load_info(args.build_info)
    ok, line, row = evaluate(info, args.name)
    actual = row["actual"]
    if actual is None or actual <= 0:
        sys.exit(f"budget {args.name}: actual {actual}: no limit below it; this budget is proven by a planted violation")
    below = actual - 1 if row["unit"] != "ms" else actual * 0.99
    shown = f"{int(below) // 1000}.{int(below) % 1000}" if row["unit"] == "glibc" else repr(below)
    cmd = [sys.executable, __file__, "check", args.name, "--build-info", args.build_info, "--limit", shown]
    out = run(cmd)
    print(out.stdout.strip())
    if out.returncode == 1 and "OVER BUDGET" in out.stdout and f"budget {args.name} " in out.stdout:
        print(f"proven: with its limit at {shown}, below the actual, the check fails as it should")
        return 0
    print(f"NOT proven: the check with limit {below:g} exited {out.returncode}: {out.stderr.strip()}")
    return 1


def table_main(args):
    info = load_info(args.build_info)
    rows, failed = [], 0
    for name in budgets(info["board_entries"]):
        ok, line, row = evaluate(info, name)
        print(line, flush=True)
        failed += not ok
        rows.append(row)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"board": info["board"], "board_file": info["board_file"], "budgets": rows}, f, indent=1)
            f.write("\n")
    return 1 if failed else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    for name in ("check", "prove"):
        s = sub.add_parser(name)
        s.add_argument("name")
        s.add_argument("--build-info", required=True)
        if name == "check":
            s.add_argument("--limit")
            s.add_argument("--override", action="append", metavar="KEY=JSON")
    s = sub.add_parser("table")
    s.add_argument("--build-info", required=True)
    s.add_argument("--json")
    s = sub.add_parser("instructions")
    s.add_argument("--sim", required=True)
    s.add_argument("--source", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--scenario", action="append")
    s.add_argument("--plugin", help="qemu_insn_count plugin, for --digest")
    s.add_argument("--mac-cost", action="append", metavar="BOARD=PATH", help="dqp-mac-cost of that board")
    s.add_argument("--digest", action="append", metavar="BOARD=PATH",
                   help="a board's dqp-digest: its instruction ratio to the host's (host=PATH required)")
    args = p.parse_args()
    if args.command == "instructions":
        return instructions_main(args)
    return {"check": check_main, "prove": prove_main, "table": table_main}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
