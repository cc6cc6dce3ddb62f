#!/usr/bin/env python3
"""The include rules between the layers of the tree (ctest include_rules, S11).

    hal  <-  firmware  <-  boards  <-  applications;   algo sealed

Every C/C++ source file of the tree is classified by its folder (table LAYERS); each `#include` is
resolved to a file of the tree when it names one (relative to the including file for "..." includes,
then against every `include/` folder, then, for "..." only, by path suffix, as some targets also
see firmware/app, firmware/linux or host_sim/src) and otherwise counts as an outside header (the
C++ standard library, Eigen, the system). Then RULES apply; the CMakeLists.txt of algo, hal and the
firmware core are held to LINKS. Every #include line counts, also in comments and #if blocks.

    python3 scripts/check_includes.py [ROOT]     check the tree at ROOT (default: this script's repo)
    python3 scripts/check_includes.py --self-test  a fake tree with one violation of each rule

Exit 0 when the tree keeps every rule; 1 with one line per violation (file:line, the header, the
rule broken); 2 on a usage error. Standard library only.
"""
import os
import re
import sys
import tempfile

SOURCE_EXT = (".h", ".hh", ".hpp", ".hxx", ".c", ".cc", ".cpp", ".cxx", ".ipp", ".inl", ".tpp")
SKIP_DIRS = {"build", "__pycache__"}  # and every hidden folder (.git, .ci, ...)

# Folder -> (layer, part). The first matching prefix wins. The HAL's part is "include" (the generic
# interfaces) or the backend's folder; firmware/app (the MCU image) and firmware/linux
# (mwd-probe-linux) are applications, the rest of firmware/ is the portable firmware core.
LAYERS = [
    ("algo/", "algo", None),
    ("hal/include/", "hal", "include"),
    ("hal/", "hal", "backend"),
    ("firmware/app/", "app", None),
    ("firmware/linux/", "app", None),
    ("firmware/", "firmware", None),
    ("boards/", "boards", None),
    ("host_sim/", "app", None),
    ("surface/", "app", None),
    ("bench/", "app", None),
    ("tests/", "app", None),
]

# The rule table. A layer's include of a tree header must be allowed by its first rule; the HAL's
# and the firmware's second rule narrows which HAL folders; the "-external" rules bound what a
# layer takes from outside the tree. Applications (firmware/app, firmware/linux, host_sim, surface,
# bench, tests) may include every layer, boards included, and each other.
RULES = {
    "algo": "algo includes only algo (sealed: no hal, firmware, boards or application header)",
    "algo-external": "algo includes from outside the tree only the C++ standard library and Eigen",
    "hal": "hal includes only hal (and system headers): no algo, firmware, boards or application header",
    "hal-generic": "the generic HAL interfaces (hal/include) include only each other",
    "hal-backend": "a HAL backend (hal/<backend>) includes only hal/include and its own folder",
    "firmware": "the firmware core includes only algo, hal and firmware (no boards, no application)",
    "firmware-hal": "the firmware core includes only the generic HAL (hal/include), no backend: it runs on every board",
    "firmware-external": "the firmware core includes from outside the tree only the C++ standard library "
                         "and Eigen (the OS is reached through the HAL)",
    "boards": "boards include only algo, hal, firmware and boards (no application header)",
    "layered": "every C/C++ source file lies in a folder of the layer table",
    "algo-links": "algo's targets link no project target but algo's own and mwd_warnings",
    "hal-links": "hal's targets link no project target but hal's own (mwd_hal*) and mwd_warnings: nothing of the firmware",
    "firmware-links": "the firmware core's target links only mwd_algo and mwd_hal (the generic HAL) of the project",
}

ALLOWED_LAYERS = {
    "algo": {"algo"},
    "hal": {"hal"},
    "firmware": {"algo", "hal", "firmware"},
    "boards": {"algo", "hal", "firmware", "boards"},
}

# Project targets (mwd_* / mwd-*) a layer's CMakeLists.txt may link; checked for these layers only.
LINKS = {
    "algo": ("algo-links", re.compile(r"mwd_algo\w*|mwd_warnings")),
    "hal": ("hal-links", re.compile(r"mwd_hal\w*|mwd_warnings")),
    "firmware": ("firmware-links", re.compile(r"mwd_algo|mwd_hal|mwd_warnings")),
}

