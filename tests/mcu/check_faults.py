#!/usr/bin/python3
"""Fault injection on an MCU image (docs/mcu-watchdog.md): the deadline monitor and the watchdog.

    check_faults.py overrun --dir DIR --core C --frame N
        After `run_image.sh --append "slow=N"` ran in DIR (so the image completed and matched the
        host replay): every method counted exactly one missed deadline (`deadline … misses 1`,
        worst_us ≥ the injected busy time) and one overrun (`frames … overruns 1`); in the raw
        frames and in the frames CSV, frame N+1 carries OVERRUN and no other frame does.
    check_faults.py watchdog --machine M --elf ELF --core C --frame N --workdir DIR [--timeout S]
        Runs the image with `none hang=N` (fails on a QEMU that does not end within the timeout).
        First boot: `reset_cause <core> power_on`, then one `WATCHDOG <core> frame=N pc=0x…` line
        whose pc lies in mwd_inject_hang, before any `mwd-probe: done`. The watchdog resets the core
        (SYSRESETREQ); the second boot reads the record kept in .noinit: `reset_cause <core>
        watchdog frame=N pc=0x<the same> resets 1`, ignores the fault words, runs the table
        through (`mwd-probe: done`, exit status 0), and every MWD_Health frame of its CAN log
        carries ResetCount 1.
    check_faults.py record --machine M --elf ELF --core C --workdir DIR [--timeout S]
        The boot's reading of the reset record, with the record's RAM set before the first boot
        (QEMU `-device loader` at g_reset_record's address from arm-none-eabi-nm): a record whose
        check word is wrong (and whose count is 0xFFFFFFFF) is power-on RAM: `reset_cause <core>
        power_on` and ResetCount 0 on CAN; a valid record (frame 5, pc 0x1234, count 7) is read:
        `reset_cause <core> watchdog frame=5 pc=0x00001234 resets 7` and ResetCount 7.
    check_faults.py realtime --machine M --elf ELF --workdir DIR --core C [--shift S] [--methods "none auto"]
        The methods run with the word quiet at -icount shift=S (2^S ns an instruction; 6: 15.6 M
        instructions a second, the M0's 16 MHz): 240 frames each, no late conversion, no lost frame,
        no missed deadline.
    check_faults.py words --machine M --elf ELF --workdir DIR [--timeout S] [--refused-methods "resample"]
        Malformed or unknown words, and the methods the image is built without, are refused (FATAL,
        exit status 1) before any frame runs; `none frames=20 quiet` runs clean and leaves the
        outputs with their headers only.
    check_faults.py tickwrap --dir DIR --core C
        After `run_image.sh --append "none auto tickwrap"` ran in DIR (so the image completed,
        matched the host replay and flagged no frame TIME_ORDER): the image started its clock just
        before the 32-bit tick count's wrap (the `tickwrap:` line gives the wrap's instant W, as
        after 59.65 h of running), every method's run crossed it (first conversion before W, last
        after) with every conversion instant later than the one before, and no raw frame carries
        TIME_ORDER.
    check_faults.py budget --dir DIR --core C [--methods auto] --mean-max N [--max-ratio 3]
        After run_image.sh ran in DIR (-icount shift=0: one instruction a ns), the image's
        `insns_per_frame_total <core> <method> mean <N> max <M>` line (the frame's whole work, CAN
        packing included; docs/mcu-time-budget.md) of each method: mean ≤ N and max ≤ ratio × mean.
Exit 1 with a message on the first failed check.
"""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys

OVERRUN = 1 << 26
TIME_ORDER = 1 << 25
CHANNELS = ("gx", "gy", "gz", "mx", "my", "mz", "vsup", "temp")
HEALTH_ID = 0x18D00080  # MWD_Health, node 0 (firmware/can/mwd_probe.dbc); ResetCount is byte 5


def fail(msg):
    print(f"check_faults: FAIL: {msg}")
    sys.exit(1)


def qemu(machine, elf, append, workdir, timeout, extra=(), shift=0):
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    cmd = ["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-serial", "none",
           "-semihosting-config", "enable=on,target=native", "-icount", f"shift={shift},sleep=off",
           "-kernel", os.path.abspath(elf), "-append", append, *extra]
    try:
        p = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        fail(f"QEMU did not end within {timeout} s with -append '{append}' (no watchdog?)")
    console = p.stdout + p.stderr
    open(os.path.join(workdir, "console.txt"), "w").write(console)
    print(f"$ qemu-system-arm -M {machine} … -append '{append}'  → exit status {p.returncode}")
    print(console, end="")
    return p.returncode, console


