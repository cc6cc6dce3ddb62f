#!/usr/bin/env bash
# Build the kernel test VM: Debian 12's own kernel + a busybox initramfs with
# SocketCAN (vcan) modules, an out-of-tree gpio-sim.ko, can-utils and gpiod tools.
#
#   bash tests/kernel/vm/build_vm.sh [OUTDIR]      (default: build/vm)
#
# Idempotent: installs only missing packages, rebuilds only what changed.
# Needs root for apt-get and for reading /boot/vmlinuz-*.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../../.." && pwd)
OUT=${1:-$REPO/build/vm}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

log() { echo "[build_vm] $*"; }
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

# ---------------------------------------------------------------- packages
APT_UPDATED=0
apt_install() {
    local missing=() p ok
    # one dpkg-query for all (a call per package costs ~0.1 s each)
    ok=$(dpkg-query -W -f='${Package} ${Status}\n' "$@" 2>/dev/null | awk '/install ok installed/ { print $1 }')
    for p in "$@"; do grep -qxF "$p" <<<"$ok" || missing+=("$p"); done
    [ "${#missing[@]}" -eq 0 ] && return 0
    log "installing: ${missing[*]}"
    if [ "$APT_UPDATED" -eq 0 ]; then
        $SUDO env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 update -q
        APT_UPDATED=1
    fi
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 \
        install -y -q --no-install-recommends "${missing[@]}"
}
mapfile -t PKGS < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$HERE/packages.txt" | grep -v '^$')
apt_install "${PKGS[@]}"

# ---------------------------------------------------------- kernel version
# The image that the linux-image-amd64 meta-package points at, e.g.
# "linux-image-6.1.0-58-amd64 (= 6.1.194-1)" -> KVER=6.1.0-58-amd64.
IMGPKG=$(dpkg-query -W -f='${Depends}' linux-image-amd64 | tr ',' '\n' \
         | sed -n 's/^ *\(linux-image-[^ ]*\).*/\1/p' | head -n1)
KVER=${IMGPKG#linux-image-}
KVER=${KVER%-unsigned}
if [ -z "$KVER" ] || [ ! -e "/boot/vmlinuz-$KVER" ]; then
    KVER=$(ls /boot/vmlinuz-* 2>/dev/null | sed 's|/boot/vmlinuz-||' | sort -V | tail -n1 || true)
fi
[ -n "$KVER" ] && [ -e "/boot/vmlinuz-$KVER" ] || { echo "no kernel image found in /boot" >&2; exit 1; }
IMGVER=$(dpkg-query -W -f='${Version}' "linux-image-$KVER" 2>/dev/null || true)
log "kernel $KVER (package version ${IMGVER:-?})"
# Headers for exactly this image (linux-headers-amd64 may point at a newer ABI).
apt_install "linux-headers-$KVER"
HDRVER=$(dpkg-query -W -f='${Version}' "linux-headers-$KVER")
if [ -n "$IMGVER" ] && [ "$HDRVER" != "$IMGVER" ]; then
    echo "linux-headers-$KVER is $HDRVER but the image is $IMGVER" >&2; exit 1
fi
KBUILD=/lib/modules/$KVER/build
MODDIR=/lib/modules/$KVER

echo "$KVER" > "$OUT/kver"
if ! cmp -s "/boot/vmlinuz-$KVER" "$OUT/vmlinuz" 2>/dev/null; then
    cp "/boot/vmlinuz-$KVER" "$OUT/vmlinuz"
    chmod a+r "$OUT/vmlinuz"
fi

# ------------------------------------------------------------ gpio-sim.ko
# Debian's kernel does not build CONFIG_GPIO_SIM (nor CONFIG_IRQ_SIM): build one
# module from gpio-sim.c + irq_sim.c of the matching linux-source tarball.
SRCTAR=/usr/src/linux-source-6.1.tar.xz
SRCVER=$(dpkg-query -W -f='${Version}' linux-source-6.1)
GS=$OUT/gpio-sim
GSKEY="$KVER $HDRVER $SRCVER $(sed -n '/^# -* gpio-sim.ko/,/^# -* initramfs/p' "$HERE/build_vm.sh" | sha256sum | cut -c1-16)"
if [ -f "$GS/gpio-sim.ko" ] && [ "$(cat "$GS/.stamp" 2>/dev/null)" = "$GSKEY" ]; then
    log "gpio-sim.ko up to date"
else
    log "building gpio-sim.ko (linux-source $SRCVER, headers $HDRVER)"
    [ "$SRCVER" = "$HDRVER" ] || log "note: linux-source $SRCVER != headers $HDRVER (same 6.1 branch; gpio-sim is self-contained)"
    rm -rf "$GS"
    mkdir -p "$GS/src"
    tar -xJf "$SRCTAR" -C "$GS/src" --strip-components=1 \
        linux-source-6.1/drivers/gpio/gpio-sim.c \
        linux-source-6.1/drivers/gpio/gpiolib.h \
        linux-source-6.1/kernel/irq/irq_sim.c
    cp "$GS/src/drivers/gpio/gpio-sim.c" "$GS/gpio-sim-main.c"
    cp "$GS/src/drivers/gpio/gpiolib.h" "$GS/gpiolib.h"
    # irq_to_desc() is not exported to modules.
    sed 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' \
        "$GS/src/kernel/irq/irq_sim.c" > "$GS/irq_sim.c"
    grep -q 'generic_handle_irq(irqnum);' "$GS/irq_sim.c" \
        || { echo "irq_sim.c patch did not apply" >&2; exit 1; }
    ! grep -q 'irq_to_desc' "$GS/irq_sim.c" || { echo "irq_sim.c still uses irq_to_desc" >&2; exit 1; }
    printf 'obj-m := gpio-sim.o\ngpio-sim-y := gpio-sim-main.o irq_sim.o\n' > "$GS/Kbuild"
    nice -n 10 make -j1 -C "$KBUILD" M="$GS" modules
    [ -f "$GS/gpio-sim.ko" ]
    echo "$GSKEY" > "$GS/.stamp"
fi

# -------------------------------------------------------------- initramfs
# Module list in dependency order, resolved with the host's kmod.
MODULES="configfs can-dev can can-raw vcan sch_tbf"   # sch_tbf: a throttled vcan for the ENOBUFS test
MODULES_9P="virtio_pci 9pnet_virtio 9p"     # loaded only for run_in_vm.sh --share
modlist() {
    local m
    for m in "$@"; do
        modprobe -S "$KVER" --show-depends "$m" | awk '$1 == "insmod" { print $2 }'
    done | awk '!seen[$0]++'
}
mapfile -t MODPATHS < <(modlist $MODULES)
[ "${#MODPATHS[@]}" -ge 5 ] || { echo "could not resolve modules for $KVER" >&2; exit 1; }
mapfile -t MODPATHS_9P < <(modlist $MODULES_9P)

BINS="/usr/bin/candump /usr/bin/cansend /usr/bin/canplayer /usr/bin/cangen
/usr/bin/gpiomon /usr/bin/gpioset /usr/bin/gpioget /usr/bin/gpiodetect /usr/bin/gpioinfo /usr/bin/gpiofind
/usr/sbin/ip /usr/sbin/tc /bin/dash"

pkgver() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null || echo none; }
KEY=$( {
    echo "$KVER $IMGVER"
    cat "$GS/.stamp" "$GS/gpio-sim.ko" "$HERE/build_vm.sh" "$HERE/init.sh" "$HERE/libcopy.sh" | sha256sum
    printf '%s\n' "${MODPATHS[@]}" "${MODPATHS_9P[@]}"
    for p in busybox-static can-utils gpiod libgpiod2 iproute2 dash libc6; do echo "$p $(pkgver "$p")"; done
} | sha256sum | cut -c1-32)

