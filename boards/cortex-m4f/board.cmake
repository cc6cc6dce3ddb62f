# Cortex-M4F image (QEMU mps2-an386): float pipeline, semihosting output, SysTick clock.
# Preset `cortex-m4f` (toolchain boards/cortex-m4f/toolchain.cmake).
set(MWD_HAL_BACKEND cortex_m)
set(MWD_BOARD_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include ${CMAKE_CURRENT_LIST_DIR}/../common/include)
set(MWD_MCU ON)
set(MWD_MCU_CORE cortex-m4f)
set(MWD_MCU_QEMU_MACHINE mps2-an386)
set(MWD_MCU_FLASH_ORIGIN 0x00000000)
set(MWD_MCU_FLASH_LIMIT 128K)        # issue S6: ≤ 128 KiB flash
set(MWD_MCU_RAM_ORIGIN 0x20000000)
set(MWD_MCU_RAM_SIZE 40K)            # data + bss (≤ 32 KiB) + the stack
set(MWD_MCU_DATA_BSS_LIMIT 32K)      # issue S6: ≤ 32 KiB RAM (data + bss)
set(MWD_MCU_STACK_SIZE 0x1800)       # 6 KiB; the checked worst case must fit (stack_budget.py)
set(MWD_MCU_WATCHDOG cmsdk_apb)    # the CMSDK APB watchdog (NMI), modelled by QEMU mps2-an386 (hal/cortex_m/include/mwd/hal/cortex_m/watchdog.hpp)
# Feature macros of the image (firmware/app/CMakeLists.txt; docs/directional-mcu.md):
#   MWD_CAN_NO_TEXT      the CAN table without its names, units, comments and value texts
#                        (fw/can/messages.hpp: the image packs by index, never reads them)
#   MWD_CAN_NO_COMMANDS  without the command messages' signals (the image takes no commands)
#   MWD_CRC32_BITWISE    the blob's CRC-32 without its 1 KiB table (fw/crc.hpp: the same CRC)
#   MWD_PIPELINE_NO_SMOOTH  without the phase smoother (algo/phase_smoother.hpp: `auto` keeps the
#                        tracker at every slot; the smoother's state and cost on the MCU are open)
# The M4F keeps the other methods (resample and track included) and its float checks.
set(MWD_MCU_DEFINES MWD_CAN_NO_TEXT MWD_CAN_NO_COMMANDS MWD_CRC32_BITWISE MWD_PIPELINE_NO_SMOOTH)
