#!/usr/bin/env python3
"""Writes the budget's big reference world: a 100 x 100 m forest with the
tree density and radius of the paper's outdoor world (71 trees of 0.5 m on
40 x 40 m: 0.0444 per square metre, so 444 here), placed at random (seed 1)
rather than on that world's 4 m lattice, at least 2.6 m apart centre to
centre (a gap of 1.6 m or more: the 0.8 m robot and its margins pass) and
clear of 3 m around the start and the goal.

usage: make_forest.py OUT.json [TREES]
(TREES: another tree count on the same area, for docs/dynamic-iterations.md's
table of W against the obstacle count; default 444)"""
import json
import math
import random
import sys

SIZE, TREES, RADIUS, MIN_SPACING = 100.0, 444, 0.5, 2.6
START, GOAL = (2.0, 2.0), (98.0, 98.0)


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


def main():
    if len(sys.argv) not in (2, 3):
        fail(__doc__)
    try:
        count = int(sys.argv[2]) if len(sys.argv) == 3 else TREES
    except ValueError:
        fail(f"make_forest.py: TREES must be a whole number, not '{sys.argv[2]}'")
    if count < 0:
        fail(f"make_forest.py: TREES must be 0 or more, not {count}")
    rng = random.Random(1)
    trees = []
    misses = 0
    while len(trees) < count:
        if misses > 100000:
            fail(f"make_forest.py: no room for {count} trees {MIN_SPACING} m apart (placed {len(trees)})")
        x, y = rng.uniform(1.0, SIZE - 1.0), rng.uniform(1.0, SIZE - 1.0)
        if min(math.dist((x, y), p) for p in (START, GOAL)) < 3.0:
            continue
        if all(math.dist((x, y), (t[0], t[1])) >= MIN_SPACING for t in trees):
            trees.append([round(x, 2), round(y, 2), RADIUS])
        else:
            misses += 1
    world = {
        "name": "forest-100x100" if count == TREES else f"forest-100x100-{count}",
        "source": "tests/budget/make_forest.py: the paper's outdoor tree density on 100 x 100 m, seed 1"
        if count == TREES else f"tests/budget/make_forest.py: {count} trees on 100 x 100 m, seed 1",
        "size": [SIZE, SIZE],
        "border": True,
        "walls": [],
        "trees": trees,
        "start": list(START),
        "goal": list(GOAL),
    }
    with open(sys.argv[1], "w") as f:
        json.dump(world, f, indent=None)
        f.write("\n")


if __name__ == "__main__":
    main()
