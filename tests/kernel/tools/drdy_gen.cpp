// mwd-drdy-gen: the ADC's data-ready line in the VM: toggles a gpio-sim input line (writes
// pull-up / pull-down to SYSFS_LINE/pull) every PERIOD_US on CLOCK_MONOTONIC, COUNT times
// (0: until killed), so that the line gives one edge per period.
//   mwd-drdy-gen /sys/devices/platform/gpio-sim.0/gpiochip0/sim_gpio4 1000 0
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: mwd-drdy-gen SYSFS_LINE_DIR PERIOD_US [COUNT]\n");
    return 2;
  }
  const std::string path = std::string(argv[1]) + "/pull";
  const long period_ns = std::atol(argv[2]) * 1000L;
  const long count = argc > 3 ? std::atol(argv[3]) : 0;
  const int fd = ::open(path.c_str(), O_WRONLY);
  if (fd < 0 || period_ns <= 0) {
    std::perror(path.c_str());
    return 2;
  }
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  bool up = false;
  for (long n = 0; count == 0 || n < count; ++n) {
    t.tv_nsec += period_ns;
    while (t.tv_nsec >= 1000000000L) {
      t.tv_nsec -= 1000000000L;
      ++t.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
    up = !up;
    const char* v = up ? "pull-up" : "pull-down";
    if (::pwrite(fd, v, up ? 7 : 9, 0) < 0) {
      std::perror("write");
      return 1;
    }
  }
  return 0;
}
