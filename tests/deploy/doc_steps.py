#!/usr/bin/env python3
"""Writes the shell blocks of docs/deploy.md that carry a test tag into one
script per block, so a test runs every documented command as written.

A block is tagged by the HTML comment just above it: <!-- test: host --> (the
build machine) or <!-- test: board --> (the board). usage:
  doc_steps.py DOC OUT_DIR    writes OUT_DIR/host-1.sh, board-1.sh, ...
Exits 2 when the document has an untagged shell block or none at all: every
command the document shows is one a test runs."""
import pathlib
import re
import sys


def blocks(text):
    """(tag, commands) of each ```sh block, tag None where untagged."""
    found = []
    for m in re.finditer(r"(?:<!--\s*test:\s*(\w+)\s*-->\s*\n)?```sh\n(.*?)```", text, re.S):
        found.append((m.group(1), m.group(2)))
    return found


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: doc_steps.py DOC OUT_DIR")
    doc, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    found = blocks(doc.read_text())
    if not found:
        print(f"doc_steps: {doc} has no shell block", file=sys.stderr)
        sys.exit(2)
    out.mkdir(parents=True, exist_ok=True)
    count = {}
    for tag, commands in found:
        if tag not in ("host", "board"):
            print(f"doc_steps: {doc}: a shell block tagged {tag!r} (host or board):\n{commands}", file=sys.stderr)
            sys.exit(2)
        count[tag] = count.get(tag, 0) + 1
        (out / f"{tag}-{count[tag]}.sh").write_text("set -euxo pipefail\n" + commands)
    print(" ".join(f"{n} {tag}" for tag, n in count.items()))


if __name__ == "__main__":
    main()
