# Tests of an MCU image (label mcu), run by `ctest --preset <core>`. They need the host preset's
# mwd-probe-host (scripts/test.sh builds the host preset first).
set(MWD_HOST_TOOLS_DIR ${CMAKE_SOURCE_DIR}/build/host/bin CACHE PATH "Host preset binaries (mwd-probe-host)")
if(MWD_MCU_CORE STREQUAL "cortex-m0")
  set(_mode fixed)
else()
  set(_mode float)
endif()
set(_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

add_test(NAME mcu_${MWD_MCU_CORE}_qemu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image.sh --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --host-tool ${MWD_HOST_TOOLS_DIR}/mwd-probe-host
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_run --mode ${_mode} --stack-report ${_bin}/mwd-probe.stack.txt)
set_tests_properties(mcu_${MWD_MCU_CORE}_qemu PROPERTIES LABELS mcu TIMEOUT 900)

add_test(NAME mcu_${MWD_MCU_CORE}_limits
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_image.py ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE}
          --flash-limit ${MWD_MCU_FLASH_LIMIT} --ram-limit ${MWD_MCU_DATA_BSS_LIMIT} --report ${CMAKE_CURRENT_BINARY_DIR}/size.txt)
set_tests_properties(mcu_${MWD_MCU_CORE}_limits PROPERTIES LABELS mcu)

add_test(NAME mcu_${MWD_MCU_CORE}_no_heap
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target mwd-heap-probe)
set_tests_properties(mcu_${MWD_MCU_CORE}_no_heap PROPERTIES LABELS mcu
  PASS_REGULAR_EXPRESSION "undefined reference to `__wrap_malloc'")
