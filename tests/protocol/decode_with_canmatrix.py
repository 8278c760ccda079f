"""A third-party DBC reader (canmatrix, from Debian) decodes a candump log with
docs/dqp.dbc; dqp-can decodes the same log with dqp's own codec; every
signal of every frame must agree (to a millionth of its scale).

usage: decode_with_canmatrix.py DBC LOG DQP_CAN"""
import json
import re
import subprocess
import sys

import canmatrix
import canmatrix.formats

dbc, log, dqp_can = sys.argv[1:4]
db = next(iter(canmatrix.formats.loadp(dbc).values()))
ours = subprocess.run([dqp_can, "decode", log], check=True, capture_output=True, text=True).stdout.splitlines()

frames = signals = 0
bad = []
with open(log) as f:
    lines = [line for line in f if line.strip()]
if len(lines) != len(ours):
    sys.exit(f"dqp-can decoded {len(ours)} lines of {len(lines)}")
for n, (line, mine) in enumerate(zip(lines, ours), 1):
    m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)##?(\w*)", line)
    if not m:
        bad.append(f"line {n}: not a frame: {line.strip()}")
        continue
    ident, payload = int(m.group(2), 16), m.group(3)
    if "##" in line:
        payload = payload[1:]  # the CAN FD flags nibble
    theirs_frame = db.frame_by_id(canmatrix.ArbitrationId(ident))
    mine = json.loads(mine)
    if theirs_frame is None or "signals" not in mine:
        bad.append(f"line {n}: id 0x{ident:X}: canmatrix {'knows' if theirs_frame else 'does not know'} it, "
                   f"dqp-can: {mine.get('error', 'ok')}")
        continue
    theirs = theirs_frame.decode(bytes.fromhex(payload))
    if set(theirs) != set(mine["signals"]):
        bad.append(f"line {n}: signal names differ: {sorted(set(theirs) ^ set(mine['signals']))}")
        continue
    for name, value in mine["signals"].items():
        sig = theirs_frame.signal_by_name(name)
        if abs(float(theirs[name].phys_value) - value) > float(sig.factor) * 1e-6:
            bad.append(f"line {n}: {theirs_frame.name}.{name}: canmatrix {theirs[name].phys_value}, dqp-can {value}")
        signals += 1
    frames += 1

print(f"canmatrix and dqp-can agree on {signals} signals of {frames} frames ({len({l.split()[2].split('#')[0] for l in lines})} ids) of {log}")
for b in bad[:20]:
    print("MISMATCH", b)
sys.exit(1 if bad or frames == 0 else 0)
