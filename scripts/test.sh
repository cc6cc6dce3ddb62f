#!/usr/bin/env bash
# The README's test command: installs dependencies, builds the host preset and both MCU images,
# runs every test: the host suite (also under ASan + UBSan: preset host-asan; and with gcov for the
# line coverage gate: scripts/coverage.sh, docs/coverage.md), then each image under QEMU against the host build (label mcu);
# then the Linux board: linux-sbc (aarch64 cross build, unit and Linux HAL tests under
# qemu-aarch64) and linux-host (the Linux HAL tests and the kernel-level tests in the QEMU VM of
# tests/kernel/vm: labels linux and kernel).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset host
cmake --build --preset host
ctest --preset host
# The same suite under AddressSanitizer + UndefinedBehaviorSanitizer, less the fuzzers (built with
# ASan + UBSan already, run in the host step) and the two accuracy benches (bench_dynamic_acceptance
# 6 min at -O0 + ASan; their code has unit tests there, and they run in the host step).
cmake --preset host-asan
cmake --build --preset host-asan
ctest --preset host-asan
# Line coverage of algo/, firmware/, surface/ in the host build (preset coverage): fails below 85 %.
bash scripts/coverage.sh
for core in cortex-m4f cortex-m0; do
  cmake --preset "$core"
  cmake --build --preset "$core"
  ctest --preset "$core"
done
for preset in linux-sbc linux-host; do
  cmake --preset "$preset"
  nice cmake --build --preset "$preset"
  ctest --preset "$preset"
done
