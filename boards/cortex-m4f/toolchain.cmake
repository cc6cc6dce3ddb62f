# Cortex-M4F with single-precision FPU, hard-float ABI (QEMU mps2-an386).
set(MWD_MCU_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/arm-none-eabi.cmake)
