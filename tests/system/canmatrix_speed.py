#!/usr/bin/python3
"""The third-party baseline of mwd-decode's speed: canmatrix (Debian's python3-canmatrix) decodes
every frame of a candump log with the DBC and writes one JSON object per frame (t_s, id, message,
signals), as `mwd-decode --format jsonl --output OUT` does. Prints frames, CPU seconds and frames/s
(process CPU time: the figure of one core, whatever else runs on the machine).

usage: canmatrix_speed.py DBC CANDUMP_LOG OUT_JSONL"""
import json
import sys
import time

import canmatrix.formats


def main():
    dbc_path, log_path, out_path = sys.argv[1:4]
    start = time.process_time()
    by_id = {f.arbitration_id.id: f for f in canmatrix.formats.loadp_flat(dbc_path).frames}
    n = 0
    with open(log_path) as log, open(out_path, "w") as out:
        for line in log:
            line = line.strip()
            if not line:
                continue
            stamp, _, frame = line.split()
            can_id, data = frame.split("#")
            can_id = int(can_id, 16)
            f = by_id.get(can_id & ~0xF)
            signals = {}
            if f is not None:
                signals = {name: float(s.phys_value) for name, s in f.decode(bytes.fromhex(data)).items()}
            out.write(json.dumps({"t_s": stamp[1:-1], "id": f"{can_id:08X}", "node": can_id & 0xF,
                                  "message": f.name if f else None, "signals": signals}) + "\n")
            n += 1
    cpu = time.process_time() - start
    print(f"canmatrix {canmatrix.__version__}: {n} frames in {cpu:.2f} s CPU, {n / cpu:.0f} frames/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
