#!/usr/bin/env bash
# Bit-identity of the fixed-point scalar across targets: builds tests/cross/fixed_hash.cpp for the
# host (x86-64, __int128 fast paths) and for 32-bit ARM (arm-linux-gnueabihf, uint64 paths only),
# runs the ARM build under qemu-user and compares the printed hashes; also a host build of the
# armv6-m (Cortex-M0) primitives (MWD_FIXED_FORCE_ARMV6M, uint64 paths only). Exit 77 (ctest: skipped) when
# the cross compiler or qemu is missing (Debian: g++-arm-linux-gnueabihf qemu-user).
# Usage: run_arm_hash.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src=$1
work=$2
cross=arm-linux-gnueabihf-g++
qemu=qemu-arm
if ! command -v "$cross" >/dev/null || ! command -v "$qemu" >/dev/null; then
  echo "skipped: $cross or $qemu not installed"
  exit 77
fi
mkdir -p "$work"
flags=(-std=c++17 -O2 -Wall -Wextra -Werror -DEIGEN_NO_MALLOC -DEIGEN_MPL2_ONLY -I"$src/algo/include"
       -isystem /usr/include/eigen3)
g++ "${flags[@]}" "$src/tests/cross/fixed_hash.cpp" -o "$work/fixed_hash_host"
"$cross" "${flags[@]}" -static "$src/tests/cross/fixed_hash.cpp" -o "$work/fixed_hash_arm"
# The armv6-m (Cortex-M0) primitives, uint64 paths only, built for the host.
g++ "${flags[@]}" -DMWD_FIXED_FORCE_ARMV6M -DMWD_FIXED_PORTABLE_ONLY "$src/tests/cross/fixed_hash.cpp" \
  -o "$work/fixed_hash_armv6m"
"$work/fixed_hash_host" > "$work/host.txt"
"$qemu" "$work/fixed_hash_arm" > "$work/arm.txt"
"$work/fixed_hash_armv6m" > "$work/armv6m.txt"
echo "host (x86-64):"; cat "$work/host.txt"
echo "arm (qemu):"; cat "$work/arm.txt"
echo "armv6-m primitives on the host:"; cat "$work/armv6m.txt"
cmp "$work/host.txt" "$work/arm.txt"
cmp "$work/host.txt" "$work/armv6m.txt"
echo "identical"
