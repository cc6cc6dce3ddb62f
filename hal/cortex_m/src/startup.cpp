// Reset and vector table for the Cortex-M images (ARMv6-M and ARMv7-M alike): copy .data from
// flash, zero .bss, run the static constructors, call main(), report its status through
// semihosting. Faults and a return from main end the emulation with a failure status and a line
// on the console, so a test can never mistake a crash for a pass.
#include <cstdint>

#include "mwd/hal/cortex_m/semihost.hpp"
#include "mwd/hal/cortex_m/systick_clock.hpp"

extern "C" {
// From the linker script.
extern std::uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[];
extern std::uint32_t __stack_top[];
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int mwd_firmware_main();  // the application (C++ forbids calling main())
void Reset_Handler();
void Default_Handler();
void HardFault_Handler();
void SysTick_Handler();
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("HardFault_Handler")));
void BusFault_Handler() __attribute__((weak, alias("HardFault_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("HardFault_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
// Newlib's libm and libgcc may reference these; nothing here uses them.
void _init() {}
void _fini() {}
}

namespace mwd::hal::cortex_m {
volatile std::uint32_t g_systick_ticks = 0;
}

namespace {
using Handler = void (*)();
constexpr int kNumIrqs = 32;  // enough for both boards; unused ones go to Default_Handler

struct VectorTable {
  std::uint32_t* sp;
  Handler core[15];
  Handler irq[kNumIrqs];
};

void fail(const char* what) {
  namespace sh = mwd::hal::cortex_m::semihost;
  const std::int32_t tt = sh::open_write(":tt");
  if (tt >= 0) {
    std::size_t n = 0;
    while (what[n] != '\0') ++n;
    (void)sh::write(tt, what, n);
  }
  sh::exit(1);
}
}  // namespace

extern "C" {
__attribute__((section(".vectors"), used)) const VectorTable g_vectors = {
    __stack_top,
    {Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler, BusFault_Handler, UsageFault_Handler,
     nullptr, nullptr, nullptr, nullptr, SVC_Handler, nullptr, nullptr, PendSV_Handler, SysTick_Handler},
    {Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
     Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
     Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
     Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
     Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
     Default_Handler, Default_Handler},
};

void Reset_Handler() {
#if defined(__ARM_FP)
  // Enable the FPU (CP10, CP11 full access) before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= (0xFu << 20);
  __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
  for (std::uint32_t *s = __data_load, *d = __data_start; d < __data_end;) *d++ = *s++;
  for (std::uint32_t* d = __bss_start; d < __bss_end;) *d++ = 0;
  for (auto* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int status = mwd_firmware_main();
  mwd::hal::cortex_m::semihost::exit(status);
}

void SysTick_Handler() { mwd::hal::cortex_m::g_systick_ticks = mwd::hal::cortex_m::g_systick_ticks + 1u; }

}

// Virtual destructors make the compiler emit deleting destructors that name operator delete;
// nothing is ever allocated (operator new and malloc are not linkable, firmware/app/CMakeLists),
// so these can only be reached by a bug: they stop the image loudly.
void operator delete(void*) noexcept { fail("FATAL: operator delete called\n"); }
void operator delete(void*, std::size_t) noexcept { fail("FATAL: operator delete called\n"); }

extern "C" {
void Default_Handler() { fail("FATAL: unexpected interrupt\n"); }
void HardFault_Handler() { fail("FATAL: hard fault\n"); }
}
