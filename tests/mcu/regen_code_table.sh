#!/usr/bin/env bash
# Regenerates the MCU images' code table from the host simulator.
#   regen_code_table.sh MWD_SIM OUT.hpp
# The test mcu_code_table_current runs it into a temporary file and compares with
# firmware/app/code_table.hpp; to update the committed table after a simulator change, run
#   bash tests/mcu/regen_code_table.sh build/host/bin/mwd-sim firmware/app/code_table.hpp
set -euo pipefail
sim=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(--variant 1 --profile sine --amp-deg 30 --freq-hz 3 --inc-deg 45 --azi-deg 120 --dip-deg 60
      --btotal-nT 50000 --frames 240 --seed 11)
"$sim" run "${args[@]}" --format none --raw-out "$tmp/raw.csv" --write-calib-blob "$tmp/blob.bin" >/dev/null
/usr/bin/python3 "$here/make_code_table.py" "$tmp/raw.csv" "$tmp/blob.bin" "$out" \
  --order gx,gy,gz,mx,my,mz,vsup,temp --slot-ns 1000000 --btotal-nT 50000 --dip-deg 60 --gtotal-g 1 \
  --scenario "mwd-sim run ${args[*]} (ISCWSA-size sensor errors and noise, 16-bit ADC)"
