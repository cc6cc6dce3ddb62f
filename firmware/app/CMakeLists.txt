# The MCU image: build/<preset>/bin/mwd-probe.elf, with .bin, .hex, the map and a size report.
# Discipline enforced here, not by review:
#  - no heap: every allocator entry point is --wrap'ed with no wrapper defined, so a reference
#    to malloc/new/sbrk anywhere in the image fails the link; tests/mcu/check_image.py also
#    refuses allocator, exception and RTTI symbols in the final ELF;
#  - no exceptions, no RTTI (toolchain flags);
#  - the stack: -fstack-usage/-fcallgraph-info per function, worst case over the call graph
#    checked against the board's stack size (tests/mcu/stack_budget.py), as a post-link step.
set(_ld ${CMAKE_CURRENT_BINARY_DIR}/mwd-probe.ld)
configure_file(${CMAKE_SOURCE_DIR}/boards/cmake/cortex_m.ld.in ${_ld} @ONLY)

set(_noheap_syms malloc free calloc realloc memalign aligned_alloc _malloc_r _free_r _calloc_r _realloc_r
    _sbrk _sbrk_r _Znwj _Znaj _ZnwjRKSt9nothrow_t __cxa_allocate_exception __cxa_throw)
set(_wraps "")
foreach(s ${_noheap_syms})
  string(APPEND _wraps ",--wrap=${s}")
endforeach()

# An image: the board's startup, the linker script, the no-heap wraps.
function(mwd_mcu_executable name)
  add_executable(${name} ${ARGN} ${CMAKE_SOURCE_DIR}/hal/cortex_m/src/startup.cpp)
  set_target_properties(${name} PROPERTIES SUFFIX .elf LINK_DEPENDS ${_ld})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${MWD_BOARD_INCLUDE}
                             ${CMAKE_SOURCE_DIR}/hal/cortex_m/include ${CMAKE_SOURCE_DIR}/hal/sim/include)
  target_link_libraries(${name} PRIVATE mwd_firmware mwd_warnings m)
  string(TOUPPER "MWD_WDT_${MWD_MCU_WATCHDOG}" _wdt)
  target_compile_definitions(${name} PRIVATE NDEBUG EIGEN_NO_DEBUG ${_wdt} ${MWD_MCU_DEFINES})
  target_compile_options(${name} PRIVATE -fcallgraph-info=su)
  target_link_options(${name} PRIVATE -T${_ld} --specs=nano.specs
                      "-Wl,-Map=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${name}.map${_wraps}" -Wl,--print-memory-usage)
endfunction()

mwd_mcu_executable(mwd-probe mcu_main.cpp)

# Proof that the no-heap rule bites: a program that calls malloc must not link (test mcu_*_no_heap).
mwd_mcu_executable(mwd-heap-probe heap_probe.cpp)
set_target_properties(mwd-heap-probe PROPERTIES EXCLUDE_FROM_ALL ON)

set(_elf ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mwd-probe.elf)
add_custom_command(TARGET mwd-probe POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary ${_elf} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mwd-probe.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex ${_elf} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mwd-probe.hex
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/mcu/check_image.py ${_elf}
          --core ${MWD_MCU_CORE} --flash-limit ${MWD_MCU_FLASH_LIMIT} --ram-limit ${MWD_MCU_DATA_BSS_LIMIT}
          --report ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mwd-probe.size.txt
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/mcu/stack_budget.py
          --stack-size ${MWD_MCU_STACK_SIZE} --objects ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/mwd-probe.dir
          --report ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mwd-probe.stack.txt
  VERBATIM)
