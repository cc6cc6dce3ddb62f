#!/usr/bin/env bash
# The README's main job: builds the host preset and runs the firmware on the simulated probe under
# torsional oscillation (sine, 30 deg at 2 Hz, Table 1 variant 1, 1 ms slots, ISCWSA-size sensor
# errors and noise): first uncorrected (method none), then with the default correction (auto).
# Each prints an error table; the plots land in build/demo/. Then a short drilling timeline
# (host_sim/data/timeline_demo.json: drill, stop, survey, drill; docs/timeline.md) through the
# directional module: its surveys and its rpm and motion state against time (build/demo/dynamics.png).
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
echo "=== the same probe on its CAN bus, decoded at the surface (last stream messages; docs/can-protocol.md) ==="
build/host/bin/mwd-sim run --profile sine --amp-deg 30 --freq-hz 2 --variant 1 --slot-s 0.001 \
  --frames 1000 --method auto --format none --can-log - "$@" |
  build/host/bin/mwd-decode --candump - --format jsonl --stats | grep -E '"MWD_Stream(Angles|Field)"' | tail -n 4
echo
echo "=== a drilling timeline: drill, stop (survey), stick-slip, a short stop, slide, stop (survey) ==="
build/host/bin/mwd-sim run --scenario host_sim/data/timeline_demo.json --format none \
  --surveys-out build/demo/surveys.csv --dynamics-out build/demo/dynamics.csv --truth build/demo/timeline_truth.json
echo "surveys (build/demo/surveys.csv):"
cut -d, -f1-11,15,16 build/demo/surveys.csv | column -s, -t
if command -v gnuplot >/dev/null; then
  gnuplot <<'GP'
set terminal pngcairo size 1000,600 noenhanced
set output 'build/demo/dynamics.png'
set datafile separator ','
set multiplot layout 2,1 title 'directional module on host_sim/data/timeline_demo.json'
set grid
set ylabel 'rpm'
plot 'build/demo/dynamics.csv' every ::1 using 1:3 with linespoints pt 7 ps 0.4 title 'mean rpm', \
     '' every ::1 using 1:4 with lines title 'rpm_min', '' every ::1 using 1:5 with lines title 'rpm_max'
set ylabel 'state'
set xlabel 't (s)'
set ytics ('STATIC' 0, 'SLIDING' 1, 'ROTATING' 2)
set yrange [-0.5:2.5]
plot 'build/demo/dynamics.csv' every ::1 using 1:(strcol(2) eq 'STATIC' ? 0 : strcol(2) eq 'SLIDING' ? 1 : 2) \
     with steps lw 2 title 'motion state'
unset multiplot
GP
  echo "plot: build/demo/dynamics.png"
fi
