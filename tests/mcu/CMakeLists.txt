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
set_tests_properties(mcu_${MWD_MCU_CORE}_qemu PROPERTIES LABELS mcu TIMEOUT 900 FIXTURES_SETUP mcu_${MWD_MCU_CORE}_run)
# The directional module's output inside the image-vs-host check: every method's CAN log of that
# run (and the host's replay, byte-identical to it) holds MWD_Dynamics and MWD_DynamicsVib frames
# (the table's 1.92 s give one dynamics period; node 0: kIdBase 0x18D00000 | function << 4, functions
# 0x18 and 0x19). The table never comes to rest, so no survey is taken (docs/directional-mcu.md).
add_test(NAME mcu_${MWD_MCU_CORE}_directional_can
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_frames.py --can-logs ${CMAKE_CURRENT_BINARY_DIR}/qemu_run
          --require-can-id 18D00180=MWD_Dynamics --require-can-id 18D00190=MWD_DynamicsVib)
set_tests_properties(mcu_${MWD_MCU_CORE}_directional_can PROPERTIES LABELS mcu FIXTURES_REQUIRED mcu_${MWD_MCU_CORE}_run)

# The frame's whole work at -icount shift=0 (the default run's insns_per_frame_total line: front end,
# correction, solution, QC, the directional module, CAN packing and queueing; docs/mcu-time-budget.md).
# S10's budget is a mean of 6 000 (M4F) and 40 000 (M0) with the worst frame within 3x the mean; it
# is not met yet (docs/performance.md). Until it is, this test holds today's ceiling so that nothing
# makes the frame dearer: mean 7 500 / 52 000, worst within 5x / 5.5x the mean (measured 7 301 with
# 4.7x, 51 308 with 5.1x).
if(MWD_MCU_CORE STREQUAL "cortex-m0")
  set(_frame_budget 52000)
  set(_frame_ratio 5.5)
else()
  set(_frame_budget 7500)
  set(_frame_ratio 5)
endif()
add_test(NAME mcu_${MWD_MCU_CORE}_frame_budget
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_faults.py budget --dir ${CMAKE_CURRENT_BINARY_DIR}/qemu_run
          --core ${MWD_MCU_CORE} --methods auto --mean-max ${_frame_budget} --max-ratio ${_frame_ratio})
set_tests_properties(mcu_${MWD_MCU_CORE}_frame_budget PROPERTIES LABELS mcu FIXTURES_REQUIRED mcu_${MWD_MCU_CORE}_run)

# Deadline and watchdog (docs/mcu-watchdog.md). overrun: frame 100's work is slowed past its
# deadline (slow=100); the run must still complete and match the host replay, with OVERRUN on frame
# 101 only. watchdog: frame 37's work hangs (hang=37); the watchdog must fire (WATCHDOG line with
# frame=37 and the stacked pc in the hang) and reset the core, whose next boot reads the reset record
# (reset_cause line, ResetCount 1 on CAN) and runs through. fault_words: malformed words refused.
add_test(NAME mcu_${MWD_MCU_CORE}_overrun
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image.sh --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --host-tool ${MWD_HOST_TOOLS_DIR}/mwd-probe-host
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_overrun --mode ${_mode} --append "slow=100"
          --expect-overrun 100)
set_tests_properties(mcu_${MWD_MCU_CORE}_overrun PROPERTIES LABELS mcu TIMEOUT 900)
# tickwrap: the clock starts just before its 32-bit tick count wraps (59.65 h of running at 50 µs
# ticks); the run must cross it with every conversion instant increasing and match the host replay.
add_test(NAME mcu_${MWD_MCU_CORE}_tick_wrap
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image.sh --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --host-tool ${MWD_HOST_TOOLS_DIR}/mwd-probe-host
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_tick_wrap --mode ${_mode} --append "none auto tickwrap"
          --expect-tickwrap)
set_tests_properties(mcu_${MWD_MCU_CORE}_tick_wrap PROPERTIES LABELS mcu TIMEOUT 900)
add_test(NAME mcu_${MWD_MCU_CORE}_watchdog
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_faults.py watchdog --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --frame 37 --timeout 120
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_watchdog)
set_tests_properties(mcu_${MWD_MCU_CORE}_watchdog PROPERTIES LABELS mcu TIMEOUT 300)
# reset_record: the boot's reading of the .noinit record, with that RAM set before power-on (garbage
# with a wrong check word is power-on; a valid record is read and its count reported on CAN).
add_test(NAME mcu_${MWD_MCU_CORE}_reset_record
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_faults.py record --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --timeout 120
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_reset_record)
set_tests_properties(mcu_${MWD_MCU_CORE}_reset_record PROPERTIES LABELS mcu TIMEOUT 300)
# The methods an image is built without (boards/<core>/board.cmake: MWD_PIPELINE_NO_RESAMPLE) are
# refused on its command line like a bad word.
if("MWD_PIPELINE_NO_RESAMPLE" IN_LIST MWD_MCU_DEFINES)
  set(_refused "resample")
else()
  set(_refused "")
endif()
add_test(NAME mcu_${MWD_MCU_CORE}_fault_words
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_faults.py words --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --timeout 120 --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_words
          --refused-methods "${_refused}")
set_tests_properties(mcu_${MWD_MCU_CORE}_fault_words PROPERTIES LABELS mcu TIMEOUT 300)

# Real time at 15.6 M instructions a second (-icount shift=6: the M0's 16 MHz at one instruction
# per cycle, below the M4F's 25 MHz): the methods that fit run quiet with no late conversion, no
# lost frame and no missed deadline. The M0's auto does not (its S6 time budget is not met; README).
if(MWD_MCU_CORE STREQUAL "cortex-m0")
  set(_rt_methods "none")
else()
  set(_rt_methods "none seed auto")
endif()
add_test(NAME mcu_${MWD_MCU_CORE}_realtime
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_faults.py realtime --machine ${MWD_MCU_QEMU_MACHINE}
          --elf ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE} --shift 6 --methods "${_rt_methods}" --timeout 300
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/qemu_realtime)
set_tests_properties(mcu_${MWD_MCU_CORE}_realtime PROPERTIES LABELS mcu TIMEOUT 600)

add_test(NAME mcu_${MWD_MCU_CORE}_limits
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_image.py ${_bin}/mwd-probe.elf --core ${MWD_MCU_CORE}
          --flash-limit ${MWD_MCU_FLASH_LIMIT} --ram-limit ${MWD_MCU_DATA_BSS_LIMIT} --report ${CMAKE_CURRENT_BINARY_DIR}/size.txt)
set_tests_properties(mcu_${MWD_MCU_CORE}_limits PROPERTIES LABELS mcu)

add_test(NAME mcu_${MWD_MCU_CORE}_no_heap
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target mwd-heap-probe)
set_tests_properties(mcu_${MWD_MCU_CORE}_no_heap PROPERTIES LABELS mcu
  PASS_REGULAR_EXPRESSION "undefined reference to `__wrap_malloc'")
