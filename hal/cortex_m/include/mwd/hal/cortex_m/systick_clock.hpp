// hal::Clock on the Cortex-M SysTick: the core clock counted down from a reload of one
// scheduling tick; the interrupt counts ticks, now = ticks·reload + (reload − current value).
// wait_until_ns() sleeps (WFI) until the tick before the deadline, then spins the rest, so the
// sampler's conversions start on time without burning the whole slot. Nanoseconds are
// core-clock counts × ns_num / ns_den (25 MHz: 40/1; 16 MHz: 125/2).
#pragma once

#include <cstdint>

#include "mwd/hal/clock.hpp"

namespace mwd::hal::cortex_m {

struct SysTickRegs {
  volatile std::uint32_t csr;
  volatile std::uint32_t rvr;
  volatile std::uint32_t cvr;
  volatile std::uint32_t calib;
};

inline SysTickRegs& systick() { return *reinterpret_cast<SysTickRegs*>(0xE000E010u); }

/// SCB Interrupt Control and State Register; bit 26 PENDSTSET: the SysTick exception is pending.
inline std::uint32_t icsr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000ED04u); }
inline constexpr std::uint32_t kPendStSet = 1u << 26;

/// The tick count, incremented by SysTick_Handler (startup.cpp): its low word (the sampler's
/// due-tick compare reads it alone, across its wrap) and its high word, which counts the low
/// word's wraps (every 2^32 ticks: 59.65 h at 50 µs ticks). Read as one through SysTickClock.
extern volatile std::uint32_t g_systick_ticks;
extern volatile std::uint32_t g_systick_ticks_hi;

class SysTickClock final : public Clock {
 public:
  /// `reload_counts`: core-clock counts per scheduling tick (≤ 2^24).
  SysTickClock(std::uint32_t reload_counts, std::uint32_t ns_num, std::uint32_t ns_den)
      : reload_(reload_counts), ns_num_(ns_num), ns_den_(ns_den) {
    // A power-of-two denominator (both boards': 125/2 ns per count on the M0, 40/1 on the M4F)
    // divides by a shift: now_ns() is also called from the sampler's interrupt, where a 64-bit
    // library division (~600 instructions on the M0) would take longer than the tick.
    for (int k = 0; k < 32; ++k)
      if (ns_den == (1u << k)) den_shift_ = k;
  }

  /// `first_tick`: the tick count to start from (0; a test starts near the 32-bit wrap).
  void start(std::uint64_t first_tick = 0) {
    SysTickRegs& s = systick();
    s.csr = 0;
    s.rvr = reload_ - 1u;
    s.cvr = 0;
    g_systick_ticks = static_cast<std::uint32_t>(first_tick);
    g_systick_ticks_hi = static_cast<std::uint32_t>(first_tick >> 32);
    s.csr = 0x7u;  // ENABLE | TICKINT | CLKSOURCE = core clock
    // The counter reads 0 until its first reload from RVR: wait for it, so that counts() starts
    // from 0 rather than from a full period.
    while (s.cvr == 0u) {
    }
  }

  /// Core-clock counts since start(), 64-bit, monotonic.
  ///
  /// In period p the counter runs reload−1 … 1, 0 (elapsed p·reload + reload−1−v); the exception,
  /// which counts the tick, comes on the step 1 → 0, not on the reload. So the tick count read
  /// with v does not always say p:
  ///   - v = 0 and the tick already counted (not pending): the count is p + 1, one too many (read
  ///     naively, the clock runs a whole tick ahead for as long as the counter shows 0: QEMU shows
  ///     it, and the next read then goes back a tick);
  ///   - v just reloaded (upper half) and the exception still pending (masked, a higher-priority
  ///     handler running, or QEMU taking interrupts only between translation blocks): the count
  ///     is p − 1, one too few.
  /// ICSR.PENDSTSET, read after the counter, tells the cases apart.
  /// The tick count is 64-bit (both words read again until neither moved: the interrupt is the
  /// only writer), so the clock runs on past the low word's wrap.
  std::uint64_t counts() const {
    std::uint32_t h1, t1, v, t2, h2;
    bool pending;
    do {
      h1 = g_systick_ticks_hi;
      t1 = g_systick_ticks;
      v = systick().cvr;
      pending = (icsr() & kPendStSet) != 0u;
      t2 = g_systick_ticks;
      h2 = g_systick_ticks_hi;
    } while (t1 != t2 || h1 != h2);
    std::uint64_t ticks = (static_cast<std::uint64_t>(h1) << 32) | t1;
    if (v == 0u) {
      if (!pending) --ticks;
    } else if (pending && v > reload_ / 2u) {
      ++ticks;
    }
    return ticks * reload_ + (reload_ - 1u - v);
  }

  std::int64_t now_ns() override {
    const std::uint64_t scaled = counts() * ns_num_;
    return static_cast<std::int64_t>(den_shift_ >= 0 ? scaled >> den_shift_ : scaled / ns_den_);
  }

  void wait_until_ns(std::int64_t deadline_ns) override {
    const std::int64_t tick_ns = static_cast<std::int64_t>(static_cast<std::uint64_t>(reload_) * ns_num_ / ns_den_);
    for (;;) {
      const std::int64_t now = now_ns();
      if (now >= deadline_ns) return;
      if (deadline_ns - now > tick_ns) __asm__ volatile("wfi");  // woken by the next tick
    }
  }

 private:
  std::uint32_t reload_;
  std::uint32_t ns_num_, ns_den_;
  int den_shift_ = -1;  ///< log2(ns_den_) if it is a power of two
};

}  // namespace mwd::hal::cortex_m