CXX_STD = set("""
algorithm any array atomic barrier bit bitset cassert ccomplex cctype cerrno cfenv cfloat charconv
chrono cinttypes ciso646 climits clocale cmath codecvt compare complex concepts condition_variable
coroutine csetjmp csignal cstdalign cstdarg cstdbool cstddef cstdint cstdio cstdlib cstring ctgmath
ctime cuchar cwchar cwctype deque exception execution expected filesystem format forward_list
fstream functional future initializer_list iomanip ios iosfwd iostream istream iterator latch
limits list locale map memory memory_resource mutex new numbers numeric optional ostream queue
random ranges ratio regex scoped_allocator semaphore set shared_mutex source_location span
sstream stack stdexcept stop_token streambuf string string_view syncstream system_error thread
tuple type_traits typeindex typeinfo unordered_map unordered_set utility valarray variant vector
version
""".split())

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^>"\n]+)[>"]')
LINK_RE = re.compile(r"\btarget_link_libraries\s*\(([^)]*)\)")
PROJECT_TARGET_RE = re.compile(r"\bmwd[_-][\w-]*")


def classify(rel):
    """(layer, part) of a path relative to the root, or None outside the table."""
    for prefix, layer, part in LAYERS:
        if rel.startswith(prefix):
            if part == "backend":  # hal/<backend>/...
                part = rel.split("/")[1] if rel.count("/") >= 2 else None
            return layer, part
    return None


def is_std_or_eigen(name):
    return name in CXX_STD or name.startswith("Eigen/") or name.startswith("unsupported/Eigen/")


def walk(root):
    """Source files and CMakeLists.txt of the tree, as sorted relative paths with '/'."""
    sources, cmake = [], []
    for d, dirs, files in os.walk(root):
        rel_d = os.path.relpath(d, root).replace(os.sep, "/")
        rel_d = "" if rel_d == "." else rel_d + "/"
        dirs[:] = sorted(x for x in dirs if not x.startswith(".") and x not in SKIP_DIRS
                         and not (rel_d == "" and x.startswith("build")))
        for f in sorted(files):
            if f.endswith(SOURCE_EXT):
                sources.append(rel_d + f)
            elif f == "CMakeLists.txt":
                cmake.append(rel_d + f)
    return sources, cmake


class Tree:
    def __init__(self, root):
        self.root = root
        self.sources, self.cmake = walk(root)
        self.files = set(self.sources)
        # An include folder is any folder named include: name -> the files it may mean.
        self.by_root_name = {}
        for f in self.sources:
            parts = f.split("/")
            for i, p in enumerate(parts[:-1]):
                if p == "include":
                    self.by_root_name.setdefault("/".join(parts[i + 1:]), []).append(f)

    def resolve(self, src, kind, name):
        """The tree files an include may mean ([] for an outside header)."""
        if kind == '"':
            rel = os.path.normpath(os.path.join(os.path.dirname(src), name)).replace(os.sep, "/")
            if rel in self.files:
                return [rel]
        if name in self.by_root_name:
            return self.by_root_name[name]
        if kind == '"' and not name.startswith(".."):
            return [f for f in self.sources if f.endswith("/" + name)]
        return []


def include_rule(src_class, target, name):
    """The rule an include breaks (None when it keeps them). target: the tree file or None."""
    layer, part = src_class
    if layer == "app":
        return None
    if target is None:  # an outside header
        if layer == "algo" and not is_std_or_eigen(name):
            return "algo-external"
        if layer == "firmware" and not is_std_or_eigen(name):
            return "firmware-external"
        return None
    t = classify(target)
    if t is None:
        return None  # reported once as "layered" for the file itself
    t_layer, t_part = t
    if t_layer not in ALLOWED_LAYERS[layer]:
        return layer
    if layer == "hal":
        if part == "include" and t_part != "include":
            return "hal-generic"
        if part != "include" and t_part not in ("include", part):
            return "hal-backend"
    if layer == "firmware" and t_layer == "hal" and t_part != "include":
        return "firmware-hal"
    return None


def check(root):
    """(violations as (file, line, what, rule), files checked, includes checked)."""
    tree = Tree(root)
    out, n_inc = [], 0
    for src in tree.sources:
        cls = classify(src)
        if cls is None:
            out.append((src, 1, "(the file itself)", "layered"))
            continue
        with open(os.path.join(root, src), encoding="utf-8", errors="replace") as fh:
            lines = fh.read().split("\n")
        for no, line in enumerate(lines, 1):
            m = INCLUDE_RE.match(line)
            if not m:
                continue
            n_inc += 1
            kind, name = m.group(1), m.group(2).strip()
            shown = '"%s"' % name if kind == '"' else "<%s>" % name
            for target in tree.resolve(src, kind, name) or [None]:
                rule = include_rule(cls, target, name)
                if rule:
                    where = "%s (%s)" % (shown, target) if target else shown
                    out.append((src, no, where, rule))
                    break
    for cm in tree.cmake:
        cls = classify(cm)
        if cls is None or cls[0] not in LINKS:
            continue
        rule, allowed = LINKS[cls[0]]
        with open(os.path.join(root, cm), encoding="utf-8", errors="replace") as fh:
            text = fh.read()
        for m in LINK_RE.finditer(text):
            args = m.group(1)
            first = re.match(r"\s*\S+", args)  # the target being linked, not a dependency
            for t in PROJECT_TARGET_RE.finditer(args, first.end() if first else 0):
                if not allowed.fullmatch(t.group(0)):
                    line = text.count("\n", 0, m.start(1) + t.start()) + 1
                    out.append((cm, line, "links " + t.group(0), rule))
    return out, len(tree.sources), n_inc


