# Kernel-level tests (label kernel, linux-host only): the linux-host binaries in the QEMU VM of
# tests/kernel/vm (Debian's kernel, vcan, gpio-sim). Each test builds the VM if needed (cached in
# <source>/build/vm), assembles a payload (binaries + payload/*.sh) and runs one payload script.
add_executable(mwd-can-command tools/can_command.cpp)
target_link_libraries(mwd-can-command PRIVATE mwd_firmware mwd_warnings)
add_executable(mwd-drdy-gen tools/drdy_gen.cpp)
target_link_libraries(mwd-drdy-gen PRIVATE mwd_warnings)

set(MWD_VM_DIR ${CMAKE_SOURCE_DIR}/build/vm CACHE PATH "Kernel test VM (tests/kernel/vm/build_vm.sh output)")
set(_bins $<TARGET_FILE:mwd-probe-linux> $<TARGET_FILE:mwd-decode> $<TARGET_FILE:mwd_linux_tests>
          $<TARGET_FILE:mwd-can-command> $<TARGET_FILE:mwd-drdy-gen>)
foreach(t gpio_sampling can_decode commands faults flow linux_hal_tests)
  add_test(NAME kernel_${t}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_test.sh ${MWD_VM_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${t} ${t}
            ${_bins})
  set_tests_properties(kernel_${t} PROPERTIES LABELS kernel TIMEOUT 600 RESOURCE_LOCK mwd_vm)
endforeach()

# The soak (not in CI): 10 minutes at the default rate on vcan0 in the VM.
#   cmake --build --preset linux-host --target kernel_soak   (MWD_SOAK_SECONDS, default 600)
add_custom_target(kernel_soak
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_test.sh ${MWD_VM_DIR} ${CMAKE_CURRENT_BINARY_DIR}/soak soak ${_bins}
  DEPENDS mwd-probe-linux mwd-decode mwd_linux_tests mwd-can-command mwd-drdy-gen
  USES_TERMINAL VERBATIM)
