# Common part of the arm-none-eabi toolchain files (Debian gcc-arm-none-eabi + newlib). A board's
# toolchain file sets MWD_MCU_CPU_FLAGS and includes this one.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size")
# No host executables can run: test the compiler with a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Bare metal: no exceptions, no RTTI, no thread-safe statics, sections for --gc-sections, stack
# usage files for the budget check, no errno from the math library (sqrtf → one instruction).
# -ffp-contract=off: no fused multiply-add, so float results are the bits the host computes
# (tests/mcu compares the M4F image with the x86-64 build).
set(_mwd_mcu_common "${MWD_MCU_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno -ffp-contract=off -fstack-usage")
set(CMAKE_C_FLAGS_INIT "${_mwd_mcu_common}")
set(CMAKE_CXX_FLAGS_INIT
    "${_mwd_mcu_common} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fno-unwind-tables -fno-asynchronous-unwind-tables")
set(CMAKE_ASM_FLAGS_INIT "${MWD_MCU_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${MWD_MCU_CPU_FLAGS} -nostartfiles -Wl,--gc-sections")

# Eigen is header-only and comes from the build machine (/usr/share/eigen3).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
