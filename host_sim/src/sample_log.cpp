#include "mwd/sim/sample_log.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mwd::sim {

bool LineReader::next(std::string& line, bool& too_long, bool& had_newline, bool stop_when_long) {
  line.clear();
  too_long = false;
  had_newline = false;
  int c = 0;
  bool any = false;
  std::size_t skipped = 0;
  while ((c = std::fgetc(f_)) != EOF) {
    any = true;
    if (c == '\n') {
      had_newline = true;
      break;
    }
    if (line.size() < kMaxLine) {
      line.push_back(static_cast<char>(c));
    } else {
      too_long = true;
      if (stop_when_long) break;
      if (stop_ != nullptr && (++skipped & 0xFFFFu) == 0 && stop_() != 0) break;
    }
  }
  if (!any) return false;
  ++line_no_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

namespace {

bool has_control_bytes(const std::string& s) {
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 && c != '\t') return true;
    if (c == 0x7F) return true;
  }
  return false;
}

/// Splits on commas into at most `n` fields (the rest ignored); trims spaces.
std::size_t split(const std::string& s, std::string_view* fields, std::size_t n) {
  std::size_t count = 0, start = 0;
  while (count < n) {
    std::size_t end = s.find(',', start);
    std::string_view f(s.data() + start, (end == std::string::npos ? s.size() : end) - start);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    fields[count++] = f;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return count;
}

bool parse_double(std::string_view f, double& out) {
  if (f.empty() || f.size() > 64) return false;
  char buf[72];
  std::memcpy(buf, f.data(), f.size());
  buf[f.size()] = '\0';
  char* end = nullptr;
  errno = 0;
  out = std::strtod(buf, &end);
  if (end != buf + f.size()) return false;
  if (errno == ERANGE && std::fabs(out) > 1.0) return false;  // overflow
  return std::isfinite(out);
}

bool parse_flags(std::string_view f, std::uint32_t& out) {
  if (f.empty() || f.size() > 10) return false;
  std::uint64_t v = 0;
  for (char c : f) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (v > 0xFFFFFFFFull) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

/// Timestamps are int64 nanoseconds from here on; within +-4e9 s (epoch seconds up to 2096) every
/// difference of two of them fits in int64 too (beyond, llround and the differences overflow).
constexpr double kMaxAbsTimeS = 4e9;

/// Physically possible magnitudes; beyond them a row is garbage, not a measurement.
bool plausible(algo::Channel c, double v) {
  switch (c) {
    case algo::Channel::gx:
    case algo::Channel::gy:
    case algo::Channel::gz: return std::fabs(v) <= 50.0;        // g
    case algo::Channel::mx:
    case algo::Channel::my:
    case algo::Channel::mz: return std::fabs(v) <= 1.0e6;       // nT
    case algo::Channel::vsup: return std::fabs(v) <= 1000.0;    // V
    case algo::Channel::temp: return v >= -273.15 && v <= 1000.0;  // °C
  }
  return false;
}

}  // namespace

void FrameAssembler::issue(std::size_t line, std::string what, std::size_t count) {
  bad_rows_ += count;
  if (issues_.size() < kMaxIssues) issues_.push_back({line, std::move(what)});
}

bool FrameAssembler::take(Row& r) {
  if (!pending_.empty()) {
    r = std::move(pending_.front());
    pending_.pop_front();
    return true;
  }
  return !eof_ && read_row(r);
}

void FrameAssembler::hold(Row r) {
  if (!r.ok) {
    std::size_t run = 0;
    for (auto it = pending_.rbegin(); it != pending_.rend() && !it->ok && run < kMaxHeldBadRun; ++it) ++run;
    if (run == kMaxHeldBadRun) {
      pending_.back().more += 1 + r.more;
      return;
    }
  }
  pending_.push_back(std::move(r));
}

bool FrameAssembler::lone_outlier(const Row& r) {
  std::size_t i = 0;
  for (;;) {
    for (; i < pending_.size(); ++i) {
      const Row& n = pending_[i];
      if (n.ok) return std::fabs(n.t_s - last_t_) < std::fabs(n.t_s - r.t_s);
    }
    Row n;
    if (eof_ || !read_row(n)) return false;  // the last row: nothing to tell a step from an outlier
    hold(std::move(n));
  }
}

/// Flags `f` for r's timestamp and moves the time base; false if r is an outlier (dropped).
bool FrameAssembler::check_time(algo::FrameSamples<double>& f, const Row& r) {
  const double d = r.t_s - last_t_;
  if (have_base_ && std::fabs(d) > kJumpS) {
    char s[64];
    static_cast<void>(std::snprintf(s, sizeof s, "%+.6g s", d));  // fits: 13 characters at most
    if (lone_outlier(r)) {
      f.flags |= algo::kFlagTimeOrder;
      issue(r.line, std::string("timestamp ") + s + " from its neighbours: a lone outlier, row dropped");
      return false;
    }
    if (d < 0) {
      f.flags |= algo::kFlagTimeOrder;
      issue(r.line, std::string("timestamp steps back ") + s + " and the rows after it follow: the new time base");
    }
    last_t_ = r.t_s;
  } else if (have_base_ && d < 0) {
    f.flags |= algo::kFlagTimeOrder;
    issue(r.line, "timestamp goes backwards");
  } else {
    last_t_ = r.t_s;
    have_base_ = true;
  }
  return true;
}

bool FrameAssembler::read_row(Row& r) {
  std::string line;
  bool too_long = false, had_nl = false;
  while ((stop_ == nullptr || stop_() == 0) && reader_.next(line, too_long, had_nl)) {
    r = Row{};
    r.line = reader_.line_no();
    if (too_long) {
      r.what = ("line longer than 4096 bytes");
      return true;
    }
    if (line.empty() || line[0] == '#') continue;
    if (has_control_bytes(line)) {
      r.what = ("control or binary bytes in the line");
      return true;
    }
    std::string_view fields[4];
    const std::size_t n = split(line, fields, 4);
    if (n < 3) {
      r.what = (had_nl ? "expected 3 fields t_s,channel,value" : "truncated last line");
      return true;
    }
    if (!parse_double(fields[0], r.t_s)) {
      r.what = ("t_s is not a finite number: '" + std::string(fields[0].substr(0, 32)) + "'");
      return true;
    }
    if (std::fabs(r.t_s) > kMaxAbsTimeS) {
      r.what = ("t_s out of range (beyond +-4e9 s): '" + std::string(fields[0].substr(0, 32)) + "'");
      return true;
    }
    if (!algo::channel_from_name(fields[1], r.ch)) {
      r.what = ("unknown channel '" + std::string(fields[1].substr(0, 32)) +
                        "' (expected gx gy gz mx my mz vsup temp)");
      return true;
    }
    r.has_channel = true;
    if (!parse_double(fields[2], r.value)) {
      r.what = (std::string(had_nl ? "" : "truncated last line: ") + "value is not a finite number: '" +
                        std::string(fields[2].substr(0, 32)) + "'");
      return true;
    }
    if (!plausible(r.ch, r.value)) {
      r.what = ("absurd magnitude for " + std::string(fields[1]) + ": " + std::string(fields[2].substr(0, 32)));
      return true;
    }
    if (flags_col_) {
      if (n < 4 || !parse_flags(fields[3], r.flags)) {
        r.what = "flags column is not an unsigned integer";
        return true;
      }
    }
    r.ok = true;
    return true;
  }
  eof_ = true;
  return false;
}

bool FrameAssembler::start() {
  std::string line;
  bool too_long = false, had_nl = false;
  bool got_header = false;
  while (reader_.next(line, too_long, had_nl, true)) {
    if (too_long && !has_control_bytes(line)) {
      fatal_ = "line " + std::to_string(reader_.line_no()) + ": expected header 't_s,channel,value', got an overlong line";
      return false;
    }
    if (reader_.line_no() == 1 && line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF &&
        static_cast<unsigned char>(line[1]) == 0xBB && static_cast<unsigned char>(line[2]) == 0xBF)
      line.erase(0, 3);  // UTF-8 byte order mark
    if (line.empty() || line[0] == '#') continue;
    std::string_view f[4];
    const std::size_t n = split(line, f, 4);
    if (has_control_bytes(line) || n < 3 || f[0] != "t_s" || f[1] != "channel" || f[2] != "value") {
      std::string shown = has_control_bytes(line) ? std::string("binary data") : "'" + line.substr(0, 40) + "'";
      fatal_ = "line " + std::to_string(reader_.line_no()) +
               ": expected header 't_s,channel,value', got " + shown + " (is this a sample log?)";
      return false;
    }
    got_header = true;
    flags_col_ = n >= 4 && f[3] == "flags";
    break;
  }
  if (!got_header) {
    fatal_ = "line " + std::to_string(reader_.line_no()) + ": no header 't_s,channel,value' (empty input?)";
    return false;
  }
  // First frame: rows until a channel repeats. Bad rows inside it are kept for next().
  std::uint8_t seen = 0;
  Row r;
  while (read_row(r)) {
    hold(r);
    if (!r.ok || !r.has_channel) continue;
    if (seen & algo::bit(r.ch)) break;
    seen = static_cast<std::uint8_t>(seen | algo::bit(r.ch));
    order_.push_back(r.ch);
  }
  if (order_.empty()) {
    fatal_ = "line " + std::to_string(reader_.line_no()) + ": no valid sample rows after the header";
    return false;
  }
  for (int i = 0; i < 6; ++i) {
    const auto c = static_cast<algo::Channel>(i);
    if (!(seen & algo::bit(c))) {
      fatal_ = "line " + std::to_string(pending_.empty() ? reader_.line_no() : pending_.back().line) +
               ": the first frame (poll order inferred from it) lacks channel " +
               std::string(algo::kChannelNames[static_cast<std::size_t>(i)]) + "; need all of gx gy gz mx my mz";
      return false;
    }
  }
  return true;
}

void FrameAssembler::add(algo::FrameSamples<double>& f, const Row& r) {
  if (!r.ok) {
    f.flags |= algo::kFlagBadInput;
    issue(r.line, r.what);
    if (r.more > 0) issue(r.line, "and " + std::to_string(r.more) + " more bad lines after it", r.more);
    return;
  }
  if (!check_time(f, r)) return;
  f.flags |= r.flags;
  f[r.ch] = r.value;
  f.t(r.ch) = std::llround(r.t_s * 1e9);
  const int ci = algo::index(r.ch);
  if ((r.flags & algo::kFlagSaturated) && ci < 3 && (!accel_sat_ || f.t(r.ch) < t_sat_ns_)) {
    accel_sat_ = true;
    t_sat_ns_ = f.t(r.ch);
  }
  f.present = static_cast<std::uint8_t>(f.present | algo::bit(r.ch));
}

bool FrameAssembler::next(algo::FrameSamples<double>& out) {
  out = algo::FrameSamples<double>{};
  accel_sat_ = false;
  t_sat_ns_ = 0;
  bool any = false;
  Row r;
  std::uint8_t want = 0;
  for (auto c : order_) want = static_cast<std::uint8_t>(want | algo::bit(c));
  while (take(r)) {
    // Boundaries follow the good rows: bad rows ahead of a frame's first good row belong to it
    // (a frame of bad rows alone would shift every later seq).
    if (r.ok && r.has_channel) {
      // A row starts the next frame if its channel is the first of the poll order or already here.
      if (out.present != 0 && (r.ch == order_.front() || out.has(r.ch))) {
        pending_.push_front(std::move(r));
        break;
      }
    } else if ((out.present & want) == want) {
      // A bad row after a complete frame belongs to the next one: the good frame stays clean.
      pending_.push_front(std::move(r));
      break;
    }
    add(out, r);
    any = true;
  }
  if (!any) return false;
  if ((out.present & want) != want) out.flags |= algo::kFlagMissing;
  out.seq = seq_++;
  return true;
}

std::string flag_names(std::uint32_t flags) {
  std::string s;
  for (const auto& fn : algo::kFlagNames) {
    if (flags & fn.bit) {
      if (!s.empty()) s += '|';
      s += fn.name;
    }
  }
  return s;
}

void write_frames_header(std::FILE* out) {
  std::fputs("t_s,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,tf_type,flags,seq,flag_names\n", out);
}

void write_frame_row(std::FILE* out, const fw::FrameResult& r) {
  std::fprintf(out, "%.9f,%.6f,%.6f,%.6f,%.7f,%.3f,%.6f,%s,%u,%u,%s\n", r.t_s(), r.inc_deg, r.azi_deg, r.tf_deg,
               r.gtotal_g, r.btotal_nT, r.dip_deg, algo::to_string(r.tf_type), static_cast<unsigned>(r.flags),
               static_cast<unsigned>(r.seq), flag_names(r.flags).c_str());
}

void write_samples_header(std::FILE* out) { std::fputs("t_s,channel,value,flags\n", out); }

void write_sample_row(std::FILE* out, std::int64_t t_ns, algo::Channel ch, double value, std::uint32_t flags) {
  // t_s with 9 decimals is the nanosecond timestamp exactly; 17 significant digits round-trip a double.
  const long long ns = t_ns;
  const long long sec = ns >= 0 ? ns / 1000000000LL : -((-ns + 999999999LL) / 1000000000LL);
  const long long frac = ns - sec * 1000000000LL;
  std::fprintf(out, "%lld.%09lld,%s,%.17g,%u\n", sec, frac,
               algo::kChannelNames[static_cast<std::size_t>(algo::index(ch))].data(), value,
               static_cast<unsigned>(flags));
}

}  // namespace mwd::sim
