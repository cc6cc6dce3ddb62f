// hal::Clock on Linux: CLOCK_MONOTONIC in ns; wait_until_ns() sleeps with clock_nanosleep
// (TIMER_ABSTIME, so a signal or a late wake-up never adds drift; EINTR resumes the same absolute
// sleep) and returns at or after the deadline. A deadline closer than spin_below_ns is busy-waited
// instead (sleeping costs tens of µs of wake-up latency; spinning costs a core). With wake_early_ns
// the sleep ends that long before the deadline and the rest is spun: the wake-up latency (timer
// slack, scheduling) is absorbed by the spin instead of making the conversion late. No heap.
#pragma once

#include <cstdint>

#include "mwd/hal/clock.hpp"

namespace mwd::hal::linux_hal {

class LinuxClock final : public Clock {
 public:
  explicit LinuxClock(std::int64_t spin_below_ns = 0, std::int64_t wake_early_ns = 0)
      : spin_below_ns_(spin_below_ns), wake_early_ns_(wake_early_ns) {}
  void set_wake_early_ns(std::int64_t ns) { wake_early_ns_ = ns < 0 ? 0 : ns; }
  std::int64_t now_ns() override;
  void wait_until_ns(std::int64_t deadline_ns) override;

 private:
  std::int64_t spin_below_ns_;
  std::int64_t wake_early_ns_;
};

/// CLOCK_MONOTONIC now, in ns (the same time base as LinuxClock and the gpiod event stamps).
std::int64_t monotonic_ns();

}  // namespace mwd::hal::linux_hal
