// LinuxClock (monotonic, wait_until_ns at or after its deadline) and the real-time helper's
// fallback paths (injected refusals; a priority outside the range on the real system calls).
#include <gtest/gtest.h>

#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>
#include <sys/mman.h>
#include <pthread.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <cstdint>
#include <ctime>

#include "mwd/hal/linux/linux_clock.hpp"
#include "mwd/hal/linux/realtime.hpp"

namespace {

using mwd::hal::Status;
using mwd::hal::linux_hal::LinuxClock;
using mwd::hal::linux_hal::make_realtime;
using mwd::hal::linux_hal::RealtimeOps;

TEST(LinuxClock, IsMonotonicAndMatchesClockMonotonic) {
  LinuxClock c;
  std::int64_t prev = c.now_ns();
  for (int i = 0; i < 100000; ++i) {
    const std::int64_t t = c.now_ns();
    ASSERT_GE(t, prev);
    prev = t;
  }
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t sys = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  EXPECT_LT(std::llabs(sys - c.now_ns()), 50'000'000LL);
}

TEST(LinuxClock, WaitUntilReturnsAtOrAfterTheDeadline) {
  for (std::int64_t spin : {std::int64_t{0}, std::int64_t{200'000}}) {
    LinuxClock c(spin);
    for (std::int64_t dt : {std::int64_t{-1000}, std::int64_t{0}, std::int64_t{1'000}, std::int64_t{50'000},
                            std::int64_t{300'000}, std::int64_t{2'000'000}}) {
      const std::int64_t deadline = c.now_ns() + dt;
      c.wait_until_ns(deadline);
      const std::int64_t after = c.now_ns();
      EXPECT_GE(after, deadline) << "dt " << dt << " spin " << spin;
      EXPECT_LT(after - deadline, 50'000'000) << "overslept by far (loaded machine?)";
    }
  }
}

volatile sig_atomic_t g_alarms = 0;
void on_alarm(int) { g_alarms = g_alarms + 1; }

TEST(LinuxClock, WaitSurvivesSignals) {
  // A 1 ms interval timer interrupts the sleep (handler without SA_RESTART): EINTR must resume
  // the same absolute sleep, neither returning early nor drifting.
  struct sigaction sa {};
  sa.sa_handler = on_alarm;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  struct sigaction old {};
  ASSERT_EQ(sigaction(SIGALRM, &sa, &old), 0);
  itimerval it{};
  it.it_interval.tv_usec = 1000;
  it.it_value.tv_usec = 1000;
  ASSERT_EQ(setitimer(ITIMER_REAL, &it, nullptr), 0);
  LinuxClock c;
  g_alarms = 0;
  const std::int64_t deadline = c.now_ns() + 30'000'000;
  c.wait_until_ns(deadline);
  const std::int64_t after = c.now_ns();
  itimerval off{};
  setitimer(ITIMER_REAL, &off, nullptr);
  sigaction(SIGALRM, &old, nullptr);
  EXPECT_GE(after, deadline);
  EXPECT_GT(g_alarms, 2) << "the sleep was interrupted";
}

int refuse_eperm(int) { return EPERM; }
int refuse_enomem(int) { return ENOMEM; }
int accept_any(int) { return 0; }
int prio_min() { return 1; }
int prio_max() { return 99; }

TEST(Realtime, UnprivilegedFallbackReturnsWarningsAndNoCrash) {
  RealtimeOps ops;
  ops.set_fifo = refuse_eperm;
  ops.lock_all = refuse_eperm;
  ops.priority_min = prio_min;
  ops.priority_max = prio_max;
  const auto r = make_realtime(80, 16 * 1024, ops);
  EXPECT_EQ(r.status, Status::kNotSupported);
  EXPECT_FALSE(r.sched_fifo);
  EXPECT_FALSE(r.memory_locked);
  EXPECT_NE(r.warning.find("SCHED_FIFO"), std::string::npos) << r.warning;
  EXPECT_NE(r.warning.find("mlockall"), std::string::npos) << r.warning;
  EXPECT_NE(r.warning.find("CAP_SYS_NICE"), std::string::npos) << r.warning;
}

TEST(Realtime, PartialSuccessIsReportedAsSuch) {
  RealtimeOps ops;
  ops.set_fifo = accept_any;
  ops.lock_all = refuse_enomem;
  ops.priority_min = prio_min;
  ops.priority_max = prio_max;
  const auto r = make_realtime(10, 0, ops);
  EXPECT_EQ(r.status, Status::kNotSupported);
  EXPECT_TRUE(r.sched_fifo);
  EXPECT_FALSE(r.memory_locked);
  EXPECT_NE(r.warning.find("RLIMIT_MEMLOCK"), std::string::npos) << r.warning;
  ops.lock_all = accept_any;
  const auto ok = make_realtime(10, 0, ops);
  EXPECT_EQ(ok.status, Status::kOk);
  EXPECT_TRUE(ok.warning.empty());
}

TEST(Realtime, ImpossiblePriorityOnTheRealCallsChangesNothing) {
  int policy_before = 0;
  sched_param p_before{};
  ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy_before, &p_before), 0);
  const auto r = make_realtime(1000);
  EXPECT_EQ(r.status, Status::kInvalid);
  EXPECT_FALSE(r.sched_fifo);
  EXPECT_FALSE(r.memory_locked);
  EXPECT_NE(r.warning.find("1000"), std::string::npos) << r.warning;
  int policy_after = 0;
  sched_param p_after{};
  ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy_after, &p_after), 0);
  EXPECT_EQ(policy_after, policy_before);
  EXPECT_EQ(r.warning.empty(), false);
}

TEST(Realtime, RealCallsEitherSucceedOrFallBackCleanly) {
  // Whatever this machine allows (root with or without CAP_SYS_NICE in a container): ok, or a
  // warning. The thread is put back to SCHED_OTHER and memory unlocked afterwards.
  const auto r = make_realtime(1, 16 * 1024);
  if (r.status == Status::kOk) {
    EXPECT_TRUE(r.sched_fifo && r.memory_locked);
    EXPECT_TRUE(r.warning.empty());
  } else {
    EXPECT_EQ(r.status, Status::kNotSupported);
    EXPECT_FALSE(r.warning.empty());
  }
  RecordProperty("realtime_status", mwd::hal::to_string(r.status));
  RecordProperty("realtime_warning", r.warning);
  sched_param p{};
  p.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
  munlockall();
}

TEST(Realtime, TrulyUnprivilegedChildFallsBackWithAWarning) {
  // A forked child gives up root (RLIMIT_RTPRIO 0, RLIMIT_MEMLOCK 64 KiB, uid/gid nobody: no
  // capabilities left) and calls the real system calls: both must be refused, the call must
  // return kNotSupported with a warning, and the child must exit normally.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    rlimit rt{0, 0};
    rlimit ml{64 * 1024, 64 * 1024};
    setrlimit(RLIMIT_RTPRIO, &rt);
    setrlimit(RLIMIT_MEMLOCK, &ml);
    if (getuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
    const auto r = make_realtime(10, 16 * 1024);
    char buf[512];
    const int n = std::snprintf(buf, sizeof buf, "%d %d %d %s", static_cast<int>(r.status), r.sched_fifo ? 1 : 0,
                                r.memory_locked ? 1 : 0, r.warning.c_str());
    if (n > 0 && write(fds[1], buf, static_cast<std::size_t>(n)) < 0) _exit(4);
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[256];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int wstatus = 0;
  ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFEXITED(wstatus)) << "the child crashed";
  ASSERT_EQ(WEXITSTATUS(wstatus), 0) << "could not drop privileges / report";
  int status = -1, fifo = -1, locked = -1;
  ASSERT_EQ(std::sscanf(out.c_str(), "%d %d %d", &status, &fifo, &locked), 3) << out;
  EXPECT_EQ(status, static_cast<int>(Status::kNotSupported)) << out;
  EXPECT_EQ(fifo, 0) << out;
  EXPECT_NE(out.find("SCHED_FIFO"), std::string::npos) << out;
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer intercepts mlockall() as a no-op returning 0: nothing to check there.
  (void)locked;
#else
  EXPECT_EQ(locked, 0) << out;
  EXPECT_NE(out.find("mlockall"), std::string::npos) << out;
#endif
  RecordProperty("unprivileged_warning", out);
}

}  // namespace
