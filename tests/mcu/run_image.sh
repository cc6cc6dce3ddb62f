#!/usr/bin/env bash
# Runs an MCU image under QEMU and checks it against the host build fed the same codes.
#   run_image.sh --machine mps2-an386 --elf build/cortex-m4f/bin/mwd-probe.elf --core cortex-m4f \
#                --host-tool build/host/bin/mwd-probe-host --workdir DIR --mode float|fixed \
#                [--stack-report FILE] [--append "none seed auto"] [--timeout S] [--expect-overrun N]
#                [--expect-tickwrap]
# The image writes frames_<m>.csv, can_<m>.log, raw_<m>.csv into DIR over semihosting and prints
# insns_per_frame / insns_per_frame_total / result_hash / stack_used lines (the whole frame's
# budget: mcu_<core>_frame_budget, check_faults.py budget, on this run's console.txt). For every method the host tool replays the
# image's raw frames; the results must be bit-identical (result hash over every value's bits,
# frames CSV, CAN log), which is stronger than the 1e-3 deg asked of float (also printed).
# --expect-overrun N: the run was given slow=N; check_faults.py then checks the missed deadline and
# the OVERRUN flag on frame N+1 (and nowhere else) in the same run's output.
# --expect-tickwrap: the run was given tickwrap; check_faults.py then checks that every method's
# conversions crossed the 32-bit tick count's wrap with their instants increasing.
set -euo pipefail
machine="" elf="" core="" tool="" work="" mode="" append="" timeout_s=600 stack_report="" expect_overrun="" expect_tickwrap=""
while [ $# -gt 0 ]; do
  case "$1" in
    --machine) machine=$2; shift 2 ;;
    --elf) elf=$2; shift 2 ;;
    --core) core=$2; shift 2 ;;
    --host-tool) tool=$2; shift 2 ;;
    --workdir) work=$2; shift 2 ;;
    --mode) mode=$2; shift 2 ;;
    --append) append=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --stack-report) stack_report=$2; shift 2 ;;
    --expect-overrun) expect_overrun=$2; shift 2 ;;
    --expect-tickwrap) expect_tickwrap=1; shift ;;
    *) echo "run_image.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
here=$(cd "$(dirname "$0")" && pwd)
for f in "$elf" "$tool"; do
  [ -x "$f" ] || [ -f "$f" ] || { echo "run_image.sh: $f not found (build the host and $core presets first: scripts/test.sh)" >&2; exit 2; }
done
elf=$(realpath "$elf"); tool=$(realpath "$tool")
[ -z "$stack_report" ] || stack_report=$(realpath "$stack_report")
rm -rf "$work"
mkdir -p "$work"
cd "$work"
set +e
timeout "$timeout_s" qemu-system-arm -M "$machine" -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
  -kernel "$elf" ${append:+-append "$append"} > console.txt 2>&1
rc=$?
set -e
cat console.txt
if [ $rc -ne 0 ] || ! grep -q '^mwd-probe: done$' console.txt; then
  echo "run_image.sh: FAIL: the image exited with status $rc (124 = timeout) without 'mwd-probe: done'"
  exit 1
fi
fail=0
grep -q "^clock_check $core reads [0-9]* backwards 0\$" console.txt || { echo "FAIL: the SysTick clock read backwards (clock_check)"; fail=1; }
# Fixed point on armv6-m: the Thumb-1 kernels against their C++ (mcu_main.cpp's fixed_self_test).
if [ "$mode" = fixed ]; then
  grep -q "^fixed_selftest $core pairs [0-9]* add_fast [1-9][0-9]* mul_fast [1-9][0-9]* mismatches 0\$" console.txt ||
    { echo "FAIL: the fixed-point kernels' assembly differs from their C++ (fixed_selftest)"; grep "^fixed_selftest" console.txt; fail=1; }
fi
for m in $(awk -v c="$core" '$1=="insns_per_frame" && $2==c {print $3}' console.txt); do
  "$tool" --board "$core" --method "$m" --raw "raw_$m.csv" --frames-out "host_frames_$m.csv" \
    --can-log "host_can_$m.log" > "host_$m.txt"
  mcu_hash=$(awk -v c="$core" -v m="$m" '$1=="result_hash" && $2==c && $3==m {print $4}' console.txt)
  host_hash=$(awk -v c="$core" -v m="$m" '$1=="result_hash" && $2==c && $3==m {print $4}' "host_$m.txt")
  # Fixed point is integer arithmetic; float is IEEE-754 single with no fused multiply-add
  # (-ffp-contract=off), our own sin/cos/atan2 (algo/float_math.hpp) and scalar Eigen on both
  # sides: either way the image must give the host's bits exactly.
  echo "== $m ($mode): result hash image $mcu_hash, host $host_hash"
  [ -n "$mcu_hash" ] && [ "$mcu_hash" = "$host_hash" ] || { echo "FAIL: $m result hash differs"; fail=1; }
  /usr/bin/python3 "$here/compare_frames.py" "frames_$m.csv" "host_frames_$m.csv" --angle-tol-deg 1e-3 || fail=1
  cmp -s "frames_$m.csv" "host_frames_$m.csv" || { echo "FAIL: $m frames CSV not byte-identical"; fail=1; }
  # The SysTick clock is monotonic: no frame of a run may see it go backwards (TIME_ORDER).
  if grep -q TIME_ORDER "frames_$m.csv"; then
    echo "FAIL: $m: frames flagged TIME_ORDER (the clock read backwards): $(grep -c TIME_ORDER "frames_$m.csv")"
    fail=1
  fi
  if cmp -s "can_$m.log" "host_can_$m.log"; then
    echo "   frames CSV byte-identical; CAN log: $(wc -l < "can_$m.log") frames, byte-identical"
  else
    echo "FAIL: $m CAN log differs"; fail=1
  fi
done
used=$(awk -v c="$core" '$1=="stack_used" && $2==c {print $3}' console.txt)
if [ -n "$stack_report" ]; then
  worst=$(awk '/^worst-case stack:/ {print $3}' "$stack_report")
  echo "== stack: used $used bytes at run time, static worst case $worst bytes"
  [ -n "$used" ] && [ "$used" -le "$worst" ] || { echo "FAIL: run-time stack above the static worst case"; fail=1; }
fi
if [ -n "$expect_overrun" ]; then
  /usr/bin/python3 "$here/check_faults.py" overrun --dir . --core "$core" --frame "$expect_overrun" || fail=1
fi
if [ -n "$expect_tickwrap" ]; then
  /usr/bin/python3 "$here/check_faults.py" tickwrap --dir . --core "$core" || fail=1
fi
[ $fail -eq 0 ] && echo "run_image.sh: PASS ($core)" || echo "run_image.sh: FAIL ($core)"
exit $fail
