#!/usr/bin/env bash
# One kernel-level test: builds the VM if needed, assembles the payload, runs payload/NAME.sh in it.
#   run_kernel_test.sh VM_DIR WORK_DIR NAME BINARY...
# Exit status: the payload's (0 = every check passed); 124/125 from run_in_vm.sh (timeout, no exit).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
vm=$1 work=$2 name=$3
shift 3
timeout=${MWD_KERNEL_TEST_TIMEOUT:-240}
[ "$name" = soak ] && timeout=$(( ${MWD_SOAK_SECONDS:-600} + 300 ))
mem=512
bash "$here/vm/build_vm.sh" "$vm" > "$work.build_vm.log" 2>&1 || { cat "$work.build_vm.log"; exit 1; }
rm -rf "$work"
mkdir -p "$work/payload"
cp "$@" "$work/payload/"
cp "$here/payload/lib.sh" "$here/payload/$name.sh" "$work/payload/"
[ "$name" = soak ] && echo "${MWD_SOAK_SECONDS:-600}" > "$work/payload/soak_seconds"
start=$(date +%s)
set +e
bash "$here/vm/run_in_vm.sh" --vm "$vm" --payload "$work/payload" --script "$name.sh" --timeout "$timeout" --mem "$mem"
rc=$?
set -e
echo "[kernel_$name] exit $rc, $(( $(date +%s) - start )) s"
exit $rc
