#!/usr/bin/python3
"""Checks an MCU image against its board's limits and the no-heap/no-exceptions/no-RTTI rules,
and writes its size report.

    check_image.py IMAGE.elf --core NAME --flash-limit 96K --ram-limit 12K --report OUT.txt

Flash = everything loaded into flash (.text incl. rodata, .ARM.exidx, the .data initialisers);
RAM = .data + .bss + .noinit (the stack is reported separately: tests/mcu/stack_budget.py). Exit 1 with a
message naming the rule if any check fails (the build step fails).
"""
import argparse
import subprocess
import sys

FORBIDDEN = {
    # allocators
    "malloc", "free", "calloc", "realloc", "_malloc_r", "_free_r", "_calloc_r", "_realloc_r", "_sbrk", "_sbrk_r",
    "_Znwj", "_Znaj",
    # exceptions
    "__cxa_throw", "__cxa_allocate_exception", "__cxa_begin_catch", "__gxx_personality_v0",
    "_Unwind_RaiseException", "__cxa_rethrow",
}


def parse_size(s):
    s = s.strip().upper()
    mult = 1
    if s.endswith("K"):
        mult, s = 1024, s[:-1]
    return int(s, 0) * mult


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("elf")
    ap.add_argument("--core", required=True)
    ap.add_argument("--flash-limit", required=True)
    ap.add_argument("--ram-limit", required=True)
    ap.add_argument("--report", required=True)
    a = ap.parse_args()
    flash_limit, ram_limit = parse_size(a.flash_limit), parse_size(a.ram_limit)
    out = subprocess.run(["arm-none-eabi-size", "-A", a.elf], check=True, capture_output=True, text=True).stdout
    sec = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 3 and f[0].startswith("."):
            sec[f[0]] = int(f[1])
    flash = sec.get(".text", 0) + sec.get(".ARM.exidx", 0) + sec.get(".data", 0)
    ram = sec.get(".data", 0) + sec.get(".bss", 0) + sec.get(".noinit", 0)
    stack = sec.get(".stack", 0)
    syms = subprocess.run(["arm-none-eabi-nm", "-C", "--defined-only", a.elf], check=True, capture_output=True,
                          text=True).stdout
    raw_syms = subprocess.run(["arm-none-eabi-nm", "--defined-only", a.elf], check=True, capture_output=True,
                              text=True).stdout
    bad = []
    for line in raw_syms.splitlines():
        f = line.split()
        if not f:
            continue
        name = f[-1]
        if name in FORBIDDEN or name.startswith("_ZTI") or name.startswith("_ZTS"):
            bad.append(name)
    del syms
    report = [
        f"image {a.elf} ({a.core})",
        f"flash {flash} bytes of {flash_limit} ({100.0 * flash / flash_limit:.1f} %): .text {sec.get('.text', 0)}, "
        f".ARM.exidx {sec.get('.ARM.exidx', 0)}, .data init {sec.get('.data', 0)}",
        f"ram   {ram} bytes of {ram_limit} ({100.0 * ram / ram_limit:.1f} %): .data {sec.get('.data', 0)}, "
        f".bss {sec.get('.bss', 0)}, .noinit {sec.get('.noinit', 0)}; stack reserved {stack}",
        "allocator/exception/RTTI symbols: " + (", ".join(sorted(bad)) if bad else "none"),
    ]
    open(a.report, "w").write("\n".join(report) + "\n")
    print("\n".join(report))
    ok = True
    if flash > flash_limit:
        print(f"check_image: FAIL: flash {flash} > limit {flash_limit}", file=sys.stderr)
        ok = False
    if ram > ram_limit:
        print(f"check_image: FAIL: data+bss {ram} > limit {ram_limit}", file=sys.stderr)
        ok = False
    if bad:
        print("check_image: FAIL: the image links allocator/exception/RTTI symbols: " + ", ".join(sorted(bad)),
              file=sys.stderr)
        ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
