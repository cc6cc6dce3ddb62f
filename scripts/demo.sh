#!/usr/bin/env bash
# The README's main job: builds the host preset and shows the uncorrected dynamic errors of a probe
# under torsional oscillation, replaying the bundled sample log through the firmware pipeline.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake --preset host >/dev/null
cmake --build --preset host >/dev/null
echo "Replay of host_sim/data/sample_sine_v1.csv (truth: inc 45 deg, azi 120 deg, tf 30+30 sin(2 pi 2Hz t) deg):"
build/host/bin/mwd-sim replay --method none --format table --dip-deg 60 --btotal-nT 50000 \
  --input host_sim/data/sample_sine_v1.csv
