#!/usr/bin/env python3
"""Per-frame instruction profile of an MCU image from a QEMU trace (scripts/mcu_profile.sh runs it).

usage: profile_trace.py TRACE ELF START_HEX END_HEX [--split N] [--top K] [--call-sites REGEX] [--callers REGEX [--callers-outside REGEX]]

TRACE is the log of `qemu-system-arm ... -d in_asm,exec,nochain -D TRACE`: in_asm lists each
translated block's instructions, exec logs every execution of a block (nochain: every one).
A frame's window opens at the block at START (the return address of the counts() call before
Probe::process) and closes at END (the entry of Probe::emit: the frame's result, before the CAN
packing), as the image's own SysTick figure does; frames without a result (the method's latency)
are left out. Under -icount QEMU also translates blocks cut short at a given instruction count
(cflags' count field: before an interrupt that is due, or a single I/O instruction) at the same pc;
each pc keeps its longest listing and an execution counts the cflags' limit of it when there is one. Windows above --split instructions (default
15000) are listed apart (frames that took the Gauss-Newton path), and each group is attributed
per function and per source line with addr2line (inlined code: the innermost function and line).
--call-sites REGEX: also the instructions per frame by source line of the functions whose names
match REGEX, callees included: each call charged to the line of its call instruction, the
function's own code to its line (inlined code to the line of the matching function that it is
inlined into) -- where a function's time goes, line by line.
--callers REGEX: the time of the functions whose names match REGEX (callees included), by the
source line of the call that entered them (inlined callers: the innermost line) -- who calls them.
--callers-outside REGEX (with --callers): the calling line is the innermost one of the inline chain
whose file does not match REGEX ("fixed.hpp": the algorithm's line behind the inlined operator*).
"""
import argparse
import bisect
import collections
import re
import subprocess
import sys


