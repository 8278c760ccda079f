#!/usr/bin/env python3
"""Lines of every function defined at namespace level (Google style: such a
definition starts in column 0 and its closing brace is a lone "}" in column 0)
in core, hal, targets and sim_host.

    function_sizes.py ROOT [--top N] [--limit L]

Prints the N largest (default 10); with --limit, exits 1 when one is longer
than L lines (its signature to its closing brace).
"""
import argparse
import re
import sys
from pathlib import Path

FOLDERS = ("core", "hal", "targets", "sim_host")
# A definition's first line: starts in column 0 with a type or name, has a
# parameter list, and is no declaration, statement or preprocessor line.
START = re.compile(r"^(?![#}/ \t]|namespace\b|using\b|struct\b|class\b|enum\b|template\b|static_assert\b|extern\b)\S.*\(")


def functions(path):
    lines = path.read_text(errors="replace").split("\n")
    i = 0
    while i < len(lines):
        if START.match(lines[i]) and not lines[i].rstrip().endswith(";"):
            # the signature may span lines; the body opens with "{" at the end of one of them
            j = i
            while j < len(lines) and not lines[j].rstrip().endswith("{") and not lines[j].rstrip().endswith(";"):
                j += 1
            if j < len(lines) and lines[j].rstrip().endswith("{") and "=" not in lines[i].split("(")[0]:
                if lines[j].rstrip().endswith("}") or lines[j].strip().endswith("{}"):
                    i = j + 1
                    continue
                k = j + 1
                while k < len(lines) and lines[k] != "}":
                    k += 1
                name = lines[i].split("(")[0].split()[-1] if lines[i].split("(")[0].split() else lines[i]
                yield name, i + 1, k - i + 1
                i = k + 1
                continue
        i += 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--limit", type=int, default=0)
    a = ap.parse_args()
    root = Path(a.root)
    found = []
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*.cpp")):
            for name, line, length in functions(path):
                found.append((length, f"{path.relative_to(root).as_posix()}:{line}", name))
    found.sort(reverse=True)
    for length, where, name in found[: a.top]:
        print(f"{length:5d}  {name}  {where}")
    if a.limit:
        over = [f for f in found if f[0] > a.limit]
        print(f"{len(over)} of {len(found)} functions over {a.limit} lines")
        return 1 if over else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
