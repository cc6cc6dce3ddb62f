#!/usr/bin/env bash
# Builds one libFuzzer target with clang++ (-fsanitize=fuzzer,address,undefined) and runs it for
# MWD_FUZZ_SECONDS (default 20) on its committed seed corpus tests/fuzz/corpus/<target>/.
# New inputs go to <outdir>/corpus/<target> (the repo corpus is read only); a crash leaves its
# input in <outdir>/artifacts/ and fails the run.
#   usage: run_fuzz.sh CLANGXX OUTDIR TARGET [SECONDS]
set -euo pipefail
cxx=$1 out=$2 target=$3 secs=${4:-${MWD_FUZZ_SECONDS:-20}}
src=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$out/corpus/$target" "$out/artifacts"
bin="$out/fuzz_$target"
sources=("$src/tests/fuzz/fuzz_$target.cpp")
case $target in
  candump|frame_decode) sources+=("$src/surface/src/candump.cpp" "$src/surface/src/decode.cpp" "$src/surface/src/output.cpp" "$src/surface/src/survey.cpp") ;;
  command|calib_blob) ;;
  dbc) sources+=("$src/surface/src/dbc.cpp") ;;
  sample_log) sources+=("$src/host_sim/src/sample_log.cpp") ;;
  replay) sources+=("$src/host_sim/src/replay.cpp" "$src/host_sim/src/sample_log.cpp" "$src/host_sim/src/directional_out.cpp") ;;
  calib_json) sources+=("$src/host_sim/src/calib_json.cpp") ;;
  cli_values) sources+=("$src/host_sim/src/scenario.cpp") ;;
  raw_log) ;;  # header only: host_sim/src/probe_host_run.hpp, what mwd-probe-host runs
  scenario) for f in "$src"/host_sim/src/*.cpp; do
              case $f in */main.cpp|*/probe_host.cpp|*/soak.cpp) ;; *) sources+=("$f") ;; esac  # not the programs (own main)
            done ;;
  *) echo "run_fuzz.sh: unknown target $target" >&2; exit 2 ;;
esac
newest=$(ls -t "${sources[@]}" "$src"/firmware/include/mwd/fw/*.hpp "$src"/firmware/include/mwd/fw/can/*.hpp \
         "$src"/surface/include/mwd/surface/*.hpp "$src"/host_sim/include/mwd/sim/*.hpp "$src"/host_sim/src/*.hpp \
         "$src"/algo/include/mwd/algo/*.hpp "$0" | head -1)
if [ ! -x "$bin" ] || [ "$newest" -nt "$bin" ]; then
  # Include dirs of every tool (the host board; firmware/app and the MCU boards for mwd-probe-host's
  # code); EIGEN_DONT_VECTORIZE as mwd-probe-host is built.
  "$cxx" -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -pthread \
    -DEIGEN_DONT_VECTORIZE \
    -I"$src/firmware/include" -I"$src/algo/include" -I"$src/hal/include" -I"$src/surface/include" \
    -I"$src/host_sim/include" -I"$src/host_sim/src" -I"$src/hal/sim/include" -I"$src/boards/host/include" \
    -I"$src/boards/common/include" -I"$src/firmware/app" -I"$src/boards/cortex-m4f/include" \
    -I"$src/boards/cortex-m0/include" -isystem /usr/include/eigen3 "${sources[@]}" -o "$bin.tmp"
  mv "$bin.tmp" "$bin"
fi
dict=()
[ -f "$src/tests/fuzz/$target.dict" ] && dict=(-dict="$src/tests/fuzz/$target.dict")
# -timeout: one input running 20 s is a hang. Not lower: on a loaded shared machine a stall of a few
# seconds (CPU steal) made 5 s report inputs as timeouts that run in milliseconds.
# The fuzzer's own log goes to a file: on a failure its last lines (the invariant or sanitizer
# report) and the failing input, base64, are printed last, where a truncated CI log still shows
# them (save it with `base64 -d` and rerun: "$bin" FILE).
# Earlier runs' artifacts stay (a crash input is not thrown away by a rerun); only this run's
# are printed (newer than the stamp).
log="$out/fuzz_$target.log"
stamp="$out/artifacts/.${target}-run"
touch "$stamp"
rc=0
"$bin" -max_total_time="$secs" -print_final_stats=1 -timeout=20 -rss_limit_mb=1024 "${dict[@]}" \
  -artifact_prefix="$out/artifacts/${target}-" "$out/corpus/$target" "$src/tests/fuzz/corpus/$target" \
  >"$log" 2>&1 || rc=$?
if [ "$rc" -eq 0 ]; then
  grep -E '^(#[0-9]+[[:space:]]+DONE|stat::number_of_executed_units|stat::peak_rss_mb)' "$log" || tail -3 "$log"
  exit 0
fi
echo "fuzz_$target FAILED (exit $rc); the end of its log ($log):"
tail -n 40 "$log"
for a in "$out/artifacts/${target}-"*; do
  [ -f "$a" ] && [ "$a" -nt "$stamp" ] || continue
  echo "failing input $a ($(stat -c %s "$a") bytes), base64:"
  head -c 8192 "$a" | base64
done
exit "$rc"
