#!/usr/bin/env python3
"""Writes host_sim/data/sample_sine_v1.csv: a sample log of an ideal probe at θ=45°, α=120° under
torsional oscillation φ(t) = 30° + 30° sin(2π·2 Hz·t), polled in Table 1 variant 1 with 1 ms slots.
Independent of the C++ code (its own forward model, DOMAIN.md §2), so replay is checked on a file it
did not write."""
import math, sys

B, DIP, INC, AZI = 50000.0, 60.0, 45.0, 120.0
ORDER = ["gx", "gy", "gz", "mx", "my", "mz", "vsup", "temp"]
SLOT, FRAMES = 0.001, 50
r = math.radians

def sensors(phi):
    th, al, di = r(INC), r(AZI), r(DIP)
    cp, sp, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    ca, sa, cd, sd = math.cos(al), math.sin(al), math.cos(di), math.sin(di)
    return {
        "gx": -cp * st, "gy": sp * st, "gz": ct,
        "mx": B * (-sd * cp * st + cd * (ca * ct * cp - sp * sa)),
        "my": B * (sd * sp * st - cd * (ca * ct * sp + cp * sa)),
        "mz": B * (cd * ca * st + sd * ct), "vsup": 24.0, "temp": 85.0,
    }

out = open(sys.argv[1], "w") if len(sys.argv) > 1 else sys.stdout
out.write("# ideal probe, inc 45 deg, azi 120 deg, sine torsion 30+30 sin(2 pi 2 Hz t) deg, variant 1, 1 ms slots\n")
out.write("t_s,channel,value\n")
for n in range(FRAMES):
    for k, ch in enumerate(ORDER):
        t = (n * len(ORDER) + k) * SLOT
        phi = r(30.0 + 30.0 * math.sin(2 * math.pi * 2.0 * t))
        out.write(f"{t:.6f},{ch},{sensors(phi)[ch]:.10g}\n")
