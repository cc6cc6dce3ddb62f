// Line reader for candump logs: big blocks, no per-line allocation, bounded line length (a longer
// line is reported and skipped, so garbage without newlines cannot grow memory: the buffer is the
// block + kMaxLine, whatever the input). A UTF-8 byte order mark before the first line is dropped.
// From a FILE (fread), or from a file descriptor with a stop flag (mwd-decode): read() waits in
// poll() with a timeout, so a set flag (SIGINT, SIGTERM) ends next() at once, also on an idle
// pipe or FIFO and inside an endless line.
#pragma once

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <vector>

namespace mwd::surface {

class LineReader {
 public:
  static constexpr std::size_t kMaxLine = 4096;

  explicit LineReader(std::FILE* f, std::size_t block = 1u << 20) : f_(f), buf_(block + kMaxLine) {}
  LineReader(int fd, const volatile std::sig_atomic_t* stop, std::size_t block = 1u << 20)
      : fd_(fd), stop_(stop), buf_(block + kMaxLine) {}

  /// Called (file descriptor mode) before the reader waits for input that is not there yet: the
  /// caller's moment to write out what it has (a live pipe's output is not held back).
  void on_idle(void (*fn)(void*), void* ctx) {
    idle_ = fn;
    idle_ctx_ = ctx;
  }

  /// next() ended because the stop flag was set (the partial line, if any, is dropped).
  bool stopped() const { return stopped_; }
  /// next() ended on a read error (file descriptor mode; with a FILE, see ferror).
  bool error() const { return error_; }

  /// Next line without '\n'. `too_long` is set for a line over kMaxLine (its text is cut).
  /// Returns false at the end of input.
  bool next(std::string_view& line, bool& too_long) {
    too_long = false;
    for (;;) {
      const char* start = buf_.data() + pos_;
      const char* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - pos_));
      if (nl) {
        pos_ = static_cast<std::size_t>(nl - buf_.data()) + 1;
        if (skipping_) {  // the end of an over-long line already reported
          skipping_ = false;
          continue;
        }
        line = std::string_view(start, static_cast<std::size_t>(nl - start));
        drop_bom(line);
        if (line.size() > kMaxLine) {
          line = line.substr(0, kMaxLine);
          too_long = true;
        }
        return true;
      }
      if (skipping_) {
        pos_ = end_;
      } else if (end_ - pos_ > kMaxLine) {  // over the limit: report once (cut), skip to its '\n'
        line = std::string_view(start, kMaxLine);
        first_ = false;
        pos_ = end_;
        skipping_ = true;
        too_long = true;
        return true;
      }
      if (stopped_ || error_) return false;
      if (eof_) {
        if (pos_ == end_) return false;
        line = std::string_view(start, end_ - pos_);
        drop_bom(line);
        pos_ = end_;
        return true;
      }
      // Move the partial line to the front and read more behind it.
      const std::size_t rest = end_ - pos_;
      std::memmove(buf_.data(), buf_.data() + pos_, rest);
      pos_ = 0;
      end_ = rest;
      const std::size_t n = fill(buf_.data() + end_, buf_.size() - end_);
      end_ += n;
      if (n == 0 && !stopped_ && !error_) eof_ = true;
    }
  }

 private:
  static constexpr int kPollMs = 100;  ///< how often an idle read looks at the stop flag

  void drop_bom(std::string_view& line) {
    if (!first_) return;
    first_ = false;
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
  }

  /// Reads up to n bytes into p; 0 at the end of input, on a stop or an error.
  std::size_t fill(char* p, std::size_t n) {
    if (f_) return std::fread(p, 1, n, f_);
    for (;;) {
      if (*stop_) {
        stopped_ = true;
        return 0;
      }
      pollfd pf{fd_, POLLIN, 0};
      int pr = ::poll(&pf, 1, 0);
      if (pr == 0 && idle_) idle_(idle_ctx_);
      if (pr == 0) pr = ::poll(&pf, 1, kPollMs);
      if (pr == 0 || (pr < 0 && errno == EINTR)) continue;
      const ssize_t r = pr < 0 ? -1 : ::read(fd_, p, n);
      if (r > 0) return static_cast<std::size_t>(r);
      if (r == 0) return 0;
      if (errno == EINTR || errno == EAGAIN) continue;
      error_ = true;
      return 0;
    }
  }

  std::FILE* f_ = nullptr;
  int fd_ = -1;
  const volatile std::sig_atomic_t* stop_ = nullptr;
  void (*idle_)(void*) = nullptr;
  void* idle_ctx_ = nullptr;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false, skipping_ = false, first_ = true, stopped_ = false, error_ = false;
};

}  // namespace mwd::surface