def run_counts(console, core, meth):
    """A method's `frames` and `deadline` lines: (frames, late, dropped, overruns, lost, budget_us,
    worst_us, misses)."""
    fm = re.search(rf"^frames {re.escape(core)} {meth} (\d+) late (\d+) dropped (\d+) overruns (\d+) lost (\d+)$",
                   console, re.M)
    dm = re.search(rf"^deadline {re.escape(core)} {meth} budget_us (\d+) worst_us (\d+) misses (\d+)$", console, re.M)
    if not fm or not dm:
        fail(f"{meth}: no frames/deadline line")
    return tuple(int(x) for x in fm.groups() + dm.groups())


def check_overrun(a):
    console = open(os.path.join(a.dir, "console.txt")).read()
    m = re.search(r"^fault slow frame=(\d+) busy_us (\d+)$", console, re.M)
    if not m or int(m.group(1)) != a.frame:
        fail(f"no 'fault slow frame={a.frame}' line")
    busy_us = int(m.group(2))
    methods = re.findall(rf"^insns_per_frame {re.escape(a.core)} (\S+) ", console, re.M)
    if not methods:
        fail("no method ran")
    for meth in methods:
        _, _, _, overruns, _, budget, worst, misses = run_counts(console, a.core, meth)
        if overruns != 1:
            fail(f"{meth}: sampler overruns {overruns}, expected 1")
        if misses != 1 or worst < busy_us or worst <= budget:
            fail(f"{meth}: deadline misses {misses} worst_us {worst} (budget {budget}, busy {busy_us}); expected 1 miss")
        raw = [r for r in csv.DictReader(open(os.path.join(a.dir, f"raw_{meth}.csv")))]
        flagged = [int(r["seq"]) for r in raw if int(r["flags"]) & OVERRUN]
        if flagged != [a.frame + 1]:
            fail(f"{meth}: raw frames with OVERRUN {flagged[:10]}, expected [{a.frame + 1}]")
        rows = [r for r in csv.DictReader(open(os.path.join(a.dir, f"frames_{meth}.csv")))]
        fl = [int(r["seq"]) for r in rows if int(r["flags"]) & OVERRUN]
        if not fl or any(s != a.frame + 1 for s in fl):
            fail(f"{meth}: frames CSV rows with OVERRUN at seq {fl[:10]}, expected only {a.frame + 1}")
        if any("OVERRUN" in r["flag_names"] for r in rows if int(r["seq"]) != a.frame + 1):
            fail(f"{meth}: OVERRUN named on another row")
        print(f"check_faults: {meth}: deadline missed once (worst {worst} us > budget {budget} us), "
              f"overruns 1, OVERRUN on frame {a.frame + 1} only ({len(raw)} raw frames, {len(rows)} rows)")
    print(f"check_faults: PASS (overrun, {a.core}, slow={a.frame})")


def check_tickwrap(a):
    console = open(os.path.join(a.dir, "console.txt")).read()
    m = re.search(r"^tickwrap: the clock starts (\d+) ticks before its 32-bit tick count wraps, at ns (\d+)$",
                  console, re.M)
    if not m:
        fail("no 'tickwrap:' line (the image did not take the word tickwrap)")
    wrap_ns = int(m.group(2))
    methods = re.findall(rf"^insns_per_frame {re.escape(a.core)} (\S+) ", console, re.M)
    if not methods:
        fail("no method ran")
    for meth in methods:
        raw = [r for r in csv.DictReader(open(os.path.join(a.dir, f"raw_{meth}.csv")))]
        if not raw:
            fail(f"{meth}: no raw frame")
        # Frame by frame, each frame's instants in time order (the poll sequence's order).
        t = [x for r in raw for x in sorted(int(r[f"{c}_t_ns"]) for i, c in enumerate(CHANNELS)
                                              if int(r["present"]) >> i & 1)]
        back = [i for i in range(1, len(t)) if t[i] <= t[i - 1]]
        if back:
            i = back[0]
            fail(f"{meth}: conversion instant {t[i]} ns not after {t[i - 1]} ns ({len(back)} such)")
        if not t[0] < wrap_ns < t[-1]:
            fail(f"{meth}: the run ({t[0]}..{t[-1]} ns) did not cross the wrap at {wrap_ns} ns")
        flagged = [int(r["seq"]) for r in raw if int(r["flags"]) & TIME_ORDER]
        if flagged:
            fail(f"{meth}: raw frames with TIME_ORDER {flagged[:10]}")
        print(f"check_faults: {meth}: {len(raw)} frames across the tick count's wrap at {wrap_ns} ns "
              f"({t[0]}..{t[-1]} ns), every conversion instant increasing, no TIME_ORDER")
    print(f"check_faults: PASS (tickwrap, {a.core})")


