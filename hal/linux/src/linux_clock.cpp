#include "mwd/hal/linux/linux_clock.hpp"

#include <cerrno>
#include <ctime>

namespace mwd::hal::linux_hal {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ts.tv_nsec);
}

std::int64_t LinuxClock::now_ns() { return monotonic_ns(); }

void LinuxClock::wait_until_ns(std::int64_t deadline_ns) {
  std::int64_t now = monotonic_ns();
  if (now >= deadline_ns) return;
  const std::int64_t wake_ns = deadline_ns - wake_early_ns_;
  if (deadline_ns - now > spin_below_ns_ && wake_ns > now) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(wake_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(wake_ns % 1'000'000'000);
    // clock_nanosleep returns the error number (not -1/errno); EINTR: sleep again to the same
    // absolute deadline.
    int rc = 0;
    do {
      rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    } while (rc == EINTR);
  }
  // Spin the remainder (and guard against any early return).
  while (monotonic_ns() < deadline_ns) {
  }
}

}  // namespace mwd::hal::linux_hal
