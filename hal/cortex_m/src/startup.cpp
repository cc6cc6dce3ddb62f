// Reset and vector table for the Cortex-M images (ARMv6-M and ARMv7-M alike): copy .data from
// flash, zero .bss, run the static constructors, call main(), report its status through
// semihosting. Faults and a return from main end the emulation with a failure status and a line
// on the console, so a test can never mistake a crash for a pass.
#include <cstdint>

#include "mwd/hal/cortex_m/semihost.hpp"
#include "mwd/hal/cortex_m/systick_clock.hpp"
#include "mwd/hal/cortex_m/watchdog.hpp"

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
// The watchdog's vector (watchdog.hpp: the NMI, or a timer IRQ): Watchdog_Entry passes the stacked
// exception frame (r0-r3, r12, lr, pc, xpsr) to Watchdog_Handler, which the application defines.
void Watchdog_Entry();
void Watchdog_Handler(const std::uint32_t* frame);
// Newlib's libm and libgcc may reference these; nothing here uses them.
void _init() {}
void _fini() {}
}

namespace mwd::hal::cortex_m {
volatile std::uint32_t g_systick_ticks = 0;
volatile std::uint32_t g_systick_ticks_hi = 0;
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
__attribute__((section(".vectors"), used)) const VectorTable g_vectors = [] {
  VectorTable v{__stack_top,
                {Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler, BusFault_Handler,
                 UsageFault_Handler, nullptr, nullptr, nullptr, nullptr, SVC_Handler, nullptr, nullptr,
                 PendSV_Handler, SysTick_Handler},
                {}};
  for (Handler& h : v.irq) h = Default_Handler;
  constexpr int w = mwd::hal::cortex_m::watchdog::kVector;
  if (w < 16) v.core[w - 1] = Watchdog_Entry;
  else v.irq[w - 16] = Watchdog_Entry;
  return v;
}();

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

__attribute__((naked)) void Watchdog_Entry() {
  // Handler mode on the main stack: sp points at the stacked frame. No return (the handler ends
  // the run), so bl's clobbering lr does not matter.
  __asm__ volatile("mov r0, sp\n\tbl Watchdog_Handler\n");
}

/// Images without a watchdog path of their own (mwd-heap-probe) stop loudly.
__attribute__((weak)) void Watchdog_Handler(const std::uint32_t*) { fail("FATAL: watchdog\n"); }

/// The image's work on a tick (mcu_main.cpp: the sampler's slots); images without one do nothing.
__attribute__((weak)) void mwd_systick_hook() {}

void SysTick_Handler() {
  const std::uint32_t t = mwd::hal::cortex_m::g_systick_ticks + 1u;
  mwd::hal::cortex_m::g_systick_ticks = t;
  if (t == 0u) mwd::hal::cortex_m::g_systick_ticks_hi = mwd::hal::cortex_m::g_systick_ticks_hi + 1u;
  mwd_systick_hook();
}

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
