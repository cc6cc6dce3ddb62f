#!/usr/bin/env bash
# Static analysis with the project's own configuration: clang-tidy (.clang-tidy) and cppcheck
# (tests/lint/cppcheck-suppressions.txt), on every project translation unit of the host build's
# compile database. Prints one summary line per tool and exits non-zero on any finding.
#
#   scripts/lint.sh [all|clang-tidy|cppcheck] [BUILD_DIR]     (default: all build/host)
#
# Configures the host preset first when BUILD_DIR/compile_commands.json is missing (the top-level
# CMakeLists.txt sets CMAKE_EXPORT_COMPILE_COMMANDS ON). MWD_LINT_JOBS sets the parallelism
# (default 2); MWD_LINT_FILTER=REGEX checks only the units whose path matches. ctest runs both
# tools as lint_clang_tidy and lint_cppcheck (label lint, host preset; tests/CMakeLists.txt).
# docs/static-analysis.md describes the checks and what is covered.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd -P)
tool=${1:-all}
build=${2:-build/host}
jobs=${MWD_LINT_JOBS:-2}
case "$tool" in all | clang-tidy | cppcheck) ;; *)
  echo "usage: scripts/lint.sh [all|clang-tidy|cppcheck] [BUILD_DIR]" >&2
  exit 2
  ;;
esac
case "$build" in /*) ;; *) build=$root/$build ;; esac

if [ ! -f "$build/compile_commands.json" ]; then
  if [ "$build" != "$root/build/host" ]; then
    echo "lint: no $build/compile_commands.json" >&2
    exit 2
  fi
  echo "lint: configuring the host preset for its compile database"
  cmake --preset host >/dev/null
fi

out=$build/lint
mkdir -p "$out"
# The project's translation units: every entry of the compile database whose source is in this
# tree (its own sources, and the generated algo/ seal units under the build tree, which compile
# each algo/ header on its own). Third-party code is only ever included, never compiled here.
# Both files are replaced atomically: ctest -j runs lint_clang_tidy and lint_cppcheck at the same
# time, and each must read a whole file, never one that the other run is rewriting.
python3 - "$build/compile_commands.json" "$root" "$out" <<'EOF'
import json, os, sys
db, root, out = sys.argv[1], sys.argv[2], sys.argv[3]
def replace(name, text):
    tmp = os.path.join(out, "%s.%d" % (name, os.getpid()))
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(out, name))
entries = [e for e in json.load(open(db))
           if os.path.realpath(os.path.join(e["directory"], e["file"])).startswith(root + "/")]
replace("compile_commands.json", json.dumps(entries, indent=1))
files = sorted({os.path.realpath(os.path.join(e["directory"], e["file"])) for e in entries})
replace("files.txt", "".join(f + "\n" for f in files))
EOF
mapfile -t files <"$out/files.txt"
# MWD_LINT_FILTER (a grep -E pattern on the path) checks only some units, for a quick look.
if [ -n "${MWD_LINT_FILTER:-}" ]; then
  mapfile -t files < <(printf '%s\n' "${files[@]}" | grep -E "$MWD_LINT_FILTER" || true)
  python3 - "$out/compile_commands.json" "$MWD_LINT_FILTER" <<'EOF2'
import json, os, re, sys
db, pat = sys.argv[1], re.compile(sys.argv[2])
entries = [e for e in json.load(open(db)) if pat.search(e["file"])]
tmp = "%s.%d" % (db, os.getpid())
with open(tmp, "w") as f:
    f.write(json.dumps(entries, indent=1))
os.replace(tmp, db)
EOF2
fi

status=0

run_clang_tidy() {
  local tidy
  tidy=$(command -v clang-tidy-14 || command -v clang-tidy || true)
  if [ -z "$tidy" ]; then
    echo "clang-tidy: not installed (scripts/setup.sh installs clang-tidy)" >&2
    return 2
  fi
  local start=$SECONDS logdir=$out/clang-tidy
  rm -rf "$logdir"
  mkdir -p "$logdir"
  # One clang-tidy per translation unit, $jobs at a time; each writes its own log.
  printf '%s\n' "${files[@]}" | nice xargs -P "$jobs" -I{} bash -c '
    log="$1/$(echo "$3" | tr / _).log"
    if "$2" -p "$4" --quiet "$3" >"$log" 2>&1; then :; else echo "exit $?" >>"$log"; fi
  ' _ "$logdir" "$tidy" {} "$build"
  # A finding is a diagnostic line; the same header finding seen from several units counts once.
  local findings failed
  findings=$(cat "$logdir"/*.log | grep -E '^[^ ].*:[0-9]+:[0-9]+: (warning|error): ' | sort -u || true)
  failed=$(grep -l '^exit ' "$logdir"/*.log | wc -l || true)
  local n=0
  [ -z "$findings" ] || n=$(printf '%s\n' "$findings" | wc -l)
  if [ "$n" -gt 0 ]; then
    printf '%s\n' "$findings" | sed "s|^$root/||"
  fi
  if [ "$n" -eq 0 ] && [ "$failed" -gt 0 ]; then
    cat "$logdir"/*.log
  fi
  echo "clang-tidy: ${#files[@]} translation units checked, $n findings, $failed with a non-zero exit ($((SECONDS - start)) s)"
  [ "$n" -eq 0 ] && [ "$failed" -eq 0 ]
}

run_cppcheck() {
  if ! command -v cppcheck >/dev/null; then
    echo "cppcheck: not installed (scripts/setup.sh installs cppcheck)" >&2
    return 2
  fi
  local start=$SECONDS log=$out/cppcheck.log rc=0
  mkdir -p "$out/cppcheck-build"
  # --project with a compile database filtered to the project (cppcheck 2.10 ignores
  # --file-filter together with --project); system and third-party headers are suppressed.
  nice cppcheck --project="$out/compile_commands.json" \
    --enable=warning,style,performance,portability --std=c++17 --library=googletest \
    --inline-suppr --suppressions-list="$root/tests/lint/cppcheck-suppressions.txt" \
    --suppress='*:/usr/*' --error-exitcode=1 -j "$jobs" --cppcheck-build-dir="$out/cppcheck-build" -q \
    --template='{file}:{line}:{column}: {severity}: {message} [{id}]' >"$log" 2>&1 || rc=$?
  local findings n=0
  findings=$(grep -E '^[^ ].*:[0-9]+:[0-9]+: [a-z]+: ' "$log" | sort -u || true)
  [ -z "$findings" ] || n=$(printf '%s\n' "$findings" | wc -l)
  if [ "$n" -gt 0 ]; then
    printf '%s\n' "$findings" | sed "s|^$root/||"
  elif [ "$rc" -ne 0 ]; then
    cat "$log"
  fi
  echo "cppcheck: ${#files[@]} translation units checked, $n findings ($((SECONDS - start)) s)"
  [ "$n" -eq 0 ] && [ "$rc" -eq 0 ]
}

if [ "$tool" = all ] || [ "$tool" = clang-tidy ]; then
  run_clang_tidy || status=1
fi
if [ "$tool" = all ] || [ "$tool" = cppcheck ]; then
  run_cppcheck || status=1
fi
exit $status
