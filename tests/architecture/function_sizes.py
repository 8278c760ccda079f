#!/usr/bin/env python3
"""Lines of every function defined at namespace level or in a class body
(Google style: a definition starts in column 0, or 2 inside a class, and
its closing brace is a lone "}" at the same indentation) in core, hal,
targets and sim_host. Lambdas count toward the function they are in.

    function_sizes.py ROOT [--top N] [--limit L]
    function_sizes.py --self-test

Prints the N largest (default 10); with --limit, exits 1 when one is longer
than L lines (its signature to its closing brace). --self-test plants a long
free function and a long method in a scratch tree and fails unless both are
found over the limit.
"""
import argparse
import re
import sys
import tempfile
from pathlib import Path

FOLDERS = ("core", "hal", "targets", "sim_host")
# A definition's first line: starts in column 0 with a type or name, has a
# parameter list, and is no declaration, statement or preprocessor line.
START = re.compile(r"^( {0}| {2})(?![#}/ \t]|namespace\b|using\b|struct\b|class\b|enum\b|template\b|static_assert\b|extern\b|return\b|if\b|for\b|while\b|switch\b|case\b|else\b|do\b)\S.*\(")


def functions(path):
    lines = path.read_text(errors="replace").split("\n")
    i = 0
    while i < len(lines):
        m = START.match(lines[i])
        if m and not lines[i].rstrip().endswith(";"):
            indent = m.group(1)
            # the signature may span lines; the body opens with "{" at the end of one of them
            j = i
            while j < len(lines) and not lines[j].rstrip().endswith(("{", ";", "}")):
                j += 1
            if j < len(lines) and lines[j].rstrip().endswith("{") and "=" not in lines[i].split("(")[0]:
                if lines[j].rstrip().endswith("}") or lines[j].strip().endswith("{}"):
                    i = j + 1
                    continue
                k = j + 1
                while k < len(lines) and lines[k].rstrip() != indent + "}":
                    k += 1
                name = lines[i].split("(")[0].split()[-1] if lines[i].split("(")[0].split() else lines[i]
                yield name, i + 1, k - i + 1
                i = k + 1
                continue
        i += 1


def over_limit(root, limit):
    found = []
    for folder in FOLDERS:
        if not (root / folder).is_dir():
            continue
        for path in sorted(p for p in (root / folder).rglob("*") if p.suffix in (".cpp", ".hpp")):
            for name, line, length in functions(path):
                found.append((length, f"{path.relative_to(root).as_posix()}:{line}", name))
    found.sort(reverse=True)
    return found, [f for f in found if f[0] > limit]


def self_test():
    body = "".join(f"  x += {i};\n" for i in range(85))
    method = "".join(f"    x += {i};\n" for i in range(85))
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        (root / "core/src").mkdir(parents=True)
        (root / "core/src/long.cpp").write_text(
            "int long_free(int x,\n              int y) {\n" + body + "  return x;\n}\n"
            "struct S {\n  int long_method(int x) const {\n" + method + "    return x;\n  }\n};\n"
            "int short_one(int x) { return x; }\n")
        _, over = over_limit(root, 80)
        names = sorted(f[2] for f in over)
    ok = names == ["long_free", "long_method"]
    print(f"self-test: over the limit {names}: {'ok' if ok else 'expected long_free and long_method'}")
    return 0 if ok else 1


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    ap = argparse.ArgumentParser()
    ap.add_argument("root")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--limit", type=int, default=0)
    a = ap.parse_args()
    found, over = over_limit(Path(a.root), a.limit if a.limit else 10**9)
    for length, where, name in found[: a.top]:
        print(f"{length:5d}  {name}  {where}")
    if a.limit:
        print(f"{len(over)} of {len(found)} functions over {a.limit} lines")
        return 1 if over else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
