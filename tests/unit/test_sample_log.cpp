// Sample-log parsing and frame assembly: the poll order, frame boundaries, and every bad row.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mwd/sim/sample_log.hpp"

using mwd::algo::Channel;
using mwd::algo::FrameSamples;
using namespace mwd::algo;

namespace {

struct Mem {
  std::string text;
  std::FILE* f;
  explicit Mem(std::string t) : text(std::move(t)), f(fmemopen(text.data(), text.size(), "r")) {}
  // Owns the stream: a copy would close it twice.
  Mem(const Mem&) = delete;
  Mem& operator=(const Mem&) = delete;
  Mem(Mem&&) = delete;
  Mem& operator=(Mem&&) = delete;
  ~Mem() {
    if (f) static_cast<void>(std::fclose(f));  // a read-only memory stream
  }
};

std::string frame_rows(double t0, const char* order = "gx gy gz mx my mz vsup temp") {
  std::string s;
  double t = t0;
  std::string o(order);
  std::size_t pos = 0;
  while (pos < o.size()) {
    std::size_t e = o.find(' ', pos);
    if (e == std::string::npos) e = o.size();
    const std::string ch = o.substr(pos, e - pos);
    const char* v = ch == "gz" ? "0.8" : ch[0] == 'g' ? "0.4" : ch == "mz" ? "40000" : ch[0] == 'm' ? "10000"
                    : ch == "vsup" ? "24.0" : "85.0";
    char buf[96];
    static_cast<void>(std::snprintf(buf, sizeof buf, "%.6f,%s,%s\n", t, ch.c_str(), v));  // fits
    s += buf;
    t += 0.001;
    pos = e + 1;
  }
  return s;
}

}  // namespace

TEST(FrameAssembler, InfersPollOrderAndGroupsFrames) {
  Mem m("# a comment\nt_s,channel,value\n" + frame_rows(0.0, "gx mx gy my gz mz") +
        frame_rows(0.006, "gx mx gy my gz mz") + frame_rows(0.012, "gx mx gy my gz mz"));
  mwd::sim::FrameAssembler fa(m.f);
  ASSERT_TRUE(fa.start()) << fa.fatal_error();
  const std::vector<Channel> want = {Channel::gx, Channel::mx, Channel::gy, Channel::my, Channel::gz, Channel::mz};
  EXPECT_EQ(fa.poll_order(), want);
  FrameSamples<double> f;
  int n = 0;
  while (fa.next(f)) {
    EXPECT_EQ(f.flags, 0u);
    EXPECT_EQ(f.present, kSensorMask);
    EXPECT_EQ(f.seq, static_cast<std::uint32_t>(n));
    EXPECT_EQ(f.t(Channel::gx), n * 6000000);
    EXPECT_EQ(f.t(Channel::mz), n * 6000000 + 5000000);
    EXPECT_DOUBLE_EQ(f[Channel::mz], 40000.0);
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_EQ(fa.bad_rows(), 0u);
}

TEST(FrameAssembler, HeaderMayCarryExtraColumnsAndCrlf) {
  Mem m("t_s,channel,value,code\r\n0.0,gx,0.1,123\r\n0.001,gy,0.1,5\r\n0.002,gz,0.9,5\r\n0.003,mx,1,5\r\n"
        "0.004,my,1,5\r\n0.005,mz,1,5\r\n");
  mwd::sim::FrameAssembler fa(m.f);
  ASSERT_TRUE(fa.start()) << fa.fatal_error();
  FrameSamples<double> f;
  ASSERT_TRUE(fa.next(f));
  EXPECT_EQ(f.flags, 0u);
  EXPECT_EQ(f.present, kSensorMask);
  EXPECT_FALSE(fa.next(f));
}

TEST(FrameAssembler, FatalCases) {
  struct Case {
    const char* name;
    std::string text;
    const char* must_contain;
  } cases[] = {
      {"empty", "", "no header"},
      {"only comments", "# x\n# y\n", "no header"},
      {"wrong header", "time,chan,val\n0,gx,1\n", "line 1: expected header"},
      {"binary", std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10), "binary data"},
      {"zeros", std::string(std::size_t{64} * 1024, '\0'), "line 1: expected header 't_s,channel,value', got binary data"},
      {"overlong text", std::string(8000, 'Z') + "\n", "got an overlong line"},
      {"header only", "t_s,channel,value\n", "no valid sample rows"},
      {"lacks mz", "t_s,channel,value\n0,gx,0\n0.1,gy,0\n0.2,gz,1\n0.3,mx,1\n0.4,my,1\n0.5,gx,0\n", "lacks channel mz"},
  };
  for (auto& c : cases) {
    Mem m(c.text);
    mwd::sim::FrameAssembler fa(m.f);
    EXPECT_FALSE(fa.start()) << c.name;
    EXPECT_NE(fa.fatal_error().find(c.must_contain), std::string::npos) << c.name << ": " << fa.fatal_error();
  }
}

