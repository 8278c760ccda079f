"""Seed corpus for fuzz_bus from a real bus log (a HIL run's candump -L):
consecutive frames of the vehicle's side, 2 bytes id, 1 byte length, data.
Every other file has the rig seal each frame (bit 15 of the id field, see
fuzz_bus.cpp) and replay every tenth one (bit 14), so the fuzzer starts with
authentic streams and replays as well as the log's own frames.
usage: make_corpus.py BUS_LOG OUT_DIR [FILES]"""
import os
import re
import sys

log, out = sys.argv[1], sys.argv[2]
files = int(sys.argv[3]) if len(sys.argv) > 3 else 24
frames = []
with open(log) as f:
    for line in f:
        m = re.match(r"\(\d+\.\d+\) \S+ ([0-9A-Fa-f]{3})##\d([0-9A-Fa-f]*)", line)
        if m:
            frames.append((int(m.group(1), 16), bytes.fromhex(m.group(2))))
os.makedirs(out, exist_ok=True)
# Windows of 40 frames from across the flight: states, commands, whole scans.
step = max(1, (len(frames) - 40) // files)
for k in range(files):
    chunk = frames[k * step:k * step + 40]
    sealed = k % 2 == 1
    with open(os.path.join(out, f"hil-{k:02d}"), "wb") as f:
        for n, (i, d) in enumerate(chunk):
            f.write(bytes([i & 0xFF, (i >> 8) | (0x80 if sealed else 0), len(d)]) + d)
            if sealed and n % 10 == 9:
                f.write(bytes([0, 0x40, 0]))  # the last sealed frame again
print(f"{files} corpus files from {len(frames)} frames of {log}")
