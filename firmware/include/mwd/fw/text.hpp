// Text output without stdio: a fixed buffer and integer-only formatting (printf's floating point
// would pull malloc and dtoa into the MCU images). The same code writes the MCU's output and the
// host comparator's, so both print identical text from identical values.
#pragma once

#include <cstddef>
#include <cstdint>

#include "mwd/algo/flags.hpp"

/// Output formatting (the frames CSV, the raw log, candump lines): off every frame's measured work
/// and not hot, so GCC optimises it for size (`cold`; at -O3 the M4F image's double formatting
/// alone took 10 KiB of its 128).
#if defined(__GNUC__)
#define MWD_FW_TEXT_OUT __attribute__((cold))
#else
#define MWD_FW_TEXT_OUT
#endif

namespace mwd::fw {

template <std::size_t N>
class Line {
 public:
  Line& str(const char* s) {
    while (*s != '\0') ch(*s++);
    return *this;
  }
  Line& ch(char c) {
    if (len_ + 1 < N) buf_[len_++] = c;
    else truncated_ = true;
    buf_[len_] = '\0';
    return *this;
  }
  Line& u64(std::uint64_t v) {
    char tmp[21];
    int n = 0;
    do {
      tmp[n++] = static_cast<char>('0' + static_cast<int>(v % 10u));
      v /= 10u;
    } while (v != 0);
    while (n > 0) ch(tmp[--n]);
    return *this;
  }
  Line& i64(std::int64_t v) {
    if (v < 0) {
      ch('-');
      return u64(static_cast<std::uint64_t>(-(v + 1)) + 1u);
    }
    return u64(static_cast<std::uint64_t>(v));
  }
  /// `digits` hex digits, upper case, zero-padded.
  Line& hex(std::uint64_t v, int digits) {
    for (int i = digits - 1; i >= 0; --i) ch("0123456789ABCDEF"[(v >> (4 * i)) & 0xFu]);
    return *this;
  }
  /// Fixed-point decimal with `decimals` (0..9) places, rounded half away from zero; "nan",
  /// "inf", "-inf" for non-finite values, and "ovf" beyond ±9.2e18 / 10^decimals.
  Line& fixed(double v, int decimals) {
    if (v != v) return str("nan");
    if (v - v != 0.0) return str(v > 0 ? "inf" : "-inf");
    std::uint64_t scale = 1;
    for (int i = 0; i < decimals; ++i) scale *= 10u;
    const bool neg = v < 0;
    const double a = (neg ? -v : v) * static_cast<double>(scale) + 0.5;
    if (!(a < 9.2e18)) return str("ovf");
    const auto q = static_cast<std::uint64_t>(a);
    if (neg && q != 0) ch('-');
    u64(q / scale);
    if (decimals > 0) {
      ch('.');
      std::uint64_t f = q % scale;
      char tmp[10];
      for (int i = decimals - 1; i >= 0; --i) {
        tmp[i] = static_cast<char>('0' + static_cast<int>(f % 10u));
        f /= 10u;
      }
      for (int i = 0; i < decimals; ++i) ch(tmp[i]);
    }
    return *this;
  }
  /// The set flags' names joined by '|'.
  Line& flag_names(std::uint32_t flags) {
    bool first = true;
    for (const auto& fn : algo::kFlagNames) {
      if (!(flags & fn.bit)) continue;
      if (!first) ch('|');
      str(fn.name);
      first = false;
    }
    return *this;
  }

  const char* c_str() const { return buf_; }
  std::size_t size() const { return len_; }
  bool truncated() const { return truncated_; }
  void clear() {
    len_ = 0;
    buf_[0] = '\0';
    truncated_ = false;
  }

 private:
  char buf_[N]{};
  std::size_t len_ = 0;
  bool truncated_ = false;
};

}  // namespace mwd::fw
