// Sample logs (one row per ADC conversion) and frames CSV files: reading, frame assembly, writing.
//
// Sample log: header `t_s,channel,value` (extra columns may follow and are ignored); one row per
// conversion in time order; `#` lines are comments; channels gx gy gz (g), mx my mz (nT), vsup (V),
// temp (°C). The poll order is inferred from the first frame (the rows up to the first repeated
// channel). An optional 4th column `flags` (decimal) is OR-ed into the row's frame.
//
// What bad input gets (see docs/input-handling.md):
//   fatal (one-line error naming the line, exit 2): missing/wrong header, no rows, binary garbage
//     before the header (found within its first 4096 bytes), a first frame that lacks one of gx..mz.
//   the row's frame flagged, the rest processed (warning naming the line on stderr, exit 3):
//     non-numeric or NaN/inf fields, a t_s beyond +-4e9 s, unknown channel, too few fields, absurd magnitude, line over
//     4096 bytes or holding control bytes, a timestamp going backwards (TIME_ORDER), a truncated last
//     line; a frame missing a channel of the poll order is flagged MISSING.
//   A lone timestamp more than kJumpS from the time base whose next good row is nearer the base
//     than to it is an outlier: row dropped, its frame TIME_ORDER, the base unchanged. A jump the
//     next row follows is a real step and becomes the base (a step back is flagged TIME_ORDER).
//   Bounded memory whatever the input: a frame holds at most one row per channel; bad rows are
//     counted, not kept (a run of them read ahead keeps kMaxHeldBadRun, the rest only counted), and
//     at most kMaxIssues issues wait for the caller.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "mwd/algo/channels.hpp"
#include "mwd/fw/pipeline.hpp"

namespace mwd::sim {

/// Reads one line of at most kMaxLine bytes; longer lines are consumed and reported as too long.
class LineReader {
 public:
  static constexpr std::size_t kMaxLine = 4096;
  /// `stop` (optional): polled while an overlong line is skipped; non-zero ends the line and the input.
  explicit LineReader(std::FILE* f, int (*stop)() = nullptr) : f_(f), stop_(stop) {}
  /// false at end of file. `too_long` / `had_newline` describe the line returned. With
  /// `stop_when_long` an overlong line is returned after kMaxLine bytes, the rest left unread (for
  /// input that may not be text at all: /dev/zero has no newline).
  bool next(std::string& line, bool& too_long, bool& had_newline, bool stop_when_long = false);
  std::size_t line_no() const { return line_no_; }

 private:
  std::FILE* f_;
  int (*stop_)();
  std::size_t line_no_ = 0;
};

struct LogIssue {
  std::size_t line;
  std::string what;
};

/// Builds frames from a sample log, one frame at a time.
class FrameAssembler {
 public:
  /// `stop` (optional, e.g. "a signal came"): polled for every row; non-zero ends the input there.
  explicit FrameAssembler(std::FILE* in, int (*stop)() = nullptr) : reader_(in, stop), stop_(stop) {}

  /// Reads the header and the first frame; on failure `fatal_error()` says why.
  bool start();
  /// Next frame; false at end of input.
  bool next(algo::FrameSamples<double>& out);

  const std::string& fatal_error() const { return fatal_; }
  const std::vector<algo::Channel>& poll_order() const { return order_; }
  /// Row-level problems met so far (frames flagged); drained by the caller. At most kMaxIssues are
  /// kept between drains; bad_rows() counts them all.
  std::vector<LogIssue>& issues() { return issues_; }
  std::size_t bad_rows() const { return bad_rows_; }

  static constexpr std::size_t kMaxIssues = 64;
  static constexpr std::size_t kMaxHeldBadRun = 16;
  /// A timestamp this far (s) from the time base is checked against the next row: outlier or step.
  static constexpr double kJumpS = 0.1;
  /// Whether an accelerometer row of the last frame carried SATURATED, and the first such instant.
  bool accel_saturated() const { return accel_sat_; }
  std::int64_t accel_saturated_t_ns() const { return t_sat_ns_; }

 private:
  struct Row {
    bool ok = false;
    bool has_channel = false;
    algo::Channel ch = algo::Channel::gx;
    double t_s = 0, value = 0;
    std::size_t line = 0;
    std::string what;  ///< why the row is bad
    std::uint32_t flags = 0;  ///< optional 4th column `flags` (what the probe flagged at conversion)
    std::size_t more = 0;     ///< bad rows after this bad one, counted but not kept
  };
  bool read_row(Row& r);  // false at EOF
  bool take(Row& r);      // the next row: read ahead or from the input; false at EOF
  void hold(Row r);       // appends a row read ahead, folding long runs of bad rows
  bool lone_outlier(const Row& r);
  bool check_time(algo::FrameSamples<double>& f, const Row& r);
  void add(algo::FrameSamples<double>& f, const Row& r);
  void issue(std::size_t line, std::string what, std::size_t count = 1);

  LineReader reader_;
  int (*stop_)();
  std::vector<algo::Channel> order_;
  std::deque<Row> pending_;  // rows read ahead (first frame, look-ahead, the row that starts the next frame)
  std::vector<LogIssue> issues_;
  std::string fatal_;
  std::size_t bad_rows_ = 0;
  std::uint32_t seq_ = 0;
  double last_t_ = 0;  // the time base: the last good row's t_s that was not an outlier
  bool have_base_ = false;
  bool eof_ = false;
  bool flags_col_ = false;
  bool accel_sat_ = false;
  std::int64_t t_sat_ns_ = 0;
};

/// Frames CSV: the header and one row per frame.
void write_frames_header(std::FILE* out);
void write_frame_row(std::FILE* out, const fw::FrameResult& r);
std::string flag_names(std::uint32_t flags);

/// Sample log as the probe writes it: `t_s,channel,value,flags` (flags: what the front end raised
/// for that conversion, so a replay reproduces the frames), values with 17 significant digits.
void write_samples_header(std::FILE* out);
void write_sample_row(std::FILE* out, std::int64_t t_ns, algo::Channel ch, double value, std::uint32_t flags);

}  // namespace mwd::sim
