#!/usr/bin/env bash
# Line coverage of algo/, firmware/ and surface/ in the host build (docs/coverage.md).
# Configures and builds the coverage preset (Debug, -O0 --coverage: MWD_COVERAGE=ON, no fuzzers),
# zeroes the counters, runs ctest --preset coverage (which leaves out the labels fuzz, lint, mcu
# and kernel and the ARM cross-build test), then gcovr over algo/, firmware/ and surface/ only.
# Prints the per-directory and per-file tables and the TOTAL; writes build/coverage/coverage.txt,
# coverage.xml (Cobertura), coverage.json (gcovr's data) and html/index.html.
# Lists the sources of those directories that the host build never compiles (MCU-only, Linux-only):
# they are outside the host figure, and the report says so.
# Exits non-zero if a test fails or the total line coverage is below MWD_COVERAGE_MIN (default 85).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=build/coverage
min=${MWD_COVERAGE_MIN:-85}
jobs=${MWD_COVERAGE_JOBS:-2}

command -v gcovr >/dev/null || { echo "coverage: gcovr missing (apt-get install gcovr; scripts/setup.sh)" >&2; exit 2; }

nice cmake --preset coverage
nice cmake --build --preset coverage -j"$jobs"
# Counters from an earlier run would add up: start from zero.
find "$out" -name '*.gcda' -delete
# A failing test fails the script, but only after the report (so the figures are still seen).
test_rc=0
nice ctest --preset coverage -j"$jobs" || test_rc=$?

# Only the three directories; the rest (tests/, host_sim/, hal/, build/, Eigen and /usr) is out.
# gcovr's filters are regular expressions on absolute paths.
re_root=$(printf '%s' "$root" | sed 's/[].[^$*+?(){}|\\]/\\&/g')
filters=(--root "$root"
         --filter "$re_root/(algo|firmware|surface)/"
         --exclude "$re_root/(tests|build)/" --exclude '/usr/')

# gcov runs into gcovr's JSON, then every report from it. tests/ builds test_fixed.cpp twice, the
# second time with MWD_FIXED_PORTABLE_ONLY (fixed.hpp's uint64 paths instead of __int128): there
# the same functions of fixed.hpp sit at other lines, which gcovr 5.2 cannot merge (assertion in
# merge_function). So that object directory gets its own pass, its per-function records (not used
# by a line figure) are dropped, and its line counts are added to the rest. No -j: gcovr 5.2's
# parallel gcov runs write the same .gcov names and race (then hang).
portable=$out/tests/CMakeFiles/mwd_fixed_portable_tests.dir
mapfile -t objdirs < <(find "$out" -type d -path '*/CMakeFiles/*.dir' ! -path "$portable")
nice gcovr "${filters[@]}" --json "$out/coverage-main.json" "${objdirs[@]}"
tracefiles=(--add-tracefile "$out/coverage-main.json")
if [ -d "$portable" ]; then
  nice gcovr "${filters[@]}" --json "$out/coverage-portable.json" "$portable"
  python3 - "$out/coverage-portable.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
for f in d["files"]:
    f["functions"] = []
json.dump(d, open(sys.argv[1], "w"))
PY
  tracefiles+=(--add-tracefile "$out/coverage-portable.json")
fi
gcovr --root "$root" "${tracefiles[@]}" --json "$out/coverage.json"
mkdir -p "$out/html"
gcovr --root "$root" --add-tracefile "$out/coverage.json" \
  --txt "$out/coverage-files.txt" --cobertura "$out/coverage.xml" \
  --html-details "$out/html/index.html" --json-summary "$out/coverage-summary.json"

python3 - "$root" "$out" <<'EOF' | tee "$out/coverage.txt"
import json, os, subprocess, sys
root, out = sys.argv[1], sys.argv[2]
summary = json.load(open(os.path.join(out, "coverage-summary.json")))
files = {f["filename"]: f for f in summary["files"]}

def pct(c, t):
    return 100.0 * c / t if t else 100.0

def table(title, rows):
    print(title)
    print(f"  {'':60s} {'lines':>7s} {'covered':>8s} {'cover':>7s}")
    for name, c, t in rows:
        print(f"  {name:60s} {t:7d} {c:8d} {pct(c, t):6.1f}%")
    print()

by_top, by_dir = {}, {}
for name, f in files.items():
    top = name.split("/")[0]
    d = os.path.dirname(name)
    for agg, key in ((by_top, top), (by_dir, d)):
        c, t = agg.get(key, (0, 0))
        agg[key] = (c + f["line_covered"], t + f["line_total"])

print("Line coverage of algo/, firmware/, surface/ (host build, preset coverage; docs/coverage.md)")
print()
table("Per top-level directory:", [(k, *by_top[k]) for k in sorted(by_top)])
table("Per directory:", [(k + "/", *by_dir[k]) for k in sorted(by_dir)])
table("Per file:", [(k, files[k]["line_covered"], files[k]["line_total"]) for k in sorted(files)])

# The sources of the three directories that the host build does not compile at all.
tracked = subprocess.run(["git", "-C", root, "ls-files", "algo", "firmware", "surface"],
                         capture_output=True, text=True, check=True).stdout.split()
reasons = [("firmware/app/mcu_main.cpp", "MCU image only (cortex-m4f/cortex-m0 presets, tested under QEMU: label mcu)"),
           ("firmware/app/heap_probe.cpp", "MCU link check only (must fail to link: test mcu_*_no_heap)"),
           ("firmware/linux/", "Linux board only (linux-host/linux-sbc presets, label linux/kernel)")]
# The compiler's dependency files say which sources some host object was built from.
compiled = set()
for d, _, names in os.walk(out):
    for n in names:
        if n.endswith(".o.d"):
            for tok in open(os.path.join(d, n), errors="replace").read().replace("\\\n", " ").split():
                if tok.startswith(root + "/"):
                    compiled.add(os.path.relpath(tok, root))
missing = [p for p in tracked if p.endswith((".cpp", ".hpp", ".h")) and p not in files]
no_code = [p for p in missing if p in compiled]
never = [p for p in missing if p not in compiled]
if no_code:
    print("Compiled in the host build, no executable lines (declarations, constants, tables):")
    for p in no_code:
        print(f"  {p}")
    print()
if never:
    print("Not compiled in the host build (outside the figure above):")
    for p in never:
        why = next((r for k, r in reasons if p == k or (k.endswith("/") and p.startswith(k))),
                   "not built or not included by any host target")
        n = sum(1 for _ in open(os.path.join(root, p), errors="replace"))
        print(f"  {p:44s} {n:5d} source lines  {why}")
    print()

c, t = summary["line_covered"], summary["line_total"]
print(f"TOTAL line coverage (algo+firmware+surface, host build): {c}/{t} = {pct(c, t):.1f}%")
EOF
echo "coverage: reports in $out/coverage.txt, $out/coverage.xml, $out/html/index.html"

if [ "$test_rc" -ne 0 ]; then
  echo "coverage: ctest failed (exit $test_rc)" >&2
  exit "$test_rc"
fi
# The gate: gcovr's own check on the same data.
# Its text report goes to a file of the build: gcovr replaces the file it is given (given /dev/null,
# it deleted the device node and left a regular file in its place, for every later reader of it).
gcovr --root "$root" --add-tracefile "$out/coverage.json" --fail-under-line "$min" --print-summary --txt "$out/coverage-gate.txt" \
  || { echo "coverage: total line coverage below ${min} %" >&2; exit 1; }
echo "coverage: total line coverage >= ${min} %"