def hang_range(elf):
    out = subprocess.run(["arm-none-eabi-nm", "-S", elf], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) == 4 and f[3] == "mwd_inject_hang":
            lo = int(f[0], 16) & ~1
            return lo, lo + int(f[1], 16)
    fail("mwd_inject_hang not in the image")


def check_watchdog(a):
    rc, console = qemu(a.machine, a.elf, f"none hang={a.frame}", a.workdir, a.timeout)
    lines = re.findall(r"^WATCHDOG (\S+) frame=(\d+) pc=0x([0-9A-F]{8})$", console, re.M)
    if len(lines) != 1:
        fail(f"{len(lines)} WATCHDOG lines, expected 1")
    core, frame, pc = lines[0][0], int(lines[0][1]), int(lines[0][2], 16)
    if core != a.core or frame != a.frame:
        fail(f"WATCHDOG {core} frame={frame}, expected {a.core} frame={a.frame}")
    lo, hi = hang_range(a.elf)
    if not lo <= pc < hi:
        fail(f"stacked pc 0x{pc:08X} not in mwd_inject_hang [0x{lo:08X}, 0x{hi:08X})")
    first, _, second = console.partition(f"WATCHDOG {core} frame=")
    if f"reset_cause {a.core} power_on" not in first or "mwd-probe: done" in first:
        fail("the first boot did not say 'reset_cause ... power_on', or completed although its work hung")
    want = f"reset_cause {a.core} watchdog frame={a.frame} pc=0x{pc:08X} resets 1"
    if not re.search(rf"^{re.escape(want)}$", second, re.M):
        fail(f"after the watchdog: no '{want}' line (the reset record was not read at boot)")
    if "fault words ignored after a watchdog reset" not in second or "mwd-probe: done" not in second or rc != 0:
        fail(f"the second boot did not run through (exit status {rc}, expected 0 and 'mwd-probe: done')")
    health = health_reset_counts(a.workdir)
    if not health or any(v != 1 for v in health):
        fail(f"MWD_Health ResetCount after one watchdog reset: {health}, expected all 1")
    print(f"check_faults: PASS (watchdog, {a.core}: frame={frame}, pc in mwd_inject_hang, reset record read at "
          f"boot, {len(health)} Health frames with ResetCount 1, exit status {rc})")


def health_reset_counts(workdir):
    """ResetCount of every MWD_Health frame in the run's CAN log of method none."""
    counts = []
    for ln in open(os.path.join(workdir, "can_none.log")):
        f = ln.split()
        if len(f) == 3 and "#" in f[2]:
            cid, data = f[2].split("#")
            if int(cid, 16) == HEALTH_ID:
                counts.append(int(data[10:12], 16))
    return counts


def check_record(a):
    nm = subprocess.run(["arm-none-eabi-nm", a.elf], capture_output=True, text=True, check=True).stdout
    addr = [int(ln.split()[0], 16) for ln in nm.splitlines() if ln.endswith("g_reset_recordE")]
    if len(addr) != 1:
        fail("g_reset_record not found in the image's symbols")
    magic = 0x57444F47
    cases = [  # (magic, check, frame, pc, count) → the reset_cause line, ResetCount
        ((magic, 0, 5, 0x1234, 0xFFFFFFFF), f"reset_cause {a.core} power_on", 0),
        ((magic, magic ^ 0xFFFFFFFF, 5, 0x1234, 7), f"reset_cause {a.core} watchdog frame=5 pc=0x00001234 resets 7", 7),
    ]
    for words, want, count in cases:
        extra = []
        for k, w in enumerate(words):
            extra += ["-device", f"loader,addr=0x{addr[0] + 4 * k:x},data=0x{w:x},data-len=4"]
        rc, console = qemu(a.machine, a.elf, "none", a.workdir, a.timeout, extra)
        first = console.splitlines()[0] if console else ""
        if first != want:
            fail(f"record {[hex(w) for w in words]}: first line '{first}', expected '{want}'")
        if rc != 0 or "mwd-probe: done" not in console:
            fail(f"record {[hex(w) for w in words]}: the run did not complete (exit status {rc})")
        got = health_reset_counts(a.workdir)
        if not got or any(v != count for v in got):
            fail(f"record {[hex(w) for w in words]}: MWD_Health ResetCount {got}, expected all {count}")
    print(f"check_faults: PASS (record, {a.core}: garbage RAM is power-on with ResetCount 0; a valid record "
          f"is read, ResetCount 7)")


