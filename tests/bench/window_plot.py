#!/usr/bin/env python3
"""W and its terms over one mission, as an SVG (docs/dynamic-iterations.md).

Reads a `dqp-sim fly --report` JSON (in-process: its plans carry
complexity_terms) and draws, against the mission time of each plan: W, the
obstacles identified, the known environment's size, the goal distance, and
the density and spread factors.

usage: window_plot.py REPORT.json OUT.svg [TITLE]"""
import json
import sys


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


PANELS = [  # (title, value of a plan's terms and W)
    ("W (episodes the reward must be stable over)", lambda t, w: w),
    ("obstacles identified", lambda t, w: t["obstacles"]),
    ("known environment, m^2", lambda t, w: t["environment_size"]),
    ("goal distance, m", lambda t, w: t["goal_distance_m"]),
    ("density (obstacles per 2 m tile)", lambda t, w: t["density"]),
    ("spread: min(1, sdf / max_sdf)", lambda t, w: min(1.0, t["sdf"] / t["max_sdf"]) if t["max_sdf"] else 0.0),
]
W, PANEL_H, LEFT, GAP = 640, 90, 70, 38


def panel(y0, title, xs, ys, t_max):
    hi = max(ys) or 1.0
    out = [f'<rect x="{LEFT}" y="{y0}" width="{W - LEFT - 20}" height="{PANEL_H}" fill="#fafafa" stroke="#999"/>',
           f'<text x="{LEFT}" y="{y0 - 6}" font-size="12">{title}</text>',
           f'<text x="{LEFT - 4}" y="{y0 + 10}" font-size="10" text-anchor="end">{hi:.3g}</text>',
           f'<text x="{LEFT - 4}" y="{y0 + PANEL_H}" font-size="10" text-anchor="end">0</text>']
    pts = []
    for x, y in zip(xs, ys):
        px = LEFT + x / t_max * (W - LEFT - 20)
        py = y0 + PANEL_H - y / hi * PANEL_H
        pts.append(f"{px:.1f},{py:.1f}")
        out.append(f'<circle cx="{px:.1f}" cy="{py:.1f}" r="2.5" fill="#4363d8"/>')
    out.append(f'<polyline fill="none" stroke="#4363d8" points="{" ".join(pts)}"/>')
    return out


def main():
    if len(sys.argv) not in (3, 4):
        fail(__doc__)
    try:
        report = json.load(open(sys.argv[1]))
    except (OSError, ValueError) as e:
        fail(f"window_plot.py: {sys.argv[1]}: {e}")
    plans = [p for p in report.get("plans", []) if "complexity_terms" in p]
    if len(plans) < 2:
        fail(f"window_plot.py: {sys.argv[1]}: fewer than 2 plans with complexity_terms (fly in-process with dynamic-q)")
    xs = [p["t_s"] for p in plans]
    t_max = max(max(xs), 1e-3)
    height = len(PANELS) * (PANEL_H + GAP) + 50
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{height}" font-family="sans-serif">',
           f'<rect width="100%" height="100%" fill="white"/>',
           f'<text x="10" y="18" font-size="13">{sys.argv[3] if len(sys.argv) == 4 else sys.argv[1]}</text>']
    for i, (title, value) in enumerate(PANELS):
        ys = [value(p["complexity_terms"], p["window"]) for p in plans]
        svg += panel(40 + i * (PANEL_H + GAP), title, xs, ys, t_max)
    svg.append(f'<text x="{LEFT}" y="{height - 8}" font-size="11">mission time of each plan, 0 .. {t_max:.1f} s</text>')
    svg.append("</svg>")
    with open(sys.argv[2], "w") as out:
        out.write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
