#include "mwd/hal/linux/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace mwd::hal::linux_hal {
namespace {

int sys_set_fifo(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);  // returns the error number
}

int sys_lock_all(int flags) { return mlockall(flags) == 0 ? 0 : errno; }
int sys_prio_min() { return sched_get_priority_min(SCHED_FIFO); }
int sys_prio_max() { return sched_get_priority_max(SCHED_FIFO); }

std::string errno_text(int e) {
  std::string s = std::strerror(e);
  if (e == EPERM) s += " (needs root, CAP_SYS_NICE / CAP_IPC_LOCK or a larger RLIMIT_RTPRIO / RLIMIT_MEMLOCK)";
  if (e == ENOMEM) s += " (RLIMIT_MEMLOCK too small?)";
  return s;
}

// Touch the stack so that its pages are resident (and, after mlockall, locked).
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kChunk = 4096;
  volatile unsigned char page[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 64) page[i] = 0;
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
  page[0] = page[kChunk - 1];  // after the call: keeps this frame alive (no tail call)
}

void append(std::string& w, const std::string& s) {
  if (!w.empty()) w += "; ";
  w += s;
}

}  // namespace

RealtimeOps RealtimeOps::system() {
  RealtimeOps o;
  o.set_fifo = sys_set_fifo;
  o.lock_all = sys_lock_all;
  o.priority_min = sys_prio_min;
  o.priority_max = sys_prio_max;
  return o;
}

RealtimeResult make_realtime(int priority, std::size_t prefault_stack_bytes, const RealtimeOps& ops) {
  RealtimeResult r;
  if (!ops.set_fifo || !ops.lock_all || !ops.priority_min || !ops.priority_max) {
    r.status = Status::kInvalid;
    r.warning = "realtime: incomplete RealtimeOps; nothing changed, running with default scheduling";
    return r;
  }
  const int lo = ops.priority_min();
  const int hi = ops.priority_max();
  if (priority < lo || priority > hi) {
    r.status = Status::kInvalid;
    r.warning = "realtime: SCHED_FIFO priority " + std::to_string(priority) + " outside " +
                std::to_string(lo) + ".." + std::to_string(hi) +
                "; nothing changed, running with default scheduling and unlocked memory";
    return r;
  }
  if (const int e = ops.set_fifo(priority); e == 0) {
    r.sched_fifo = true;
  } else {
    append(r.warning, "realtime: SCHED_FIFO priority " + std::to_string(priority) +
                          " refused: " + errno_text(e) + "; running with default scheduling");
  }
  if (const int e = ops.lock_all(MCL_CURRENT | MCL_FUTURE); e == 0) {
    r.memory_locked = true;
  } else {
    append(r.warning, "realtime: mlockall refused: " + errno_text(e) + "; memory not locked (page faults possible)");
  }
  if (prefault_stack_bytes > 0) prefault_stack(prefault_stack_bytes);
  r.status = (r.sched_fifo && r.memory_locked) ? Status::kOk : Status::kNotSupported;
  return r;
}

}  // namespace mwd::hal::linux_hal
