# Cortex-M0 (ARMv6-M, no FPU, no divide instruction; QEMU microbit = nRF51822).
set(MWD_MCU_CPU_FLAGS "-mcpu=cortex-m0 -mthumb -mfloat-abi=soft")
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/arm-none-eabi.cmake)
