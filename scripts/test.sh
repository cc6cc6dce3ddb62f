#!/usr/bin/env bash
# The README's test command: installs dependencies, builds the host preset, runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset host
cmake --build --preset host
ctest --preset host
