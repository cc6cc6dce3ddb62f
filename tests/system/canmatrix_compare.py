#!/usr/bin/python3
"""Third-party check of the CAN protocol: canmatrix (Debian's python3-canmatrix) loads the DBC
(which must log no warning) and decodes every frame of a candump log; its physical values must
equal mwd-decode's jsonl output signal by signal, within one LSB (the signal's factor). The jsonl's
record lines (survey / dynamics records assembled from several frames) are skipped.

usage: canmatrix_compare.py DBC CANDUMP_LOG MWD_DECODE_JSONL
Prints a summary; exit 0 if everything matches, 1 on a mismatch, 2 on a load problem."""
import io
import json
import logging
import sys

import canmatrix
import canmatrix.formats


def main():
    dbc_path, log_path, jsonl_path = sys.argv[1:4]
    # Capture everything canmatrix logs while it loads our file (the "xyz is not supported"
    # lines of its import are about optional formats, not about the DBC).
    buf = io.StringIO()
    handler = logging.StreamHandler(buf)
    handler.setLevel(logging.DEBUG)
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(logging.DEBUG)
    db = canmatrix.formats.loadp_flat(dbc_path)
    root.removeHandler(handler)
    log = buf.getvalue().strip()
    if log:
        print("canmatrix logged while loading the DBC:\n" + log)
        return 2
    by_id = {f.arbitration_id.id: f for f in db.frames}

    # One object per frame; the survey / dynamics record lines ("record" key) are not frames.
    ours = [o for o in (json.loads(line) for line in open(jsonl_path) if line.strip()) if "record" not in o]
    frames = []
    for line in open(log_path):
        line = line.strip()
        if not line:
            continue
        _, iface, frame = line.split()
        can_id, data = frame.split("#")
        frames.append((int(can_id, 16), bytes.fromhex(data)))
    if len(frames) != len(ours):
        print(f"frame count differs: log {len(frames)}, mwd-decode {len(ours)}")
        return 1

    compared = signals = mismatches = 0
    for (can_id, data), mine in zip(frames, ours):
        if mine["status"] != "ok":
            print(f"mwd-decode status {mine['status']} for {can_id:08X}")
            mismatches += 1
            continue
        node = can_id & 0xF
        f = by_id.get(can_id & ~0xF)
        if f is None or f.name != mine["message"] or node != mine["node"]:
            print(f"{can_id:08X}: canmatrix message {f.name if f else None}, mwd-decode {mine['message']}")
            mismatches += 1
            continue
        decoded = f.decode(data)
        theirs = {name: float(sig.phys_value) for name, sig in decoded.items()}
        if set(theirs) != set(mine["signals"]):
            print(f"{f.name}: signal sets differ: {sorted(set(theirs) ^ set(mine['signals']))}")
            mismatches += 1
            continue
        for name, value in theirs.items():
            lsb = float(f.signal_by_name(name).factor)
            if abs(value - mine["signals"][name]) > lsb * 1.0000001:
                print(f"{f.name}.{name}: canmatrix {value}, mwd-decode {mine['signals'][name]}")
                mismatches += 1
            signals += 1
        compared += 1
    print(f"canmatrix {canmatrix.__version__}: {compared} frames, {signals} signal values compared, "
          f"{mismatches} mismatches")
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
