// Line reader for candump logs: big blocks through fread, no per-line allocation, bounded line
// length (a longer line is reported and skipped, so garbage without newlines cannot grow memory).
#pragma once

#include <cstdio>
#include <cstring>
#include <string_view>
#include <vector>

namespace mwd::surface {

class LineReader {
 public:
  static constexpr std::size_t kMaxLine = 4096;

  explicit LineReader(std::FILE* f, std::size_t block = 1u << 20) : f_(f), buf_(block + kMaxLine) {}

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
        pos_ = end_;
        skipping_ = true;
        too_long = true;
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        line = std::string_view(start, end_ - pos_);
        pos_ = end_;
        return true;
      }
      // Move the partial line to the front and read more behind it.
      const std::size_t rest = end_ - pos_;
      std::memmove(buf_.data(), buf_.data() + pos_, rest);
      pos_ = 0;
      end_ = rest;
      const std::size_t n = std::fread(buf_.data() + end_, 1, buf_.size() - end_, f_);
      end_ += n;
      if (n == 0) eof_ = true;
    }
  }

 private:
  std::FILE* f_;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false, skipping_ = false;
};

}  // namespace mwd::surface