def report(violations):
    for f, line, what, rule in violations:
        print("%s:%d: %s: breaks rule %s: %s" % (f, line, what, rule, RULES[rule]))


def run(root):
    violations, n_files, n_inc = check(root)
    report(violations)
    print("include_rules: %d files, %d includes, %d violations" % (n_files, n_inc, len(violations)))
    return 1 if violations else 0


# ---- self-test: a tiny tree that keeps every rule, then one violation of each ------------------
CLEAN = {
    "algo/CMakeLists.txt": "add_library(mwd_algo INTERFACE)\n"
                           "target_link_libraries(mwd_algo INTERFACE Eigen3::Eigen)\n"
                           "target_link_libraries(mwd_algo_seal PRIVATE mwd_algo mwd_warnings)\n",
    "algo/include/mwd/algo/a.hpp": '#include <cstdint>\n#include <Eigen/Core>\n#include "mwd/algo/b.hpp"\n',
    "algo/include/mwd/algo/b.hpp": "#include <array>\n",
    "hal/CMakeLists.txt": "target_link_libraries(mwd_hal_sim INTERFACE mwd_hal)\n",
    "hal/include/mwd/hal/status.hpp": "#include <cstdint>\n",
    "hal/include/mwd/hal/can_frame.hpp": '#include "mwd/hal/status.hpp"\n',
    "hal/sim/include/mwd/hal/sim/sim_adc.hpp": '#include "mwd/hal/status.hpp"\n',
    "hal/linux/CMakeLists.txt": "target_link_libraries(mwd_hal_linux PUBLIC mwd_hal\n"
                                "  PkgConfig::GPIOD PRIVATE mwd_warnings)\n",
    "hal/linux/include/mwd/hal/linux/socketcan.hpp": '#include "mwd/hal/can_frame.hpp"\n',
    "hal/linux/src/socketcan.cpp": '#include "mwd/hal/linux/socketcan.hpp"\n#include <linux/can.h>\n',
    "firmware/CMakeLists.txt": "target_link_libraries(mwd_firmware INTERFACE mwd_algo mwd_hal)\n",
    "firmware/include/mwd/fw/f.hpp": '#include <array>\n#include "mwd/algo/a.hpp"\n'
                                     '#include "mwd/hal/can_frame.hpp"\n#include "mwd/fw/g.hpp"\n',
    "firmware/include/mwd/fw/g.hpp": "",
    "firmware/app/CMakeLists.txt": "target_link_libraries(mwd-probe PRIVATE mwd_firmware mwd_hal_sim)\n",
    "firmware/app/code_table.hpp": "",
    "firmware/app/main.cpp": '#include "mwd/board/b.hpp"\n#include "code_table.hpp"\n'
                             '#include "mwd/hal/sim/sim_adc.hpp"\n',
    "firmware/linux/main.cpp": '#include "../app/code_table.hpp"\n#include "mwd/board/b.hpp"\n'
                               '#include "mwd/hal/linux/socketcan.hpp"\n#include <unistd.h>\n',
    "boards/common/include/mwd/board/common.hpp": '#include "mwd/fw/g.hpp"\n',
    "boards/host/include/mwd/board/b.hpp": '#include "mwd/board/common.hpp"\n#include "mwd/fw/f.hpp"\n'
                                           '#include "mwd/hal/sim/sim_adc.hpp"\n#include "mwd/algo/a.hpp"\n',
    "host_sim/include/mwd/sim/run.hpp": '#include "mwd/board/b.hpp"\n',
    "host_sim/src/run.cpp": '#include "mwd/sim/run.hpp"\n#include "code_table.hpp"\n#include <thread>\n',
    "bench/dynamic.hpp": "",
    "bench/dynamic.cpp": '#include "dynamic.hpp"\n#include "mwd/sim/run.hpp"\n',
    "tests/unit/test_all.cpp": '#include "mwd/sim/run.hpp"\n#include "mwd/hal/linux/socketcan.hpp"\n'
                               '#include "mwd/board/b.hpp"\n#include <gtest/gtest.h>\n',
    "build/host/generated.cpp": '#include "mwd/sim/run.hpp"\n',  # build trees are not looked at
}

