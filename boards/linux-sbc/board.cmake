# Linux SBC (aarch64, e.g. a Raspberry Pi 4 / CM4 class board running Debian 12): the probe's
# AD7689 on spidev, the mux address lines, sensor power and data-ready on a gpiochip (libgpiod),
# telemetry and commands on SocketCAN. Preset `linux-sbc` (toolchain boards/linux-sbc/toolchain.cmake,
# tests under qemu-aarch64). Board table: include/mwd/board/linux_board.hpp.
set(MWD_HAL_BACKEND linux)
set(MWD_BOARD_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include ${CMAKE_CURRENT_LIST_DIR}/../common/include
    ${CMAKE_CURRENT_LIST_DIR}/../host/include)  # host/include: the simulated board of the host tools (mwd-sim)
set(MWD_LINUX_ARCH arm64)   # Debian architecture, for the .deb (CPack)
