#!/usr/bin/env bash
# Boot the kernel test VM (built by build_vm.sh) with a payload and run a script in it.
#
#   bash tests/kernel/vm/run_in_vm.sh --vm OUTDIR --payload DIR --script NAME \
#        [--timeout SECONDS] [--mem MB] [--vcan N] [--copy PATH]... [--share DIR] [--verbose]
#
# --timeout: seconds for the whole boot+run (default 300); --mem: guest RAM in MB
# (default 512; the payload lives in RAM); --vcan: number of vcan interfaces
# (default 2); --copy PATH: also put host file/dir PATH at the same absolute path
# in the VM (e.g. source files a test opens via a compiled-in path); --share DIR:
# host DIR mounted read-write at /share over virtio-9p ($MWD_VM_SHARE), e.g. for
# result files; --verbose: full kernel log.
# DIR is packed into a second initramfs at /payload (ELF files in it get their
# ldd dependencies copied too, so host-built dynamically linked binaries run).
# In the VM /init loads can, can-dev, can-raw, vcan, configfs and gpio-sim,
# brings up vcan0..vcan<N-1> (default 2), creates a gpio-sim chip labelled
# mwd-sim with 16 lines, and runs `sh /payload/NAME` with cwd /payload and
#   MWD_VM=1 MWD_GPIO_SIM_LABEL=mwd-sim MWD_GPIO_SIM_LINES=16
#   MWD_GPIO_SIM_CHIP=gpiochipN MWD_GPIO_SIM_DEV=gpio-sim.M
#   MWD_GPIO_SIM_SYSFS=/sys/devices/platform/gpio-sim.M/gpiochipN (sim_gpioK/{pull,value})
# The console is streamed to stdout. Exit status: the payload's; 124 on timeout
# (qemu is killed); 125 if the MWD_VM_EXIT marker never appeared.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../../.." && pwd)
VM=$REPO/build/vm
PAYLOAD=""
SCRIPT=""
TIMEOUT=300
MEM=512
VCAN=2
VERBOSE=0
COPIES=()
SHARE=""

usage() { sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --vm) VM=$2; shift 2 ;;
        --payload) PAYLOAD=$2; shift 2 ;;
        --script) SCRIPT=$2; shift 2 ;;
        --timeout) TIMEOUT=$2; shift 2 ;;
        --mem) MEM=$2; shift 2 ;;
        --vcan) VCAN=$2; shift 2 ;;
        --copy) COPIES+=("$2"); shift 2 ;;
        --share) SHARE=$2; shift 2 ;;
        --verbose) VERBOSE=1; shift ;;
        -h|--help) usage ;;
        *) echo "unknown argument: $1" >&2; usage ;;
    esac
done
[ -n "$PAYLOAD" ] && [ -d "$PAYLOAD" ] || { echo "--payload DIR required" >&2; exit 2; }
[ -n "$SCRIPT" ] && [ -f "$PAYLOAD/$SCRIPT" ] || { echo "--script NAME must be a file in $PAYLOAD" >&2; exit 2; }
case "$SCRIPT" in *[!A-Za-z0-9._/-]*) echo "--script: use [A-Za-z0-9._/-] only" >&2; exit 2 ;; esac
case "$VCAN" in ''|*[!0-9]*) echo "--vcan N: a number" >&2; exit 2 ;; esac
[ -f "$VM/vmlinuz" ] && [ -f "$VM/initramfs.cpio.gz" ] \
    || { echo "no VM in $VM: run tests/kernel/vm/build_vm.sh $VM first" >&2; exit 2; }
command -v qemu-system-x86_64 >/dev/null || { echo "qemu-system-x86_64 missing (qemu-system-x86)" >&2; exit 2; }

# shellcheck source=libcopy.sh
. "$HERE/libcopy.sh"

