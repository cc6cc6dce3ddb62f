#!/usr/bin/env bash
# Installs the Debian packages the host build and tests need. Idempotent: packages that are
# already installed are skipped, so a second run does no network traffic.
set -euo pipefail
pkgs=(cmake g++ make ninja-build pkg-config libeigen3-dev libgtest-dev libgmock-dev googletest
      libbenchmark-dev libcli11-dev nlohmann-json3-dev gnuplot-nox
      clang-14 libclang-rt-14-dev python3-canmatrix can-utils time libfixmath-dev
      g++-arm-linux-gnueabihf qemu-user
      gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
      qemu-system-arm)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