TEST(FrameAssembler, BadRowsFlagTheirFrameOnly) {
  struct Case {
    const char* name;
    std::string bad_line;
    std::uint32_t flag;
  } const cases[] = {
      {"non-numeric value", "0.0085,gy,abc\n", kFlagBadInput},
      {"nan value", "0.0085,gy,nan\n", kFlagBadInput},
      {"inf value", "0.0085,gy,-inf\n", kFlagBadInput},
      {"nan time", "nan,gy,0.4\n", kFlagBadInput},
      {"overflow", "0.0085,gy,1e999\n", kFlagBadInput},
      {"unknown channel", "0.0085,gw,0.4\n", kFlagBadInput},
      {"too few fields", "0.0085,gy\n", kFlagBadInput},
      {"absurd magnitude", "0.0085,gy,1e30\n", kFlagBadInput},
      {"control bytes", std::string("0.0085,gy,0.4\x01\n"), kFlagBadInput},
      {"overlong line", std::string(10000, '9') + "\n", kFlagBadInput},
      // Found by fuzz_replay: t_s beyond int64 nanoseconds overflowed llround and then the
      // differences of instants in the dynamic correction (signed overflow).
      {"time beyond int64 ns", "1e300,gy,0.4\n", kFlagBadInput},
      {"time beyond +-4e9 s", "-4.1e9,gy,0.4\n", kFlagBadInput},
      {"time backwards", "0.0001,gy,0.4\n", kFlagTimeOrder},
  };
  for (const auto& c : cases) {
    // Frame 1 (t = 0.008..) gets the bad row; frames 0 and 2 must stay clean.
    Mem m("t_s,channel,value\n" + frame_rows(0.0) + "0.008,gx,0.4\n" + c.bad_line +
          frame_rows(0.009, "gz mx my mz vsup temp") + frame_rows(0.02));
    mwd::sim::FrameAssembler fa(m.f);
    ASSERT_TRUE(fa.start()) << c.name << fa.fatal_error();
    FrameSamples<double> f;
    std::vector<std::uint32_t> flags;
    while (fa.next(f)) flags.push_back(f.flags);
    ASSERT_EQ(flags.size(), 3u) << c.name;
    EXPECT_EQ(flags[0], 0u) << c.name;
    EXPECT_TRUE(flags[1] & c.flag) << c.name;
    EXPECT_EQ(flags[2], 0u) << c.name;
    EXPECT_GE(fa.bad_rows(), 1u) << c.name;
    ASSERT_FALSE(fa.issues().empty()) << c.name;
    EXPECT_EQ(fa.issues().front().line, 11u) << c.name;
  }
}

TEST(FrameAssembler, MissingChannelAndTruncatedLastLine) {
  std::string two = frame_rows(0.0) + frame_rows(0.008);
  // Drop "my" from the second frame and cut the last line mid-number.
  const std::string my_row = "0.012000,my,10000\n";
  two.erase(two.find(my_row), my_row.size());
  two += "0.016,gx,0.4";  // truncated third frame: gx only, no newline: valid row, frame MISSING
  Mem m("t_s,channel,value\n" + two);
  mwd::sim::FrameAssembler fa(m.f);
  ASSERT_TRUE(fa.start());
  FrameSamples<double> f;
  std::vector<FrameSamples<double>> frames;
  while (fa.next(f)) frames.push_back(f);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].flags, 0u);
  EXPECT_TRUE(frames[1].flags & kFlagMissing);
  EXPECT_FALSE(frames[1].has(Channel::my));
  EXPECT_TRUE(frames[2].flags & kFlagMissing);

  Mem t("t_s,channel,value\n" + frame_rows(0.0) + "0.008,gx,0.4\n0.009,g");
  mwd::sim::FrameAssembler fb(t.f);
  ASSERT_TRUE(fb.start());
  frames.clear();
  while (fb.next(f)) frames.push_back(f);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(frames[1].flags & kFlagBadInput);
  EXPECT_NE(fb.issues().front().what.find("truncated"), std::string::npos) << fb.issues().front().what;
}