WORK=$(mktemp -d "${TMPDIR:-/tmp}/mwd-vm.XXXXXX")
QPID=""
cleanup() {
    [ -n "$QPID" ] && kill "$QPID" 2>/dev/null || true
    rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ------------------------------------------------------- payload initramfs
R=$WORK/root
mkdir -p "$R/payload" "$R/mwd"
cp -a "$PAYLOAD/." "$R/payload/"
for c in "${COPIES[@]}"; do
    case "$c" in /*) ;; *) c=$(cd "$(dirname "$c")" && pwd)/$(basename "$c") ;; esac
    [ -e "$c" ] || { echo "--copy $c: no such file" >&2; exit 2; }
    mkdir -p "$R$(dirname "$c")"
    cp -a "$c" "$R$(dirname "$c")/"
done
while IFS= read -r -d '' f; do
    copy_libs "$f" "$R"
done < <(find "$R" -type f -print0)
# Library files that the base initramfs already has come from the same host
# paths; the later archive simply overwrites them.
printf 'SCRIPT=%s\nVCAN=%s\nSHARE=%s\n' "$SCRIPT" "$VCAN" "$([ -n "$SHARE" ] && echo 1 || echo 0)" \
    > "$R/mwd/payload.conf"
QEXTRA=()
if [ -n "$SHARE" ]; then
    [ -d "$SHARE" ] || { echo "--share $SHARE: not a directory" >&2; exit 2; }
    case "$SHARE" in *,*) echo "--share: no commas in the path" >&2; exit 2 ;; esac
    QEXTRA+=(-virtfs "local,path=$(cd "$SHARE" && pwd),mount_tag=mwdshare,security_model=none,id=mwdshare")
fi
# Uncompressed cpio (the kernel unpacks concatenated archives): no gzip on the
# host, no gunzip under TCG.
(cd "$R" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet) > "$WORK/payload.cpio"
# The kernel looks for an uncompressed archive only at a 4-byte aligned offset:
# pad the gzip'd base archive with zeros (which the kernel skips) to 512 bytes.
BASESZ=$(stat -c %s "$VM/initramfs.cpio.gz")
{ cat "$VM/initramfs.cpio.gz"
  head -c $(( (512 - BASESZ % 512) % 512 )) /dev/zero
  cat "$WORK/payload.cpio"; } > "$WORK/initrd"
rm -rf "$R"

# ---------------------------------------------------------------- boot
APPEND="console=ttyS0 panic=-1 oops=panic mitigations=off"
[ "$VERBOSE" -eq 1 ] || APPEND="$APPEND quiet loglevel=4"
LOG=$WORK/console.log
START=$(date +%s)
# stdin from /dev/null: works without a TTY; -no-reboot turns a panic into an exit.
qemu-system-x86_64 -accel tcg -cpu max -smp 1 -m "$MEM" \
    -nographic -monitor none -serial stdio -no-reboot \
    -nic none "${QEXTRA[@]}" -kernel "$VM/vmlinuz" -initrd "$WORK/initrd" -append "$APPEND" \
    </dev/null >"$LOG" 2>&1 &
QPID=$!
# strip CRs and the terminal reset/clear sequences that SeaBIOS prints
tail -n +1 -F --pid="$QPID" "$LOG" 2>/dev/null \
    | sed -u -e 's/\r//g' -e 's/\x1bc//g' -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' &
TPID=$!

TIMED_OUT=0
while kill -0 "$QPID" 2>/dev/null; do
    if [ $(( $(date +%s) - START )) -ge "$TIMEOUT" ]; then
        TIMED_OUT=1
        kill "$QPID" 2>/dev/null || true
        sleep 1
        kill -9 "$QPID" 2>/dev/null || true
        break
    fi
    sleep 0.2
done
wait "$QPID" 2>/dev/null || true
QPID=""
wait "$TPID" 2>/dev/null || true

if [ "$TIMED_OUT" -eq 1 ]; then
    echo "[run_in_vm] TIMEOUT after ${TIMEOUT}s: qemu killed" >&2
    exit 124
fi
STATUS=$(tr -d '\r' < "$LOG" | grep -a -o 'MWD_VM_EXIT=[0-9]*' | tail -n1 | cut -d= -f2 || true)
if [ -z "$STATUS" ]; then
    echo "[run_in_vm] no MWD_VM_EXIT marker: the VM did not finish its /init" >&2
    exit 125
fi
echo "[run_in_vm] payload exit status $STATUS ($(( $(date +%s) - START ))s in the VM)" >&2
exit "$STATUS"
