// ARM semihosting (the debugger/emulator services a `bkpt 0xAB` on M-profile cores): files and
// the console on the host, and the exit status. Used by the MCU images under QEMU
// (`-semihosting-config enable=on,target=native`) in place of a UART. No newlib stdio: that
// would pull in malloc (its buffers, dtoa). Everything here is a few instructions around bkpt.
#pragma once

#include <cstddef>
#include <cstdint>

namespace mwd::hal::cortex_m::semihost {

enum Op : std::uint32_t {
  kSysOpen = 0x01,
  kSysClose = 0x02,
  kSysWrite = 0x05,
  kSysGetCmdline = 0x15,
  kSysExit = 0x18,
  kSysExitExtended = 0x20,
};

inline std::int32_t call(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return static_cast<std::int32_t>(r0);
}

/// Opens a host file for writing ("w"; ":tt" is the console). Returns the handle, or -1.
inline std::int32_t open_write(const char* path) {
  std::size_t n = 0;
  while (path[n] != '\0') ++n;
  const std::uint32_t args[3] = {reinterpret_cast<std::uintptr_t>(path), 4u /* "w" */,
                                 static_cast<std::uint32_t>(n)};
  return call(kSysOpen, args);
}

/// Writes all of buf; returns false if the host wrote less.
inline bool write(std::int32_t fd, const char* buf, std::size_t n) {
  const std::uint32_t args[3] = {static_cast<std::uint32_t>(fd), reinterpret_cast<std::uintptr_t>(buf),
                                 static_cast<std::uint32_t>(n)};
  return call(kSysWrite, args) == 0;
}

inline void close(std::int32_t fd) {
  const std::uint32_t args[1] = {static_cast<std::uint32_t>(fd)};
  (void)call(kSysClose, args);
}

/// The command line the host gives the program (QEMU: -append), NUL-terminated; false if none.
inline bool command_line(char* buf, std::size_t n) {
  if (n < 2) return false;
  std::uint32_t args[2] = {reinterpret_cast<std::uintptr_t>(buf), static_cast<std::uint32_t>(n - 1)};
  if (call(kSysGetCmdline, args) != 0) return false;
  buf[args[1] < n ? args[1] : n - 1] = '\0';
  return true;
}

/// Ends the emulation: status 0 (ADP_Stopped_ApplicationExit) or 1 (any other reason).
[[noreturn]] inline void exit(int status) {
  const std::uintptr_t reason = status == 0 ? 0x20026u : 0x20023u;  // ApplicationExit : RunTimeErrorUnknown
  (void)call(kSysExit, reinterpret_cast<const void*>(reason));
  for (;;) {
  }
}

/// Ends the emulation with exit status `code` (SYS_EXIT_EXTENDED, ApplicationExit + subcode; QEMU
/// exits with the subcode). Used for statuses other than 0/1, e.g. the watchdog's.
[[noreturn]] inline void exit_code(std::uint32_t code) {
  const std::uint32_t args[2] = {0x20026u, code};
  (void)call(kSysExitExtended, args);
  for (;;) {
  }
}

/// A buffered host file: one static buffer per file, flushed when full and on close.
template <std::size_t N = 512>
class File {
 public:
  bool open(const char* path) {
    fd_ = open_write(path);
    len_ = 0;
    ok_ = fd_ >= 0;
    return ok_;
  }
  void put(const char* s, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (len_ == N) flush();
      buf_[len_++] = s[i];
    }
  }
  void put(const char* s) {
    std::size_t n = 0;
    while (s[n] != '\0') ++n;
    put(s, n);
  }
  void flush() {
    if (len_ > 0 && fd_ >= 0 && !write(fd_, buf_, len_)) ok_ = false;
    len_ = 0;
  }
  void close() {
    flush();
    if (fd_ >= 0) semihost::close(fd_);
    fd_ = -1;
  }
  bool ok() const { return ok_; }

 private:
  char buf_[N]{};
  std::size_t len_ = 0;
  std::int32_t fd_ = -1;
  bool ok_ = false;
};

}  // namespace mwd::hal::cortex_m::semihost
