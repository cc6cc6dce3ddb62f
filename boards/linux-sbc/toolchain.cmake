# aarch64 cross build with Debian's crossbuild-essential-arm64 (aarch64-linux-gnu-gcc/g++) and
# the arm64 multiarch libraries (libgpiod-dev:arm64, libgtest-dev:arm64, libbenchmark-dev:arm64:
# scripts/setup.sh). Tests run under qemu-aarch64 (qemu-user) with the cross sysroot as prefix.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# Multiarch: libraries in /usr/lib/aarch64-linux-gnu, headers in /usr/include (arch-independent
# ones, e.g. Eigen, CLI11, nlohmann-json, shared with the host).
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
set(PKG_CONFIG_EXECUTABLE /usr/bin/pkg-config CACHE FILEPATH "")
find_program(MWD_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${MWD_QEMU_AARCH64};-L;/usr/aarch64-linux-gnu)