# One violation of each rule: file -> content, with the report expected of it.
DIRTY = {
    "algo/include/mwd/algo/bad.hpp": ('#include <cstdint>\n#include "mwd/fw/g.hpp"\n',
                                      (2, '"mwd/fw/g.hpp" (firmware/include/mwd/fw/g.hpp)', "algo")),
    "algo/include/mwd/algo/bad_os.hpp": ("#include <unistd.h>\n", (1, "<unistd.h>", "algo-external")),
    "hal/linux/include/mwd/hal/can_bus.hpp": ('#include "mwd/fw/g.hpp"\n',
                                              (1, '"mwd/fw/g.hpp" (firmware/include/mwd/fw/g.hpp)', "hal")),
    "hal/include/mwd/hal/bad.hpp": ('#include "mwd/hal/sim/sim_adc.hpp"\n',
                                    (1, '"mwd/hal/sim/sim_adc.hpp" (hal/sim/include/mwd/hal/sim/sim_adc.hpp)',
                                     "hal-generic")),
    "hal/linux/src/bad.cpp": ('\n#include <mwd/hal/sim/sim_adc.hpp>\n',
                              (2, "<mwd/hal/sim/sim_adc.hpp> (hal/sim/include/mwd/hal/sim/sim_adc.hpp)",
                               "hal-backend")),
    "firmware/include/mwd/fw/bad_board.hpp": ('#include "mwd/board/b.hpp"\n',
                                              (1, '"mwd/board/b.hpp" (boards/host/include/mwd/board/b.hpp)',
                                               "firmware")),
    "firmware/include/mwd/fw/bad_backend.hpp": ('#include "mwd/hal/linux/socketcan.hpp"\n',
                                                (1, '"mwd/hal/linux/socketcan.hpp" '
                                                 "(hal/linux/include/mwd/hal/linux/socketcan.hpp)", "firmware-hal")),
    "firmware/include/mwd/fw/bad_os.hpp": ("  #  include <pthread.h>\n", (1, "<pthread.h>", "firmware-external")),
    "boards/host/include/mwd/board/bad.hpp": ('#include "code_table.hpp"\n',
                                              (1, '"code_table.hpp" (firmware/app/code_table.hpp)', "boards")),
    "tools/gen.cpp": ("", (1, "(the file itself)", "layered")),
    "algo/CMakeLists.txt": ("target_link_libraries(mwd_algo INTERFACE Eigen3::Eigen mwd_hal)\n",
                            (1, "links mwd_hal", "algo-links")),
    "hal/linux/CMakeLists.txt": ("target_link_libraries(mwd_hal_linux\n  PUBLIC mwd_hal mwd_firmware)\n",
                                 (2, "links mwd_firmware", "hal-links")),
    "firmware/CMakeLists.txt": ("target_link_libraries(mwd_firmware INTERFACE mwd_algo mwd_hal mwd_hal_sim)\n",
                                (1, "links mwd_hal_sim", "firmware-links")),
}


def write_tree(root, files):
    for rel, text in files.items():
        path = os.path.join(root, *rel.split("/"))
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)


def self_test():
    failures = []
    with tempfile.TemporaryDirectory(prefix="check_includes.") as tmp:
        clean = os.path.join(tmp, "clean")
        write_tree(clean, CLEAN)
        got, _, _ = check(clean)
        if got:
            failures.append("the clean tree reported: %r" % got)
        dirty = os.path.join(tmp, "dirty")
        write_tree(dirty, CLEAN)
        write_tree(dirty, {rel: text for rel, (text, _) in DIRTY.items()})
        print("self-test: the tree with one violation of each rule:")
        if run(dirty) != 1:
            failures.append("the check did not exit 1 on the dirty tree")
        got, _, _ = check(dirty)
        expected = {(rel,) + exp for rel, (_, exp) in DIRTY.items()}
        for miss in sorted(expected - set(got)):
            failures.append("not reported: %s:%d: %s (rule %s)" % miss)
        for extra in sorted(set(got) - expected):
            failures.append("reported but not expected: %s:%d: %s (rule %s)" % extra)
        if len(got) != len(set(got)):
            failures.append("reported twice: %r" % got)
        untested = set(RULES) - {exp[2] for _, exp in DIRTY.values()}
        if untested:
            failures.append("rules without a violation in the self-test: %s" % sorted(untested))
    for f in failures:
        print("FAIL " + f)
    print("include_rules self-test: %d rules, %d violations expected, %s"
          % (len(RULES), len(DIRTY), "FAILED" if failures else "all reported, clean tree clean"))
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print("usage: check_includes.py [ROOT] | --self-test", file=sys.stderr)
        return 2
    root = argv[1] if len(argv) == 2 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not os.path.isdir(root):
        print("check_includes: no such folder %s" % root, file=sys.stderr)
        return 2
    return run(root)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
