#!/usr/bin/env bash
# Installs the Debian packages the host build and tests need. Idempotent: packages that are
# already installed are skipped, so a second run does no network traffic.
# The Linux board (S7): libgpiod for linux-host; the aarch64 cross toolchain and the arm64
# multiarch libraries for linux-sbc (dpkg --add-architecture arm64 once, tests run under
# qemu-aarch64 from qemu-user); clang-tidy and cppcheck for scripts/lint.sh (ctest label lint);
# the kernel test VM's packages (tests/kernel/vm/packages.txt, which
# brings busybox-static: it Conflicts with busybox, never install both).
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "setup: dpkg --add-architecture arm64"
  $SUDO dpkg --add-architecture arm64
  # (apt-get update below refreshes the package lists, now with arm64)
fi
vm_pkgs=()
while read -r p; do
  p=${p%%#*}; p=${p//[[:space:]]/}
  [ -n "$p" ] && vm_pkgs+=("$p")
done < tests/kernel/vm/packages.txt
pkgs=(cmake g++ make ninja-build pkg-config libeigen3-dev libgtest-dev libgmock-dev googletest
      libbenchmark-dev libcli11-dev nlohmann-json3-dev gnuplot-nox gcovr
      clang-14 libclang-rt-14-dev clang-tidy-14 clang-tidy cppcheck python3-canmatrix can-utils time libfixmath-dev
      g++-arm-linux-gnueabihf qemu-user
      gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
      qemu-system-arm
      libgpiod-dev gpiod systemd
      crossbuild-essential-arm64 libgpiod-dev:arm64 libgtest-dev:arm64 libgmock-dev:arm64 libbenchmark-dev:arm64
      "${vm_pkgs[@]}")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends -o DPkg::Lock::Timeout=600 "${missing[@]}"
