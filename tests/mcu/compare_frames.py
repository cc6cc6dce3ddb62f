#!/usr/bin/python3
"""Compares two frames CSVs (README format) row by row.

    compare_frames.py A.csv B.csv --angle-tol-deg T
    compare_frames.py --can-logs DIR --require-can-id ID=NAME [--require-can-id ...]

Rows must match in number, seq, flags and tf_type; inclination, azimuth, toolface and dip must
agree within T degrees (azimuth and toolface modulo 360), G-total within T/57.3 g·rad⁻¹... i.e.
T in radians of relative change, B-total within T/57.3 relative. T = 0 means the files must be
byte-identical. Prints the largest differences; exit 1 on any mismatch.

--can-logs DIR (an MCU run's directory, tests/mcu/run_image.sh): every image CAN log can_<m>.log
in DIR and the host's replay of it, host_can_<m>.log, must be byte-identical and each must hold
at least one frame of every --require-can-id (candump -L, the 29-bit id in hex), so that what
those messages carry is inside the image-vs-host check (the MCU tests require MWD_Dynamics and
MWD_DynamicsVib: the directional module's output). Exit 1 otherwise.
"""
import argparse
import csv
import glob
import os
import sys


def wrap(d):
    d = (d + 180.0) % 360.0 - 180.0
    return d


def can_ids(path):
    """Frames per id of a candump -L log: "(sec.usec) IFACE ID#DATA"."""
    n = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) == 3 and "#" in parts[2]:
                i = parts[2].split("#", 1)[0].upper()
                n[i] = n.get(i, 0) + 1
    return n


def check_can_logs(d, required):
    """The --can-logs check; returns the exit status."""
    want = []
    for r in required:
        i, _, name = r.partition("=")
        want.append((i.upper().removeprefix("0X"), name or i))
    logs = sorted(glob.glob(os.path.join(d, "can_*.log")))
    if not logs:
        print(f"compare_frames: no can_*.log in {d}")
        return 1
    fail = 0
    for img in logs:
        host = os.path.join(d, "host_" + os.path.basename(img))
        m = os.path.basename(img)[len("can_"):-len(".log")]
        if not os.path.exists(host):
            print(f"compare_frames: {m}: no host replay {host}")
            fail = 1
            continue
        same = open(img, "rb").read() == open(host, "rb").read()
        counts = [can_ids(img), can_ids(host)]
        found = ", ".join(f"{name} {counts[0].get(i, 0)}/{counts[1].get(i, 0)}" for i, name in want)
        print(f"compare_frames: {m}: CAN log {sum(counts[0].values())} frames, byte-identical to the host's: "
              f"{'yes' if same else 'NO'}; frames image/host: {found}")
        if not same:
            fail = 1
        for i, name in want:
            if counts[0].get(i, 0) < 1 or counts[1].get(i, 0) < 1:
                print(f"  MISSING {name} ({i}) in the {m} CAN log of the image or of the host")
                fail = 1
    return fail


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", nargs="?")
    ap.add_argument("b", nargs="?")
    ap.add_argument("--angle-tol-deg", type=float)
    ap.add_argument("--can-logs", metavar="DIR")
    ap.add_argument("--require-can-id", action="append", default=[], metavar="ID=NAME")
    a = ap.parse_args()
    if a.can_logs is not None:
        if a.a is not None or a.b is not None or not a.require_can_id:
            ap.error("--can-logs DIR takes no CSV files and at least one --require-can-id")
        sys.exit(check_can_logs(a.can_logs, a.require_can_id))
    if a.a is None or a.b is None or a.angle_tol_deg is None:
        ap.error("two frames CSVs and --angle-tol-deg are required")
    if a.angle_tol_deg == 0:
        same = open(a.a, "rb").read() == open(a.b, "rb").read()
        n = sum(1 for _ in open(a.a)) - 1
        print(f"compare_frames: {n} rows, byte-identical: {'yes' if same else 'NO'}")
        sys.exit(0 if same and n > 0 else 1)
    ra = list(csv.DictReader(open(a.a)))
    rb = list(csv.DictReader(open(a.b)))
    bad = []
    if len(ra) != len(rb) or not ra:
        print(f"compare_frames: row counts differ or empty: {len(ra)} vs {len(rb)}")
        sys.exit(1)
    worst = {"inc_deg": 0.0, "azi_deg": 0.0, "tf_deg": 0.0, "dip_deg": 0.0, "gtotal_g": 0.0, "btotal_nT": 0.0}
    for i, (x, y) in enumerate(zip(ra, rb)):
        for k in ("seq", "flags", "tf_type"):
            if x[k] != y[k]:
                bad.append(f"row {i + 1}: {k} {x[k]} vs {y[k]}")
        for k in ("inc_deg", "azi_deg", "tf_deg", "dip_deg"):
            d = float(x[k]) - float(y[k])
            if k in ("azi_deg", "tf_deg"):
                d = wrap(d)
            worst[k] = max(worst[k], abs(d))
            if not abs(d) <= a.angle_tol_deg:
                bad.append(f"row {i + 1}: {k} {x[k]} vs {y[k]}")
        for k in ("gtotal_g", "btotal_nT"):
            d = abs(float(x[k]) - float(y[k])) / max(abs(float(y[k])), 1e-30)
            worst[k] = max(worst[k], d)
            if not d <= a.angle_tol_deg / 57.29577951308232:
                bad.append(f"row {i + 1}: {k} {x[k]} vs {y[k]}")
    print(f"compare_frames: {len(ra)} rows; largest differences: inc {worst['inc_deg']:.2e} deg, "
          f"azi {worst['azi_deg']:.2e} deg, tf {worst['tf_deg']:.2e} deg, dip {worst['dip_deg']:.2e} deg, "
          f"G-total {worst['gtotal_g']:.2e} rel, B-total {worst['btotal_nT']:.2e} rel (tolerance {a.angle_tol_deg} deg)")
    for b in bad[:10]:
        print("  MISMATCH " + b)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
