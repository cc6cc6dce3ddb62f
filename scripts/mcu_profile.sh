#!/usr/bin/env bash
# Where an MCU image's instructions go, per frame: builds the image with -g in
# build/<core>-prof, runs it in QEMU with an instruction trace and profiles each frame's
# processing window (tests/mcu/profile_trace.py; the same span as the image's insns_per_frame).
#   scripts/mcu_profile.sh [--core cortex-m4f|cortex-m0] [METHOD] [OUT]
#   METHOD: none|seed|resample|track|auto (default auto); core default cortex-m4f
# The trace is about 1 GB (M4F) to several GB (M0) in /tmp, deleted afterwards; minutes.
# MWD_PROFILE_ARGS: more options for tests/mcu/profile_trace.py (e.g. "--top 200", or
#   "--call-sites ConversionTracker.*correct": that function's time by source line, callees included;
#   "--callers operator.double|memcpy": those functions' time by the line that called them; the
#   words are split at spaces, so a regular expression has none).
set -euo pipefail
core=cortex-m4f
if [ "${1:-}" = --core ]; then core=${2:-}; shift 2 || shift $#; fi
case "$core" in
  cortex-m4f) machine=mps2-an386 bt=Release opt=-O3 ;;  # the presets' build types
  cortex-m0) machine=microbit bt=MinSizeRel opt=-Os ;;
  *) echo "mcu_profile.sh: unknown core '$core' (cortex-m4f or cortex-m0)" >&2; exit 2 ;;
esac
case "${1:-auto}" in
  -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  none | seed | resample | track | auto) ;;
  *) echo "mcu_profile.sh: unknown method '$1' (none, seed, resample, track or auto; --help)" >&2; exit 2 ;;
esac
method=${1:-auto}
out=${2:-/dev/stdout}
root=$(cd "$(dirname "$0")/.." && pwd)
b=$root/build/$core-prof
mkdir -p "$root/build"  # a fresh clone has none yet (the log below sits beside the build tree)
cmake -S "$root" -B "$b" --toolchain "$root/boards/$core/toolchain.cmake" -DCMAKE_BUILD_TYPE=$bt \
  -DMWD_BOARD=$core -DMWD_BUILD_TESTS=OFF -DMWD_BUILD_HOST_TOOLS=OFF \
  "-DCMAKE_CXX_FLAGS_${bt^^}=$opt -DNDEBUG -g" > "$b.log" 2>&1 || { cat "$b.log"; exit 1; }
cmake --build "$b" -j2 >> "$b.log" 2>&1 || { tail -30 "$b.log"; exit 1; }
elf=$b/bin/mwd-probe.elf
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && timeout 3000 qemu-system-arm -M $machine -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -icount shift=0,sleep=off -kernel "$elf" -append "$method" \
  -d in_asm,exec,nochain -D "$tmp/trace.log" > console.txt 2>&1)
grep "^insns_per_frame " "$tmp/console.txt" >&2
# Window: from the return of the counts() call on the line before mcu_main.cpp's probe->process() to the
# entry of Probe<Scalar>::emit.
arm-none-eabi-objdump -d "$elf" > "$tmp/dis.txt"
line=$(( $(grep -n 'probe->process(raw' "$root/firmware/app/mcu_main.cpp" | head -1 | cut -d: -f1) - 1 ))
start=""
while read -r a; do
  where=$(arm-none-eabi-addr2line -e "$elf" "$a")
  where=${where%% *}  # drop " (discriminator N)"
  if [ "${where##*/}" = "mcu_main.cpp:$line" ]; then start=$(printf %x $((0x$a + 4))); fi
done < <(grep "bl.*<_ZNK3mwd3hal8cortex_m12SysTickClock6countsEv>" "$tmp/dis.txt" | awk '{print $1}' | tr -d :)
arm-none-eabi-nm -C "$elf" > "$tmp/nm.txt"
# Probe::emit itself (not a function of its local Sink, such as Directional::survey_step<…emit<…>::Sink>)
end=$(grep -E '^[0-9a-f]+ [A-Za-z] void mwd::fw::Probe<[^()]*>::emit<' "$tmp/nm.txt" | awk '{print $1; exit}' || true)
[ -n "$start" ] && [ -n "$end" ] || { echo "mcu_profile.sh: window addresses not found (mcu_main.cpp changed?)" >&2; exit 1; }
# shellcheck disable=SC2086 # MWD_PROFILE_ARGS is a list of options
/usr/bin/python3 "$root/tests/mcu/profile_trace.py" "$tmp/trace.log" "$elf" "$start" "$end" ${MWD_PROFILE_ARGS:-} > "$out"
