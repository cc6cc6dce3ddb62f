# Cortex-M0 image (QEMU microbit, nRF51822: 256 KiB flash, 16 KiB RAM): fixed-point pipeline,
# semihosting output, SysTick clock. Preset `cortex-m0` (toolchain boards/cortex-m0/toolchain.cmake).
set(MWD_HAL_BACKEND cortex_m)
set(MWD_BOARD_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include ${CMAKE_CURRENT_LIST_DIR}/../common/include)
set(MWD_MCU ON)
set(MWD_MCU_CORE cortex-m0)
set(MWD_MCU_QEMU_MACHINE microbit)
set(MWD_MCU_FLASH_ORIGIN 0x00000000)
set(MWD_MCU_FLASH_LIMIT 96K)         # issue S6: ≤ 96 KiB flash
set(MWD_MCU_RAM_ORIGIN 0x20000000)
set(MWD_MCU_RAM_SIZE 16K)            # the whole RAM: data + bss + stack
set(MWD_MCU_DATA_BSS_LIMIT 12K)      # issue S6: ≤ 12 KiB RAM (data + bss)
set(MWD_MCU_STACK_SIZE 0x1720)       # 5 920 B: the checked worst case (stack_budget.py) must fit, and data + bss + stack the 16 KiB
set(MWD_MCU_WATCHDOG nrf51_timer0)    # nRF51 TIMER0 as the watchdog: QEMU microbit has no nRF51 WDT (hal/cortex_m/include/mwd/hal/cortex_m/watchdog.hpp)
# Feature macros of the image (firmware/app/CMakeLists.txt; docs/directional-mcu.md):
#   MWD_CAN_NO_TEXT            the CAN table without its names, units, comments and value texts
#                              (fw/can/messages.hpp: the image packs by index, never reads them)
#   MWD_CAN_NO_COMMANDS        without the command messages' signals (the image takes no commands)
#   MWD_CRC32_BITWISE          the blob's CRC-32 without its 1 KiB table (fw/crc.hpp: the same CRC)
#   MWD_PIPELINE_NO_RESAMPLE   no `resample` method (fw/pipeline.hpp: refused on the command line;
#                              the image runs none, seed, track and auto)
#   MWD_CALIB_CHECK_IN_DOUBLE  the blob's float checks in double with float's results
#                              (algo/calibration.hpp: the same decisions, no soft float linked)
#   MWD_PIPELINE_NO_SMOOTH     without the phase smoother (as the M4F)
#   MWD_CALIB_TEMP_SAMPLES=5   the polynomials' ranges checked at 5 temperatures, not 66 (soft
#                              double at boot; the host tools that write blobs check all 66)
set(MWD_MCU_DEFINES MWD_CAN_NO_TEXT MWD_CAN_NO_COMMANDS MWD_CRC32_BITWISE MWD_PIPELINE_NO_RESAMPLE
    MWD_CALIB_CHECK_IN_DOUBLE MWD_CALIB_TEMP_SAMPLES=5 MWD_PIPELINE_NO_SMOOTH)
