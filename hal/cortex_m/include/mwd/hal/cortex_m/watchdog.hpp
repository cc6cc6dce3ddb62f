// The watchdog of a Cortex-M image, chosen by the board (boards/<board>/board.cmake sets
// MWD_MCU_WATCHDOG, which defines one of the MWD_WDT_* macros below):
//   MWD_WDT_CMSDK_APB     the CMSDK APB watchdog (ARM DDI 0479) of the MPS2 boards, at 0x40008000,
//                         WDOGCLK = the 25 MHz system clock, WDOGINT wired to the NMI (QEMU
//                         mps2-an386 models it: hw/watchdog/cmsdk-apb-watchdog.c). INTEN | RESEN:
//                         the first expiry raises the NMI, a second one (the NMI handler itself
//                         stuck) resets the chip.
//   MWD_WDT_NRF51_TIMER0  nRF51 TIMER0 (0x40008000, IRQ 8) used as a watchdog: QEMU's microbit does
//                         not model the nRF51 WDT (0x40010000 is unimplemented there), it does model
//                         TIMER0..2. 1 MHz (prescaler 4), 32-bit, COMPARE0 = the timeout, kicked by
//                         TASKS_CLEAR. A timer interrupt, not the WDT: it can be masked (PRIMASK,
//                         never set by this firmware) and it cannot reset the chip by itself.
// Either way the expiry enters Watchdog_Entry (startup.cpp) → Watchdog_Handler(stacked frame).
// kick() also returns the time since the previous kick (µs), so the application can report how
// close a normal run comes to the timeout.
#pragma once

#include <cstdint>

namespace mwd::hal::cortex_m::watchdog {

inline volatile std::uint32_t& reg(std::uint32_t addr) { return *reinterpret_cast<volatile std::uint32_t*>(addr); }

#if defined(MWD_WDT_CMSDK_APB)
inline constexpr int kVector = 2;  // NMI
inline constexpr const char* kName = "cmsdk-apb-watchdog@0x40008000 -> NMI";
inline constexpr std::uint32_t kBase = 0x40008000u, kClockMhz = 25u;
inline constexpr std::uint32_t kLoad = kBase + 0x000, kValue = kBase + 0x004, kControl = kBase + 0x008,
                               kIntClr = kBase + 0x00C, kLock = kBase + 0xC00, kUnlockKey = 0x1ACCE551u;

inline void start(std::uint32_t timeout_us) {
  reg(kLock) = kUnlockKey;
  reg(kLoad) = timeout_us * kClockMhz;  // writing LOAD reloads the counter
  reg(kIntClr) = 1u;
  reg(kControl) = 0x3u;  // INTEN | RESEN
  reg(kLock) = 0u;
}

/// Reloads the counter; returns µs since the previous kick (or start).
inline std::uint32_t kick() {
  const std::uint32_t elapsed = (reg(kLoad) - reg(kValue)) / kClockMhz;
  reg(kLock) = kUnlockKey;
  reg(kIntClr) = 1u;  // clears the interrupt and reloads the counter from LOAD
  reg(kLock) = 0u;
  return elapsed;
}

#elif defined(MWD_WDT_NRF51_TIMER0)
inline constexpr int kVector = 16 + 8;  // TIMER0_IRQn = 8
inline constexpr const char* kName = "nrf51-timer0@0x40008000 -> IRQ8 (QEMU has no nRF51 WDT)";
inline constexpr std::uint32_t kBase = 0x40008000u;
inline constexpr std::uint32_t kStart = kBase + 0x000, kStop = kBase + 0x004, kClear = kBase + 0x00C,
                               kCapture1 = kBase + 0x044, kCompare0 = kBase + 0x140, kIntenSet = kBase + 0x304,
                               kMode = kBase + 0x504, kBitmode = kBase + 0x508, kPrescaler = kBase + 0x510,
                               kCc0 = kBase + 0x540, kCc1 = kBase + 0x544;

inline void start(std::uint32_t timeout_us) {
  reg(kStop) = 1u;
  reg(kMode) = 0u;       // timer
  reg(kBitmode) = 3u;    // 32 bit
  reg(kPrescaler) = 4u;  // 16 MHz / 2^4 = 1 MHz: one count per µs
  reg(kCc0) = timeout_us;
  reg(kCompare0) = 0u;
  reg(kIntenSet) = 1u << 16;  // COMPARE0
  reg(kClear) = 1u;
  // The timer IRQ above SysTick (priority 0 vs 0x40), so that it preempts a stuck SysTick too.
  reg(0xE000ED20u) = (reg(0xE000ED20u) & 0x00FFFFFFu) | (0x40u << 24);  // SHPR3: SysTick
  reg(0xE000E100u) = 1u << 8;                                            // NVIC ISER: TIMER0
  reg(kStart) = 1u;
}

/// Restarts the count from 0; returns µs since the previous kick (or start).
inline std::uint32_t kick() {
  reg(kCapture1) = 1u;
  const std::uint32_t elapsed = reg(kCc1);
  reg(kClear) = 1u;
  return elapsed;
}

#else
#error "no watchdog for this board: set MWD_MCU_WATCHDOG in boards/<board>/board.cmake"
#endif

}  // namespace mwd::hal::cortex_m::watchdog
