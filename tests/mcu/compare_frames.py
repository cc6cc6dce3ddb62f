#!/usr/bin/python3
"""Compares two frames CSVs (README format) row by row.

    compare_frames.py A.csv B.csv --angle-tol-deg T

Rows must match in number, seq, flags and tf_type; inclination, azimuth, toolface and dip must
agree within T degrees (azimuth and toolface modulo 360), G-total within T/57.3 g·rad⁻¹... i.e.
T in radians of relative change, B-total within T/57.3 relative. T = 0 means the files must be
byte-identical. Prints the largest differences; exit 1 on any mismatch.
"""
import argparse
import csv
import sys


def wrap(d):
    d = (d + 180.0) % 360.0 - 180.0
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--angle-tol-deg", type=float, required=True)
    a = ap.parse_args()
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
