// Must NOT link: it calls malloc, which the MCU images forbid (firmware/app/CMakeLists.txt wraps
// every allocator entry point without a definition). The test mcu_<core>_no_heap builds it and
// passes only if the link fails on __wrap_malloc.
#include <cstdlib>

extern "C" int mwd_firmware_main() {
  void* volatile p = std::malloc(16);
  return p != nullptr ? 0 : 1;
}