INITRD=$OUT/initramfs.cpio.gz
if [ -f "$INITRD" ] && [ "$(cat "$OUT/.initramfs.stamp" 2>/dev/null)" = "$KEY" ]; then
    log "initramfs up to date"
else
    log "assembling initramfs"
    R=$OUT/rootfs
    rm -rf "$R"
    mkdir -p "$R"/{bin,sbin,usr/bin,usr/sbin,lib,lib64,usr/lib,etc,proc,sys,dev,tmp,run,root,payload,mwd,share}
    mkdir -p "$R/lib/x86_64-linux-gnu" "$R/usr/lib/x86_64-linux-gnu"
    cp /bin/busybox "$R/bin/busybox"
    for a in $("$R/bin/busybox" --list-full); do
        [ -e "$R/$a" ] || [ -L "$R/$a" ] || ln -s /bin/busybox "$R/$a"
    done
    # kernel modules (decompressed if the kernel ships them compressed)
    : > "$R/etc/mwd-modules"
    : > "$R/etc/mwd-modules-9p"
    for p in "${MODPATHS[@]}" "${MODPATHS_9P[@]}"; do
        list=$R/etc/mwd-modules
        printf '%s\n' "${MODPATHS[@]}" | grep -qxF "$p" || list=$R/etc/mwd-modules-9p
        rel=${p#"$MODDIR"/}
        dst=$R/lib/modules/$KVER/${rel%.xz}
        dst=${dst%.zst}; dst=${dst%.gz}
        mkdir -p "$(dirname "$dst")"
        case "$p" in
            *.ko.xz)  xz -dc "$p" > "$dst" ;;
            *.ko.zst) zstd -dcq "$p" > "$dst" ;;
            *.ko.gz)  gzip -dc "$p" > "$dst" ;;
            *)        cp "$p" "$dst" ;;
        esac
        echo "${dst#"$R/lib/modules/$KVER/"}" >> "$list"
    done
    mkdir -p "$R/lib/modules/$KVER/extra"
    cp "$GS/gpio-sim.ko" "$R/lib/modules/$KVER/extra/gpio-sim.ko"
    echo "extra/gpio-sim.ko" >> "$R/etc/mwd-modules"
    # tools and every shared library they need (same absolute paths as on the host)
    # shellcheck source=libcopy.sh
    . "$HERE/libcopy.sh"
    for b in $BINS; do
        [ -x "$b" ] || { echo "missing $b" >&2; exit 1; }
        # the real tool wins over a busybox applet of the same name (e.g. ip)
        for d in bin sbin usr/bin usr/sbin; do
            [ -L "$R/$d/$(basename "$b")" ] && rm -f "$R/$d/$(basename "$b")"
        done
        copy_with_libs "$b" "$R"
    done
    # /bin/sh is Debian's dash, as on the host: busybox-static's ash prefers its
    # own applets to PATH (so `ip` would be busybox's, not iproute2's).
    rm -f "$R/bin/sh"
    ln -s dash "$R/bin/sh"
    cp "$HERE/init.sh" "$R/init"
    chmod 755 "$R/init"
    echo "root:x:0:0:root:/root:/bin/sh" > "$R/etc/passwd"
    echo "root:x:0:" > "$R/etc/group"
    (cd "$R" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet) \
        | gzip -6 > "$INITRD.tmp"
    mv "$INITRD.tmp" "$INITRD"
    echo "$KEY" > "$OUT/.initramfs.stamp"
fi

log "kernel:    $OUT/vmlinuz ($KVER)"
log "initramfs: $INITRD ($(du -h "$INITRD" | cut -f1))"
log "gpio-sim:  $GS/gpio-sim.ko"
