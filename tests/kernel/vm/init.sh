#!/bin/sh
# /init of the kernel test VM (copied into the initramfs by build_vm.sh).
# Sets up the real kernel interfaces (SocketCAN vcan, gpio-sim), runs the
# payload named in /mwd/payload.conf, prints MWD_VM_EXIT=<status>, powers off.
export PATH=/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin
export HOME=/root

/bin/busybox mkdir -p /proc /sys /dev /tmp /run /root
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sysfs /sys
/bin/busybox mount -t devtmpfs devtmpfs /dev
mkdir -p /dev/pts /dev/shm
mount -t devpts devpts /dev/pts
mount -t tmpfs tmpfs /dev/shm
mount -t tmpfs tmpfs /tmp
mount -t tmpfs tmpfs /run
exec </dev/null >/dev/console 2>&1

log() { echo "[mwd-vm] $*"; }
fail_setup() {
    log "SETUP FAILED: $*"
    echo "MWD_VM_EXIT=125"
    sync
    poweroff -f
    sleep 5
}

# payload.conf: SCRIPT=..., VCAN=...  (written by run_in_vm.sh)
SCRIPT=""
VCAN=2
SHARE=0
[ -r /mwd/payload.conf ] && . /mwd/payload.conf

log "kernel $(uname -r)"
# Modules in dependency order (resolved on the host by build_vm.sh).
while read -r mod; do
    [ -n "$mod" ] || continue
    insmod "/lib/modules/$(uname -r)/$mod" || fail_setup "insmod $mod"
done < /etc/mwd-modules

grep -q ' /sys/kernel/config ' /proc/mounts || mount -t configfs configfs /sys/kernel/config \
    || fail_setup "mount configfs"

if [ "$SHARE" = 1 ]; then
    while read -r mod; do
        [ -n "$mod" ] || continue
        insmod "/lib/modules/$(uname -r)/$mod" || fail_setup "insmod $mod"
    done < /etc/mwd-modules-9p
    mkdir -p /share
    n=0   # the virtio device may need a moment after virtio_pci loads
    until mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 mwdshare /share 2>/dev/null; do
        n=$((n + 1)); [ "$n" -lt 30 ] || fail_setup "mount 9p share"; sleep 0.1
    done
    export MWD_VM_SHARE=/share
    log "host share mounted at /share"
fi

i=0
while [ "$i" -lt "$VCAN" ]; do
    ip link add dev "vcan$i" type vcan || fail_setup "ip link add vcan$i"
    ip link set "vcan$i" up || fail_setup "ip link set vcan$i up"
    i=$((i + 1))
done
log "vcan interfaces up: $VCAN"

# One gpio-sim chip, label mwd-sim, 16 lines.
G=/sys/kernel/config/gpio-sim/mwd
mkdir -p "$G/bank0" || fail_setup "mkdir $G/bank0"
echo 16 > "$G/bank0/num_lines" || fail_setup "num_lines"
echo mwd-sim > "$G/bank0/label" || fail_setup "label"
echo 1 > "$G/live" || fail_setup "live"
MWD_GPIO_SIM_DEV=$(cat "$G/dev_name")
MWD_GPIO_SIM_CHIP=$(cat "$G/bank0/chip_name")
MWD_GPIO_SIM_SYSFS=/sys/devices/platform/$MWD_GPIO_SIM_DEV/$MWD_GPIO_SIM_CHIP
MWD_GPIO_SIM_LABEL=mwd-sim
MWD_GPIO_SIM_LINES=16
export MWD_GPIO_SIM_DEV MWD_GPIO_SIM_CHIP MWD_GPIO_SIM_SYSFS MWD_GPIO_SIM_LABEL MWD_GPIO_SIM_LINES
n=0
while [ ! -e "/dev/$MWD_GPIO_SIM_CHIP" ] && [ "$n" -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
[ -e "/dev/$MWD_GPIO_SIM_CHIP" ] || fail_setup "/dev/$MWD_GPIO_SIM_CHIP missing"
log "gpio-sim: /dev/$MWD_GPIO_SIM_CHIP label $MWD_GPIO_SIM_LABEL sysfs $MWD_GPIO_SIM_SYSFS"

export MWD_VM=1
status=125
if [ -z "$SCRIPT" ]; then
    log "no payload script configured"
elif [ ! -f "/payload/$SCRIPT" ]; then
    log "payload script /payload/$SCRIPT not found"
else
    log "running /payload/$SCRIPT"
    cd /payload || fail_setup "cd /payload"
    sh "/payload/$SCRIPT"
    status=$?
    cd /
fi
sync
echo "MWD_VM_EXIT=$status"
poweroff -f
sleep 5
