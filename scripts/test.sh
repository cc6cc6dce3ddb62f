#!/usr/bin/env bash
# The README's test command: installs dependencies, builds the host preset and both MCU images,
# runs every test: the host suite, then each image under QEMU against the host build (label mcu).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset host
cmake --build --preset host
ctest --preset host
for core in cortex-m4f cortex-m0; do
  cmake --preset "$core"
  cmake --build --preset "$core"
  ctest --preset "$core"
done
