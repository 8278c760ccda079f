#!/usr/bin/env python3
"""The mutation harness: plants each bug of mutations.txt in a copy of the
source tree, builds it, runs the unit and then the integration tests against
it (stopping at the first failure), and puts the code back. A mutant is
killed when a test fails (or times out), survives when every test passes.
A mutant's "= TEST" line names the test that caught it before: that one
runs first, alone, and the suites run only if it passes (a hint only saves
time: it must be one of the suites' tests, which passed on the unmutated copy).
Prints one line per mutant, the kill ratio and the survivors; writes the
report as JSON; exits 1 when the ratio is below --floor, 2 on bad input or
when the unmutated copy does not build or pass.

The copy (BUILD/src) keeps its build (BUILD/build) between runs, so a second
run rebuilds only what changed. It is built without OMPL and the
microbenchmarks, which no unit or integration test of core or hal needs.

usage: run_mutations.py SOURCE_DIR BUILD_DIR [--floor 0.9] [--only N,...] [--json FILE] [--markdown FILE]
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

# Tests that need another build (the aarch64 digest) or another tool
# (valgrind) are left to their own suites, and so is the results page's
# quick run (it runs every campaign: minutes, and valgrind).
EXCLUDED = "^integration[.]plans_identical_on_x86_64_and_aarch64$|^BenchUnderValgrind[.]|^integration[.]results_page_renders$"
TEST_TIMEOUT_S = 60  # a mutant that loops forever is killed by this (the slowest test takes ~15 s)


def die(msg):
    print(f"mutation: error: {msg}", file=sys.stderr)
    sys.exit(2)


def parse_mutations(path):
    """Blocks of '@ FILE | why', '- old' lines, '+ new' lines, an optional '= TEST'."""
    mutations, cur = [], None
    with open(path) as f:
        for number, raw in enumerate(f, 1):
            line = raw.rstrip("\n")
            if line.startswith("@ "):
                file, _, why = line[2:].partition(" | ")
                cur = {"file": file.strip(), "why": why.strip(), "old": [], "new": [], "line": number, "hint": ""}
                mutations.append(cur)
            elif line.startswith("- ") and cur is not None:
                cur["old"].append(line[2:])
            elif line.startswith("+ ") and cur is not None:
                cur["new"].append(line[2:])
            elif line.startswith("= ") and cur is not None:
                cur["hint"] = line[2:].strip()
            elif line.strip() and not line.startswith("#"):
                die(f"{path}:{number}: expected '@ FILE | why', '- old', '+ new', '= TEST' or a comment")
    for m in mutations:
        if not m["old"] or len(m["old"]) != len(m["new"]):
            die(f"{path}:{m['line']}: a mutation needs as many '+' lines as '-' lines (at least one)")
    return mutations


def apply(text, m):
    """The mutated text; None unless the '-' lines match exactly one place
    (consecutive lines, each containing its '-' text once)."""
    lines = text.split("\n")
    k = len(m["old"])
    places = [i for i in range(len(lines) - k + 1)
              if all(lines[i + j].count(m["old"][j]) == 1 for j in range(k))]
    if len(places) != 1:
        return None
    i = places[0]
    for j in range(k):
        lines[i + j] = lines[i + j].replace(m["old"][j], m["new"][j])
    return "\n".join(lines)


def sync_copy(source, dest):
    """Copies the files git knows (tracked and untracked, not ignored) where
    their content differs, stamped now, so the copy's build is incremental
    and rebuilds what they feed; removes what git no longer has. (Keeping the
    source's time once left a header older than an object built from its
    previous content: the build took the stale object.)"""
    listed = subprocess.run(["git", "-C", source, "ls-files", "-co", "--exclude-standard", "-z"],
                            capture_output=True, check=True).stdout.decode().split("\0")
    wanted = {p for p in listed if p and os.path.isfile(os.path.join(source, p))}
    for rel in wanted:
        src, dst = os.path.join(source, rel), os.path.join(dest, rel)
        if os.path.exists(dst) and open(src, "rb").read() == open(dst, "rb").read():
            continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copyfile(src, dst)
        shutil.copymode(src, dst)
    for root, _, files in os.walk(dest):
        for name in files:
            rel = os.path.relpath(os.path.join(root, name), dest)
            if rel not in wanted:
                os.remove(os.path.join(root, name))


def run(cmd, log):
    with open(log, "w") as out:
        return subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT).returncode


def failed_log(build):
    return os.path.join(build, "Testing", "Temporary", "LastTestsFailed.log")


def first_failure(build):
    path = failed_log(build)
    if not os.path.exists(path):
        return "?"
    with open(path) as f:
        names = [line.strip().split(":", 1)[-1] for line in f if line.strip()]
    return names[0] if names else "?"


def suite_args(label):
    return ["-L", f"^{label}$", "-E", EXCLUDED]


def suite_tests(build):
    """The names of the tests the suites run."""
    names = set()
    for label in ("unit", "integration"):
        out = subprocess.run(["ctest", "--test-dir", build, "-N", *suite_args(label)], capture_output=True, text=True)
        names.update(re.findall(r"^\s*Test\s+#\d+: (\S+)$", out.stdout, re.M))
    return names


def run_hint(build, hint, log):
    """True when the hinted test fails on the mutant."""
    if os.path.exists(failed_log(build)):
        os.remove(failed_log(build))
    rc = run(["ctest", "--test-dir", build, "-R", f"^{re.escape(hint)}$", "--timeout", str(TEST_TIMEOUT_S),
              "--no-tests=error"], log)
    return rc != 0 and first_failure(build) == hint


def run_suites(build, log_dir, tag):
    """None when every test passed; else the first failing test's name."""
    jobs = str(os.cpu_count() or 2)
    for label in ("unit", "integration"):
        rc = run(["ctest", "--test-dir", build, *suite_args(label), "-j", jobs, "--stop-on-failure",
                  "--timeout", str(TEST_TIMEOUT_S), "--no-tests=error"], os.path.join(log_dir, f"{tag}-{label}.log"))
        if rc != 0:
            return first_failure(build)
    return None


