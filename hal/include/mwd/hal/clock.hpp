// A monotonic clock with nanosecond ticks. wait_until_ns() returns at or after the deadline (a
// simulated clock jumps there; a real one sleeps or spins).
#pragma once

#include <cstdint>

namespace mwd::hal {

class Clock {
 public:
  virtual ~Clock() = default;

 protected:
  // An interface: copied or moved only as part of a derived object (no slicing through the base).
  Clock() = default;
  Clock(const Clock&) = default;
  Clock& operator=(const Clock&) = default;
  Clock(Clock&&) = default;
  Clock& operator=(Clock&&) = default;

 public:
  virtual std::int64_t now_ns() = 0;
  virtual void wait_until_ns(std::int64_t deadline_ns) = 0;
};

}  // namespace mwd::hal