def check_words(a):
    # --refused-methods: the methods this image is built without (the M0: resample), refused at
    # configuration like any bad word, also after one it has.
    refused = [f"none {m}" for m in a.refused_methods.split()]
    for words in ["slow=", "slow=x1", "hang=99999", "frames=3 hang=3", "slowly=3", "bogus"] + refused:
        rc, console = qemu(a.machine, a.elf, words, a.workdir, a.timeout)
        if rc != 1 or "FATAL" not in console or "insns_per_frame" in console:
            fail(f"'{words}' was not refused (exit status {rc})")
    # quiet: the run goes through with its counts, and the outputs keep their headers only.
    rc, console = qemu(a.machine, a.elf, "none frames=20 quiet", a.workdir, a.timeout)
    if rc != 0 or "quiet: no per-frame output" not in console or \
            not re.search(r"^frames \S+ none 20 late \d+ dropped 0 overruns 0 lost 0$", console, re.M):
        fail(f"'none frames=20 quiet' did not run clean (exit status {rc})")
    for name in ("frames_none.csv", "raw_none.csv", "can_none.log"):
        lines = open(os.path.join(a.workdir, name)).read().splitlines()
        if len(lines) > 1:
            fail(f"quiet: {name} has {len(lines)} lines, expected its header only")
    print("check_faults: PASS (words)")


def check_realtime(a):
    """The methods run quiet at -icount shift=S (2^S ns an instruction): every frame through, no
    late conversion, no lost frame, no missed deadline."""
    methods = a.methods.split()
    rc, console = qemu(a.machine, a.elf, " ".join(methods + ["quiet"]), a.workdir, a.timeout, shift=a.shift)
    if rc != 0 or "mwd-probe: done" not in console:
        fail(f"the run at shift={a.shift} did not end clean (exit status {rc})")
    for meth in methods:
        frames, late, dropped, overruns, lost, budget, worst, misses = run_counts(console, a.core, meth)
        if frames != 240 or late or dropped or overruns or lost or misses or worst > budget:
            fail(f"{meth} at shift={a.shift}: frames {frames} late {late} overruns {overruns} "
                 f"misses {misses} worst_us {worst} (budget {budget})")
        print(f"check_faults: {meth} at {2 ** a.shift} ns an instruction: 240 frames, no late conversion, "
              f"no miss, worst {worst} us of {budget}")
    print(f"check_faults: PASS (realtime, {a.core})")


def check_budget(a):
    """The whole frame's instructions of each method, from run_image.sh's console in DIR."""
    console = open(os.path.join(a.dir, "console.txt"), encoding="utf-8", errors="replace").read()
    for meth in a.methods.split():
        m = re.search(rf"^insns_per_frame_total {re.escape(a.core)} {meth} mean (\d+) max (\d+)$", console, re.M)
        if not m:
            fail(f"no insns_per_frame_total line for {meth} in {a.dir}/console.txt")
        mean, worst = int(m.group(1)), int(m.group(2))
        print(f"check_faults: {a.core} {meth}: whole frame mean {mean} (budget {a.mean_max}), "
              f"max {worst} ({worst / mean:.2f}x the mean, limit {a.max_ratio}x)")
        if mean > a.mean_max:
            fail(f"{meth}: mean {mean} instructions a frame over the budget {a.mean_max}")
        if worst > a.max_ratio * mean:
            fail(f"{meth}: worst frame {worst} over {a.max_ratio} x the mean {mean}")
    print(f"check_faults: PASS (budget, {a.core})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["overrun", "watchdog", "record", "words", "realtime", "tickwrap", "budget"])
    ap.add_argument("--mean-max", type=int)
    ap.add_argument("--max-ratio", type=float, default=3.0)
    ap.add_argument("--shift", type=int, default=6)
    ap.add_argument("--methods", default="none")
    ap.add_argument("--refused-methods", default="")
    ap.add_argument("--dir")
    ap.add_argument("--core")
    ap.add_argument("--frame", type=int)
    ap.add_argument("--machine")
    ap.add_argument("--elf")
    ap.add_argument("--workdir")
    ap.add_argument("--timeout", type=float, default=120)
    a = ap.parse_args()
    {"overrun": check_overrun, "watchdog": check_watchdog, "record": check_record, "words": check_words,
     "realtime": check_realtime, "tickwrap": check_tickwrap, "budget": check_budget}[a.mode](a)


if __name__ == "__main__":
    main()