def inline_chains(elf, addrs):
    """Per address, its inline chain from addr2line: (function, file:line) pairs, innermost first."""
    out = subprocess.run(['arm-none-eabi-addr2line', '-a', '-i', '-f', '-C', '-e', elf] + ['%x' % x for x in addrs],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    chains, fn = [], None
    for ln in out:
        if ln.startswith('0x'):
            chains.append([])
        elif chains and fn is None:
            fn = ln
        elif chains:
            chains[-1].append((fn, re.sub(r' \(discriminator \d+\)', '', ln)))
            fn = None
    return chains


def report(a, counts, nwins, where, title):
    """counts (address -> instructions) summed by where(inline chain), per frame, the top a.top."""
    addrs = sorted(counts)
    by_site = collections.Counter()
    for ad, ch in zip(addrs, inline_chains(a.elf, addrs)):
        by_site[where(ch) if ch else '??'] += counts[ad] / nwins
    print('\n-- %s (instructions per frame)' % title)
    for k, v in sorted(by_site.items(), key=lambda kv: -kv[1])[:a.top]:
        print('%8.0f  %s' % (v, k))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('trace')
    ap.add_argument('elf')
    ap.add_argument('start', help='window start address (hex)')
    ap.add_argument('end', help='window end address (hex)')
    ap.add_argument('--split', type=int, default=15000, help='instructions above which a frame is listed apart')
    ap.add_argument('--top', type=int, default=30, help='rows per listing')
    ap.add_argument('--call-sites', default=None, metavar='REGEX',
                    help='per source line of the matching functions, callees included')
    ap.add_argument('--callers', default=None, metavar='REGEX',
                    help='the matching functions\' time (callees included) by the source line that called them')
    ap.add_argument('--callers-outside', default=None, metavar='REGEX',
                    help='with --callers: the calling line is the innermost one whose file does not match REGEX '
                         '(e.g. "fixed.hpp|scalar.hpp": past the inlined arithmetic, to the algorithm\'s line)')
    a = ap.parse_args()
    try:
        sites_rx = re.compile(a.call_sites) if a.call_sites else None
        callers_rx = re.compile(a.callers) if a.callers else None
        outside_rx = re.compile(a.callers_outside) if a.callers_outside else None
    except re.error as e:
        ap.error('--call-sites/--callers/--callers-outside: not a regular expression (%s)' % e)
    if outside_rx and not callers_rx:
        ap.error('--callers-outside needs --callers')
    start, end = int(a.start, 16), int(a.end, 16)
    # Function ranges (for the inclusive listing: a shadow call stack over the executed blocks).
    syms = []
    for ln in subprocess.run(['arm-none-eabi-nm', '-C', '-S', '--defined-only', a.elf], capture_output=True,
                             text=True, check=True).stdout.splitlines():
        f = ln.split(' ', 3)
        if len(f) == 4 and f[2] in 'tTwW':
            syms.append((int(f[0], 16) & ~1, int(f[1], 16), f[3][:100]))
    syms.sort()
    sym_starts = [x[0] for x in syms]
    fn_cache = {}

    def fn_of(pc):
        if pc not in fn_cache:
            i = bisect.bisect_right(sym_starts, pc) - 1
            fn_cache[pc] = syms[i] if i >= 0 and pc < syms[i][0] + max(syms[i][1], 2) else (pc, 0, '?')
        return fn_cache[pc]
    incl = collections.Counter()  # function -> instructions inside it or its callees
    stack = []
    tb = {}  # block start -> its instruction addresses
    cur = None
    inwin = False
    wins = []
    wc, wt = None, 0
    rx_ins = re.compile(r'^0x([0-9a-f]+):')
    rx_tr = re.compile(r'^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/([0-9a-f]+)\]')
    cur_pc = None
    sites = collections.Counter()  # address of the charged instruction -> instructions
    callers = collections.Counter()  # address of the call into a --callers function -> instructions
    call_pc = []  # per stack entry: the address of the call instruction that entered it (0: none)
    last_pc = 0  # the last instruction executed
    with open(a.trace, errors='replace') as fh:
        for line in fh:
            if line.startswith('IN:'):
                cur = []
                continue
            m = rx_ins.match(line)
            if m and cur is not None:
                addr = int(m.group(1), 16)
                if not cur:
                    cur_pc = addr
                    if addr not in tb:
                        tb[addr] = cur
                cur.append(addr)
                if len(cur) > len(tb[cur_pc]):
                    tb[cur_pc] = cur  # the longest translation at a pc is the whole block
                continue
            m = rx_tr.match(line)
            if not m:
                continue
            cur = None
            pc = int(m.group(1), 16)
            if pc == start:  # a window still open had no result (the method's latency): dropped
                inwin, wc, wt = True, collections.Counter(), 0
                wincl, stack = collections.Counter(), []
            if inwin and pc == end:
                wins.append((wt, wc))
                incl.update(wincl)
                inwin = False
                continue
            if inwin and pc in tb:
                n = int(m.group(2), 16) & 0x1FF  # CF_COUNT_MASK: a block cut short at n instructions
                n = min(n, len(tb[pc])) if n else len(tb[pc])
                wc[(pc, n)] += 1
                wt += n
                f = fn_of(pc)
                if pc == f[0]:
                    stack.append(f[2])  # entry: a call
                    call_pc.append(last_pc)
                elif f[2] in stack:
                    k = len(stack) - 1 - stack[::-1].index(f[2]) + 1
                    del stack[k:]  # a return to it
                    del call_pc[k:]
                elif stack:
                    stack[-1] = f[2]  # a tail call or a jump into the middle
                else:
                    stack.append(f[2])
                    call_pc.append(0)
                for name in set(stack):
                    wincl[name] += n
                if sites_rx:
                    # The innermost matching function: its own code, or the call made from it.
                    for i in range(len(stack) - 1, -1, -1):
                        if sites_rx.search(stack[i]):
                            at = pc if i == len(stack) - 1 else call_pc[i + 1]
                            if at:
                                sites[at] += n
                            break
                if callers_rx:
                    # The outermost matching function on the stack: charged to its call instruction.
                    for i in range(len(stack)):
                        if callers_rx.search(stack[i]):
                            if call_pc[i]:
                                callers[call_pc[i]] += n
                            break
                last_pc = tb[pc][n - 1]
    if not wins:
        sys.exit('profile_trace.py: no window found (check START/END against the ELF)')
    slow = [w for w in wins if w[0] > a.split]
    fast = [w for w in wins if w[0] <= a.split]
    print('frames %d, mean %.0f instructions' % (len(wins), sum(w for w, _ in wins) / len(wins)))
    tot = sorted(w for w, _ in wins)
    print('per frame: min %d, median %d, 90th %d, max %d' % (tot[0], tot[len(tot) // 2], tot[len(tot) * 9 // 10],
                                                              tot[-1]))
    print('-- inclusive per function (instructions per frame, with its callees)')
    for k, v in incl.most_common(a.top * 2):
        print('%8.0f  %s' % (v / len(wins), k))
    if sites_rx and sites:
        # The outermost of the inline chain: the matching function's own line.
        report(a, sites, len(wins), lambda ch: ch[-1][1],
               'per source line of %s, callees included' % a.call_sites)
    if callers_rx and callers:
        # The innermost: the calling line, with its function.
        def calling(ch):
            # ch[i] = (function, file:line); innermost first. Past the files --callers-outside names.
            i = 0
            while outside_rx and i < len(ch) - 1 and outside_rx.search(ch[i][1].rsplit(':', 1)[0]):
                i += 1
            return '%s  (%s)' % (ch[i][1], ch[i][0][:60])

        report(a, callers, len(wins), calling,
               'calls of %s by the calling source line, callees included' % a.callers)
    for label, ws in (('at most %d' % a.split, fast), ('above %d' % a.split, slow)):
        if not ws:
            continue
        print('\n== %d frames %s instructions: mean %.0f' % (len(ws), label, sum(w for w, _ in ws) / len(ws)))
        per_addr = collections.Counter()
        for _, c in ws:
            for (pc, k), n in c.items():
                for addr in tb[pc][:k]:
                    per_addr[addr] += n
        addrs = sorted(per_addr)
        out = subprocess.run(['arm-none-eabi-addr2line', '-e', a.elf, '-f', '-C'] + ['%x' % x for x in addrs],
                             capture_output=True, text=True, check=True).stdout.splitlines()
        by_fn, by_line = collections.Counter(), collections.Counter()
        for i, addr in enumerate(addrs):
            fn, ln = out[2 * i], re.sub(r' \(discriminator \d+\)', '', out[2 * i + 1])
            by_fn[fn[:100]] += per_addr[addr] / len(ws)
            by_line[ln] += per_addr[addr] / len(ws)
        print('-- per function (instructions per frame)')
        for k, v in by_fn.most_common(a.top):
            print('%8.0f  %s' % (v, k))
        print('-- per source line')
        for k, v in by_line.most_common(a.top):
            print('%8.0f  %s' % (v, k))


if __name__ == '__main__':
    main()