def write_markdown(path, report):
    rows = ["| # | file | the planted bug | caught by | s |", "|---|---|---|---|---|"]
    for r in report["results"]:
        caught = f"`{r['killed_by']}`" if r["killed_by"] else f"**{r['verdict']}**"
        rows.append(f"| {r['n']} | `{r['file']}` | {r['why']} | {caught} | {r['seconds']:.0f} |")
    rows.append("")
    rows.append(f"{report['killed']} of {report['judged']} killed ({100 * report['kill_ratio']:.1f} %, floor "
                f"{100 * report['floor']:.0f} %), {report['seconds']:.0f} s in all (the unmutated copy's build included).")
    with open(path, "w") as f:
        f.write("\n".join(rows) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source")
    ap.add_argument("build")
    ap.add_argument("--floor", type=float, default=0.9, help="least kill ratio that passes (default 0.9)")
    ap.add_argument("--only", default="", help="comma-separated mutant numbers to run (default: all)")
    ap.add_argument("--json", default="", help="write the report here (default BUILD/report.json)")
    ap.add_argument("--markdown", default="", help="also write a table of the mutants and what caught each")
    a = ap.parse_args()
    if not 0.0 <= a.floor <= 1.0:
        die("--floor must be between 0 and 1")
    source = os.path.abspath(a.source)
    spec = os.path.join(source, "tests", "mutation", "mutations.txt")
    mutations = parse_mutations(spec)
    chosen = range(1, len(mutations) + 1)
    if a.only:
        try:
            chosen = sorted({int(x) for x in a.only.split(",")})
        except ValueError:
            die(f"--only: expected numbers like 3,7, got '{a.only}'")
        if not all(1 <= n <= len(mutations) for n in chosen):
            die(f"--only: numbers from 1 to {len(mutations)}")
    copy, build, logs = (os.path.join(os.path.abspath(a.build), d) for d in ("src", "build", "logs"))
    os.makedirs(logs, exist_ok=True)

    # Every mutation must still find its text: a stale list fails loudly.
    for n, m in enumerate(mutations, 1):
        with open(os.path.join(source, m["file"])) as f:
            if apply(f.read(), m) is None:
                die(f"mutant {n} ({spec}:{m['line']}): its '-' text is not in {m['file']} exactly once")

    started = time.monotonic()
    sync_copy(source, copy)
    if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
        rc = run(["cmake", "-S", copy, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release", "-DDQP_BOARD=host",
                  "-DDQP_WITH_OMPL=OFF", "-DDQP_BUILD_BENCH=OFF"], os.path.join(logs, "configure.log"))
        if rc != 0:
            die(f"configuring the copy failed ({logs}/configure.log)")
    print(f"mutation: building the unmutated copy in {build}", flush=True)
    if run(["cmake", "--build", build], os.path.join(logs, "build-original.log")) != 0:
        die(f"the unmutated copy does not build ({logs}/build-original.log)")
    failed = run_suites(build, logs, "original")
    if failed:
        die(f"the unmutated copy fails {failed} ({logs}/original-*.log): fix the tests before judging them")
    passed = suite_tests(build)
    for n in chosen:
        hint = mutations[n - 1]["hint"]
        if hint and hint not in passed:
            die(f"mutant {n} ({spec}:{mutations[n - 1]['line']}): its '= {hint}' is not a test of the suites")

    results = []
    for n in chosen:
        m = mutations[n - 1]
        path = os.path.join(copy, m["file"])
        with open(path) as f:
            original = f.read()
        t0 = time.monotonic()
        with open(path, "w") as f:
            f.write(apply(original, m))
        try:
            if run(["cmake", "--build", build], os.path.join(logs, f"mutant-{n}-build.log")) != 0:
                verdict, by = "does not build", ""
            else:
                hint = m["hint"]
                by = hint if hint and run_hint(build, hint, os.path.join(logs, f"mutant-{n}-hint.log")) else None
                by = by or run_suites(build, logs, f"mutant-{n}")
                verdict = "killed" if by else "SURVIVED"
        finally:
            with open(path, "w") as f:
                f.write(original)
        seconds = time.monotonic() - t0
        results.append({"n": n, "file": m["file"], "why": m["why"], "verdict": verdict, "killed_by": by or "",
                        "seconds": round(seconds, 1)})
        print(f"mutation {n:2d}/{len(mutations)} {verdict:14s} {seconds:5.1f} s  {m['file']}: {m['why']}"
              + (f"  [{by}]" if by else ""), flush=True)
    # The copy is left as the source is (its next run rebuilds the last file).
    run(["cmake", "--build", build], os.path.join(logs, "build-restored.log"))

    judged = [r for r in results if r["verdict"] != "does not build"]
    killed = sum(r["verdict"] == "killed" for r in judged)
    ratio = killed / len(judged) if judged else 0.0
    survivors = [r for r in judged if r["verdict"] == "SURVIVED"]
    stillborn = [r for r in results if r["verdict"] == "does not build"]
    report = {"mutants": len(results), "judged": len(judged), "killed": killed, "kill_ratio": round(ratio, 4),
              "floor": a.floor, "survivors": survivors, "not_building": stillborn,
              "seconds": round(time.monotonic() - started, 1), "results": results}
    with open(a.json or os.path.join(os.path.abspath(a.build), "report.json"), "w") as f:
        json.dump(report, f, indent=2)
    if a.markdown:
        write_markdown(a.markdown, report)
    print(f"mutation: {killed} of {len(judged)} mutants killed ({100 * ratio:.1f} %, floor {100 * a.floor:.0f} %) "
          f"in {report['seconds']:.0f} s" + (f"; {len(stillborn)} did not build (not counted)" if stillborn else ""))
    for r in survivors:
        print(f"mutation: survivor {r['n']}: {r['file']}: {r['why']}")
    for r in stillborn:
        print(f"mutation: does not build {r['n']}: {r['file']}: {r['why']} (fix its text in mutations.txt)")
    if stillborn:
        return 1
    return 0 if ratio >= a.floor else 1


if __name__ == "__main__":
    sys.exit(main())
