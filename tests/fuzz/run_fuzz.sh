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
  candump|frame_decode) sources+=("$src/surface/src/candump.cpp" "$src/surface/src/decode.cpp" "$src/surface/src/output.cpp") ;;
  command) ;;
  *) echo "run_fuzz.sh: unknown target $target" >&2; exit 2 ;;
esac
newest=$(ls -t "${sources[@]}" "$src"/firmware/include/mwd/fw/can/*.hpp "$src"/surface/include/mwd/surface/*.hpp \
         "$0" | head -1)
if [ ! -x "$bin" ] || [ "$newest" -nt "$bin" ]; then
  "$cxx" -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -I"$src/firmware/include" -I"$src/algo/include" -I"$src/hal/include" -I"$src/surface/include" \
    -isystem /usr/include/eigen3 "${sources[@]}" -o "$bin"
fi
"$bin" -max_total_time="$secs" -print_final_stats=1 -timeout=5 -rss_limit_mb=1024 \
  -artifact_prefix="$out/artifacts/${target}-" "$out/corpus/$target" "$src/tests/fuzz/corpus/$target"
