#!/usr/bin/env bash
# The README's main job: builds the host preset and runs the firmware on the simulated probe under
# torsional oscillation (sine, 30 deg at 2 Hz, Table 1 variant 1, 1 ms slots, ISCWSA-size sensor
# errors and noise): first uncorrected (method none), then with the default correction (auto).
# Each prints an error table; the plots land in build/demo/.
# Any mwd-sim run option can be appended, e.g.  bash scripts/demo.sh --profile rotate --rps 3
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake --preset host >/dev/null
cmake --build --preset host >/dev/null
mkdir -p build/demo
for method in none auto; do
  echo "=== method ${method} ==="
  build/host/bin/mwd-sim run --profile sine --amp-deg 30 --freq-hz 2 --variant 1 --slot-s 0.001 \
    --frames 1000 --method "${method}" --plot "build/demo/errors_${method}.png" "$@"
  echo
done
echo "=== the same probe on its CAN bus, decoded at the surface (last survey messages; docs/can-protocol.md) ==="
build/host/bin/mwd-sim run --profile sine --amp-deg 30 --freq-hz 2 --variant 1 --slot-s 0.001 \
  --frames 1000 --method auto --format none --can-log - "$@" |
  build/host/bin/mwd-decode --candump - --format jsonl --stats | grep -E '"MWD_Survey(Angles|Field)"' | tail -n 4
