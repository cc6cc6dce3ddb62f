// Puts the calling thread on a real-time footing: SCHED_FIFO at a given priority and all memory
// locked (mlockall(MCL_CURRENT | MCL_FUTURE)), then pre-faults some stack so the sampling loop
// takes no page fault. Setup-time only (it may allocate for the warning text).
//
// Contract: never aborts, never throws. Each step that fails (no CAP_SYS_NICE / CAP_IPC_LOCK,
// RLIMIT_RTPRIO or RLIMIT_MEMLOCK too small, a priority outside sched_get_priority_min/max) is
// skipped, the thread keeps running as it was (SCHED_OTHER, unlocked), and the result says so:
// status kOk only when both steps succeeded; kInvalid for a bad priority (nothing was changed);
// kNotSupported when the system refused a step; `warning` then is a human-readable sentence.
// The system calls are injectable (RealtimeOps) so that the fallback path can be tested as root.
#pragma once

#include <cstddef>
#include <string>

#include "mwd/hal/status.hpp"

namespace mwd::hal::linux_hal {

struct RealtimeOps {
  /// Set the calling thread's policy/priority; returns 0 or an errno value.
  int (*set_fifo)(int priority) = nullptr;
  /// mlockall(flags); returns 0 or an errno value.
  int (*lock_all)(int flags) = nullptr;
  int (*priority_min)() = nullptr;
  int (*priority_max)() = nullptr;

  static RealtimeOps system();  ///< the real calls (pthread_setschedparam, mlockall, ...)
};

struct RealtimeResult {
  Status status = Status::kNotSupported;
  bool sched_fifo = false;     ///< the thread now runs SCHED_FIFO at the requested priority
  bool memory_locked = false;  ///< mlockall succeeded
  std::string warning;         ///< empty when status == kOk
};

/// priority: SCHED_FIFO priority (1..99 on Linux). prefault_stack_bytes: touched after locking.
RealtimeResult make_realtime(int priority, std::size_t prefault_stack_bytes = 64 * 1024,
                             const RealtimeOps& ops = RealtimeOps::system());

}  // namespace mwd::hal::linux_hal