TEST(FrameAssembler, FlagNamesAreStable) {
  EXPECT_EQ(mwd::sim::flag_names(0), "");
  EXPECT_EQ(mwd::sim::flag_names(kFlagGTotal | kFlagMissing), "G_TOTAL|MISSING");
}

// /dev/zero has no newline: the header check looks at the first 4096 bytes, not at the whole line.
TEST(FrameAssembler, EndlessBinaryInputIsRefusedAtOnce) {
  std::FILE* z = std::fopen("/dev/zero", "rb");
  ASSERT_NE(z, nullptr);
  mwd::sim::FrameAssembler fa(z);
  EXPECT_FALSE(fa.start());
  EXPECT_NE(fa.fatal_error().find("line 1: expected header 't_s,channel,value', got binary data"), std::string::npos)
      << fa.fatal_error();
  EXPECT_LE(std::ftell(z), 8192L);  // refused within the first few kB
  static_cast<void>(std::fclose(z));  // read only
}

namespace {

/// A log of `n` frames of 8 rows each, 1 ms apart (frame k at k·8 ms).
std::string log_of(int n) {
  std::string s = "t_s,channel,value\n";
  for (int k = 0; k < n; ++k) s += frame_rows(0.008 * k);
  return s;
}

/// Every line of `text`; `edit` may change line i (0: the header).
template <class F>
std::string edited(const std::string& text, F edit) {
  std::string out;
  std::size_t i = 0, p = 0;
  while (p < text.size()) {
    const std::size_t e = text.find('\n', p);
    std::string line = text.substr(p, e - p);
    edit(i++, line);
    out += line + "\n";
    p = e + 1;
  }
  return out;
}

std::vector<FrameSamples<double>> frames_of(const std::string& text, std::size_t* bad = nullptr) {
  Mem m(text);
  mwd::sim::FrameAssembler fa(m.f);
  std::vector<FrameSamples<double>> v;
  if (!fa.start()) return v;
  FrameSamples<double> f;
  while (fa.next(f)) {
    v.push_back(f);
    fa.issues().clear();
  }
  if (bad) *bad = fa.bad_rows();
  return v;
}

/// t_s of line i (a sample row) moved by dt seconds.
std::string shift_t(const std::string& line, double dt) {
  const std::size_t c = line.find(',');
  char buf[48];
  static_cast<void>(std::snprintf(buf, sizeof buf, "%.6f", std::strtod(line.c_str(), nullptr) + dt));  // fits
  return buf + line.substr(c);
}

}  // namespace

// A bad line right after a complete frame flags the next real frame: no frame of its own, every
// seq and instant as in the clean log.
TEST(FrameAssembler, BadLineAfterCompleteFrameAddsNoFrame) {
  const std::string clean = log_of(10);
  for (const char* bad : {"0.0405,gw,1", "zz", "0.0405,gy,nan"}) {
    // Line 8·4 is frame 3's last row: the bad line follows it.
    const std::string text = edited(clean, [&](std::size_t i, std::string& l) { if (i == 32) l += std::string("\n") + bad; });
    std::size_t nbad = 0;
    const auto a = frames_of(clean), b = frames_of(text, &nbad);
    ASSERT_EQ(b.size(), a.size()) << bad;
    EXPECT_EQ(nbad, 1u) << bad;
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(b[k].seq, a[k].seq) << bad << " frame " << k;
      EXPECT_EQ(b[k].t(Channel::gx), a[k].t(Channel::gx)) << bad << " frame " << k;
      EXPECT_EQ(b[k].present, a[k].present) << bad << " frame " << k;
      EXPECT_EQ(b[k].flags, k == 4 ? kFlagBadInput : 0u) << bad << " frame " << k;
    }
  }
}

