#!/usr/bin/env bash
# Self test of the kernel test VM: boots it and checks vcan and gpio-sim.
#   bash tests/kernel/vm/selftest.sh [OUTDIR]     (default: build/vm; builds it if needed)
# Exit 0 when every check passed.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../../.." && pwd)
OUT=${1:-$REPO/build/vm}

bash "$HERE/build_vm.sh" "$OUT"

P=$(mktemp -d "${TMPDIR:-/tmp}/mwd-vm-selftest.XXXXXX")
trap 'rm -rf "$P"' EXIT
cp "$HERE/selftest/checks.sh" "$P/checks.sh"
if command -v g++ >/dev/null; then
    g++ -std=c++17 -O1 -o "$P/can_roundtrip" "$HERE/selftest/can_roundtrip.cpp"
fi

echo "[selftest] checks: (a) cansend/candump on vcan0, (b) gpiomon edges on gpio-sim line 3,"
echo "[selftest]         (c) gpioset line 5 -> sim_gpio5/value, (d) gpioget line 4 follows pull,"
echo "[selftest]         (e) host-built C++ SocketCAN round trip on vcan1"
set +e
bash "$HERE/run_in_vm.sh" --vm "$OUT" --payload "$P" --script checks.sh --timeout 180
rc=$?
set -e
if [ "$rc" -eq 0 ]; then
    echo "[selftest] PASSED"
else
    echo "[selftest] FAILED (status $rc)"
fi
exit "$rc"
