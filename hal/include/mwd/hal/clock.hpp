// A monotonic clock with nanosecond ticks. wait_until_ns() returns at or after the deadline (a
// simulated clock jumps there; a real one sleeps or spins).
#pragma once

#include <cstdint>

namespace mwd::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() = 0;
  virtual void wait_until_ns(std::int64_t deadline_ns) = 0;
};

}  // namespace mwd::hal