// A lone timestamp far off (ahead or behind) costs its own frame only: dropped, TIME_ORDER, the
// time base kept for the rows after it. Whatever channel of the frame it is.
TEST(FrameAssembler, LoneTimestampOutlierCostsOnlyItsFrame) {
  const std::string clean = log_of(50);
  for (const double dt : {1000.0, -1000.0, 0.5, -0.5}) {
    for (const std::size_t row : {0u, 3u, 7u}) {  // gx (opens the frame), mx, temp (closes it)
      const std::size_t line = 1 + 8 * 20 + row;   // frame 20
      const std::string text = edited(clean, [&](std::size_t i, std::string& l) { if (i == line) l = shift_t(l, dt); });
      std::size_t nbad = 0;
      const auto f = frames_of(text, &nbad);
      ASSERT_EQ(f.size(), 50u) << dt << " row " << row;
      EXPECT_EQ(nbad, 1u) << dt << " row " << row;
      for (std::size_t k = 0; k < f.size(); ++k) {
        EXPECT_EQ(f[k].seq, k);
        if (k == 20) {
          EXPECT_EQ(f[k].flags, kFlagTimeOrder | kFlagMissing) << dt << " row " << row;
          const auto all = static_cast<std::uint8_t>(kSensorMask | bit(Channel::vsup) | bit(Channel::temp));
          EXPECT_EQ(f[k].present, all & ~bit(static_cast<Channel>(row))) << dt << " row " << row << " not dropped";
        } else {
          EXPECT_EQ(f[k].flags, 0u) << dt << " row " << row << " frame " << k;
        }
      }
    }
  }
}

// A step the rows after it follow is a real one: forward, accepted unflagged; back, its frame
// TIME_ORDER and the new time base for the rest (no frame after it flagged).
TEST(FrameAssembler, PersistentTimeStepIsAccepted) {
  const std::string clean = log_of(50);
  for (const double dt : {1000.0, -1000.0}) {
    const std::string text = edited(clean, [&](std::size_t i, std::string& l) { if (i >= 1 + 8 * 20 + 3) l = shift_t(l, dt); });
    std::size_t nbad = 0;
    const auto f = frames_of(text, &nbad);
    ASSERT_EQ(f.size(), 50u) << dt;
    EXPECT_EQ(nbad, dt < 0 ? 1u : 0u) << dt;
    for (std::size_t k = 0; k < f.size(); ++k) {
      EXPECT_EQ(f[k].present, kSensorMask | bit(Channel::vsup) | bit(Channel::temp)) << dt << " frame " << k;
      EXPECT_EQ(f[k].flags, k == 20 && dt < 0 ? kFlagTimeOrder : 0u) << dt << " frame " << k;
    }
    EXPECT_EQ(f[49].t(Channel::temp), std::llround((0.008 * 49 + 0.007 + dt) * 1e9)) << dt;
  }
}

// A frame that never closes (every row after it bad) and a run of bad rows read ahead: counted,
// not kept; the issues waiting for the caller stay within kMaxIssues; the frames around are clean.
TEST(FrameAssembler, EndlessBadRowsAreCountedNotKept) {
  constexpr std::size_t kBad = 200000;
  std::string bad;
  for (std::size_t i = 0; i < kBad; ++i) bad += "0.01,zz,1\n";
  // After a complete first frame (read ahead by start()), and in the middle of frame 3.
  for (const std::size_t at : {8u, 8u * 3 + 4}) {
    const std::string text = edited(log_of(6), [&](std::size_t i, std::string& l) { if (i == at) l += "\n" + bad.substr(0, bad.size() - 1); });
    Mem m(text);
    mwd::sim::FrameAssembler fa(m.f);
    ASSERT_TRUE(fa.start()) << fa.fatal_error();
    FrameSamples<double> f;
    std::vector<std::uint32_t> flags;
    std::size_t most_issues = 0;
    while (fa.next(f)) {
      flags.push_back(f.flags);
      most_issues = std::max(most_issues, fa.issues().size());
      fa.issues().clear();
    }
    EXPECT_EQ(fa.bad_rows(), kBad) << at;
    EXPECT_LE(most_issues, mwd::sim::FrameAssembler::kMaxIssues) << at;
    ASSERT_EQ(flags.size(), 6u) << at;
    const std::size_t hit = at == 8 ? 1 : 3;
    for (std::size_t k = 0; k < flags.size(); ++k)
      EXPECT_EQ(flags[k], k == hit ? kFlagBadInput : 0u) << at << " frame " << k;
  }
  // A frame of bad rows alone to the end: one flagged frame, the count exact.
  Mem m(log_of(2) + bad);
  mwd::sim::FrameAssembler fa(m.f);
  ASSERT_TRUE(fa.start());
  FrameSamples<double> f;
  std::size_t n = 0;
  while (fa.next(f)) {
    EXPECT_LE(fa.issues().size(), mwd::sim::FrameAssembler::kMaxIssues);
    fa.issues().clear();
    ++n;
  }
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(fa.bad_rows(), kBad);
}
