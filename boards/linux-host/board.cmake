# The Linux SBC board built for x86-64: the same program and HAL as boards/linux-sbc, with the
# gpiochip/CAN names of the test VM (tests/kernel/vm: gpio-sim chip "mwd-sim", vcan0). Preset
# `linux-host`; its ctest runs the Linux HAL tests (label linux) and the VM tests (label kernel).
set(MWD_HAL_BACKEND linux)
set(MWD_BOARD_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include ${CMAKE_CURRENT_LIST_DIR}/../linux-sbc/include
    ${CMAKE_CURRENT_LIST_DIR}/../common/include ${CMAKE_CURRENT_LIST_DIR}/../host/include)
# linux-sbc/include: the board-table type; host/include: the simulated board of the host tools
set(MWD_LINUX_ARCH amd64)
set(MWD_KERNEL_TESTS ON)    # register the VM tests (label kernel)
