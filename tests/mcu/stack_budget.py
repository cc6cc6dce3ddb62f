#!/usr/bin/python3
"""Worst-case stack of an MCU image from GCC's call-graph files (-fcallgraph-info=su: one .ci file
per object, every function's frame size and its calls), checked against the board's stack size.

    stack_budget.py --objects DIR --stack-size N [--report OUT] [--external-bytes B]

Roots: the reset handler's callee `mwd_firmware_main` and every interrupt handler (which can
nest on top of the deepest main path: their worst cases are added). An indirect call (the HAL's
virtual functions) counts as the deepest function that is a virtual method in the graph. A
function outside the project's objects (libm, libgcc, newlib) has no frame information; it is
charged `--external-bytes` (default 256) on top of the caller. Recursion or a dynamic frame fails
the check: the worst case would be unbounded. Exit 1 if the worst case exceeds the stack size.
"""
import argparse
import glob
import os
import re
import sys

NODE = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"(.*)\}')
EDGE = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SIZE = re.compile(r"\\n(\d+) bytes \(([a-z,]+)\)")
# label substring -> (bytes pushed, the function its assembly calls); see main().
NAKED = {
    "detail::mul_raw_thumb1(": (36, "mwd_q32_mul_raw_c"),
    "detail::add_raw_thumb1(": (12, "mwd_q32_add_raw_c"),
}


def short(title):
    return title.split(":", 1)[1] if ":" in title and title.startswith("/") else title


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--objects", required=True)
    ap.add_argument("--stack-size", required=True)
    ap.add_argument("--report")
    ap.add_argument("--external-bytes", type=int, default=256)
    a = ap.parse_args()
    limit = int(a.stack_size, 0)
    frames, kinds, labels, calls = {}, {}, {}, {}
    files = glob.glob(os.path.join(a.objects, "**", "*.ci"), recursive=True)
    if not files:
        sys.exit(f"stack_budget: no .ci files under {a.objects} (build with -fcallgraph-info=su)")
    for f in files:
        for line in open(f):
            m = NODE.match(line)
            if m:
                name = short(m.group(1))
                labels[name] = m.group(2)
                s = SIZE.search(m.group(2))
                if s:
                    frames[name] = int(s.group(1))
                    kinds[name] = s.group(2)
                continue
            m = EDGE.match(line)
            if m:
                calls.setdefault(short(m.group(1)), []).append(short(m.group(2)))
    # Naked assembly functions (algo/include/mwd/algo/fixed.hpp, armv6-m): GCC reports 0 bytes
    # for them and does not see the calls inside the assembly. Their pushes and calls, from the
    # assembly (keep in step with it): × pushes r0-r7 and lr (36 bytes) and on its way out calls
    # mwd_q32_mul_raw_c; + pushes r4, r5 and lr (12 bytes) and calls mwd_q32_add_raw_c. Charged
    # as frame + callee (an over-estimate: the call is made with 8 bytes left on the stack).
    problems = []
    for n, label in labels.items():
        known = False
        for key, (nbytes, callee) in NAKED.items():
            if key in label:
                known = True
                frames[n] = max(frames.get(n, 0), nbytes)
                kinds.setdefault(n, "static")
                if callee:
                    calls.setdefault(n, []).append(callee)
        # A new assembly kernel (named *_thumb1 by convention) must be entered in NAKED.
        if not known and "_thumb1(" in label and frames.get(n) == 0:
            problems.append(f"{n}: a 0-byte *_thumb1 function not in NAKED (naked assembly?)")
    for n, k in kinds.items():
        if k != "static":
            problems.append(f"{n}: {k} stack frame")
    virtuals = [n for n in frames if labels.get(n, "").startswith("virtual ")]
    memo, onpath = {}, set()

    def depth(n):
        if n in memo:
            return memo[n]
        if n in onpath:
            problems.append(f"recursion through {n}")
            return (0, [])
        if n == "__indirect_call":
            onpath.add(n)
            best = max((depth(v) for v in virtuals), default=(a.external_bytes, ["(no virtuals)"]))
            onpath.discard(n)
            memo[n] = (best[0], [n] + best[1])
            return memo[n]
        if n not in frames:
            memo[n] = (a.external_bytes, [n + " (external)"])
            return memo[n]
        onpath.add(n)
        best, path = 0, []
        for c in calls.get(n, []):
            d, p = depth(c)
            if d > best:
                best, path = d, p
        onpath.discard(n)
        memo[n] = (frames[n] + best, [n] + path)
        return memo[n]

    main_fn = "mwd_firmware_main"
    if main_fn not in frames:
        sys.exit(f"stack_budget: {main_fn} not found in the call graph")
    reset = frames.get("Reset_Handler", 0)
    md, mpath = depth(main_fn)
    handlers = [n for n in frames if n.endswith("_Handler") and n != "Reset_Handler"]
    isr = 0
    isr_name = ""
    for h in handlers:
        d, _ = depth(h)
        if d > isr:
            isr, isr_name = d, h
    # Exception entry pushes 8 words (32 bytes), 26 words (104) with the FP context on an M4F.
    exc_frame = 104
    total = reset + md + isr + exc_frame
    lines = [
        f"worst-case stack: {total} bytes of {limit} ({100.0 * total / limit:.1f} %)",
        f"  main path {md} bytes: " + " -> ".join(p.split("(")[0] for p in mpath[:12]) + (" ..." if len(mpath) > 12 else ""),
        f"  + reset handler {reset}, deepest interrupt handler {isr} ({isr_name}), exception frame {exc_frame}",
        f"  functions with frame information: {len(frames)}; external functions charged {a.external_bytes} bytes each",
    ]
    if problems:
        lines.append("  PROBLEMS: " + "; ".join(sorted(set(problems))[:10]))
    text = "\n".join(lines) + "\n"
    if a.report:
        open(a.report, "w").write(text)
    print(text, end="")
    if problems or total > limit:
        print(f"stack_budget: FAIL: worst case {total} > stack {limit}" if total > limit else
              "stack_budget: FAIL: unbounded stack", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
