#!/usr/bin/env python3
"""Every row of docs/fault-catalogue.md names tests, and every named test exists.

A name is `Suite.Name` or `Suite/N.Name` (a gtest in tests/**/*.cpp: TEST, TEST_F, TEST_P or a
TYPED_TEST) or a ctest name registered by add_test(NAME ...) in a CMakeLists.txt under tests/
(${MWD_MCU_CORE} expanded to both cores, a foreach() loop's variable to each of its values).
Exit 0 if every row of every table has at least one test and all exist; else 1 with the list.
"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
catalogue = root / "docs" / "fault-catalogue.md"

gtests = set()
for src in (root / "tests").rglob("*.cpp"):
    text = src.read_text(errors="replace")
    for m in re.finditer(r"\b(?:TEST|TEST_F|TEST_P|TYPED_TEST|TYPED_TEST_P)\(\s*(\w+)\s*,\s*(\w+)\s*\)", text):
        gtests.add((m.group(1), m.group(2)))

ctests = set()
for cm in (root / "tests").rglob("CMakeLists.txt"):
    text = cm.read_text(errors="replace")
    # foreach(var a b c) ... endforeach(): ${var} in the names registered inside takes each value.
    loops = [(m.start(), m.end(), m.group(1), m.group(2).split())
             for m in re.finditer(r"foreach\(\s*(\w+)\s+([^)]*)\)(?:.|\n)*?endforeach\(\)", text)]
    for m in re.finditer(r"add_test\(\s*NAME\s+([^\s)]+)", text):
        names = [m.group(1)]
        for start, end, var, values in loops:
            if start <= m.start() < end and "${%s}" % var in m.group(1):
                names = [n.replace("${%s}" % var, v) for n in names for v in values]
        if any("${MWD_MCU_CORE}" in n for n in names):
            names = [n.replace("${MWD_MCU_CORE}", c) for n in names for c in ("cortex-m4f", "cortex-m0")]
        ctests.update(names)


def exists(name):
    if name in ctests:
        return True
    m = re.fullmatch(r"(\w+)(?:/\d+)?\.(\w+)", name)
    return bool(m) and (m.group(1), m.group(2)) in gtests


problems, rows, names = [], 0, 0
section = None
for lineno, line in enumerate(catalogue.read_text().splitlines(), 1):
    if line.startswith("## "):
        section = line[3:]
    if not line.startswith("|") or re.match(r"^\|[-| ]+\|$", line):
        continue
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    if cells and cells[-1] == "tests":
        continue  # a header row
    rows += 1
    tests = re.findall(r"`([^`]+)`", cells[-1])
    if not tests:
        problems.append(f"line {lineno} ({section}): the row names no test")
    for t in tests:
        names += 1
        if not exists(t):
            problems.append(f"line {lineno} ({section}): no test named {t}")

print(f"fault catalogue: {rows} rows, {names} test names, {len(gtests)} gtests and {len(ctests)} ctests known")
for p in problems:
    print("  " + p)
sys.exit(1 if problems or rows == 0 else 0)
