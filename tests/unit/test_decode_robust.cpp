// The surface decoder against hostile input and for speed without changing a byte: the number
// formatting equals printf's "%.10g" and the jsonl / csv lines equal a printf-built reference; the
// bus clock (TimeJudge) flags a lone timestamp jump and accepts a real gap; CAN error frames are
// their own kind of line; the line reader drops a byte order mark and stops on its flag.
#include <unistd.h>

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "mwd/fw/can/messages.hpp"
#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/reader.hpp"

namespace can = mwd::fw::can;
using namespace mwd::surface;

namespace {

std::string printf_g10(double v) {
  char b[64];
  const int n = std::snprintf(b, sizeof b, "%.10g", v);
  return std::string(b, n > 0 ? static_cast<std::size_t>(n) : 0);
}

std::string ours(double v) {
  char b[64];
  return std::string(b, format_value(v, b, sizeof b));
}

// ---- the printf-built reference of the jsonl and csv lines (the formatting before to_chars) ----

std::string ref_t(std::int64_t t_us) {
  char b[40];
  const bool neg = t_us < 0;
  const auto a =
      neg ? static_cast<unsigned long long>(-(t_us + 1)) + 1u : static_cast<unsigned long long>(t_us);
  static_cast<void>(std::snprintf(b, sizeof b, "%s%llu.%06llu", neg ? "-" : "", a / 1000000u, a % 1000000u));
  return b;
}

std::string ref_id(const can::Frame& f) {
  char b[16];
  static_cast<void>(std::snprintf(b, sizeof b, f.extended ? "%08X" : "%03X", static_cast<unsigned>(f.id)));
  return b;
}

std::string ref_jsonl(const CandumpRecord& r, const Decoded& d) {
  std::string out = "{\"t_s\":" + ref_t(r.t_us) + ",\"iface\":\"" + r.iface + "\",\"id\":\"" +
                    ref_id(r.frame) + "\",\"node\":";
  out += d.msg ? std::to_string(d.node) + ",\"message\":\"" + d.msg->name + "\"" : "null,\"message\":null";
  out += ",\"signals\":{";
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    bool first = true;
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i) {
      if (!can::signal_active(d.msg->sig[i], mux)) continue;
      if (!first) out += ',';
      first = false;
      out += std::string("\"") + d.msg->sig[i].name + "\":" + printf_g10(can::unpack(*d.msg, i, r.frame));
    }
  }
  return out + "},\"status\":\"" + to_string(d.status) + "\"}\n";
}

std::string ref_csv(const CandumpRecord& r, const Decoded& d) {
  const std::string prefix = ref_t(r.t_us) + "," + r.iface + "," + ref_id(r.frame) + "," +
                             (d.msg ? std::to_string(d.node) + "," + d.msg->name : std::string(",")) + "," +
                             to_string(d.status) + ",";
  std::string out;
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i)
      if (can::signal_active(d.msg->sig[i], mux))
        out += prefix + d.msg->sig[i].name + "," + printf_g10(can::unpack(*d.msg, i, r.frame)) + "\n";
  }
  return out.empty() ? prefix + ",\n" : out;
}

CandumpRecord rec(const can::Frame& f, std::int64_t t_us) {
  CandumpRecord r;
  r.frame = f;
  r.t_us = t_us;
  static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "can0"));  // fits
  return r;
}

}  // namespace

TEST(DecodeFormat, FormatValueEqualsPrintfG10ByteForByte) {
  std::vector<double> v = {0.0,          -0.0,          0.125,        -0.125,       0.5,
                           1.5,          2.5,           -2.5,
                           1234567890.5,  // ties at the 10th digit: printf's rounding
                           1234567891.5, 0.12345678905, 9999999999.0, 9999999999.5, 99999999995.0,
                           1e10,         -1e10,         1e-4,         1e-5,         0.000099999999995,
                           1e15,         1e16,          1e22,         1e300,        -1.7976931348623157e308,
                           DBL_MIN,      5e-324,        0.1,          0.2,          0.30000000000000004,
                           std::nan(""), -std::nan(""), HUGE_VAL,     -HUGE_VAL};
  std::mt19937_64 rng(20261225);
  std::uniform_int_distribution<long> raw(-4000000, 4000000);
  // Every signal's factor and offset over raw values: what the decoder prints.
  for (const can::MessageDef& m : can::kMessages)
    for (std::uint8_t i = 0; i < m.nsig; ++i)
      for (int k = 0; k < 2000; ++k)
        v.push_back(static_cast<double>(raw(rng)) * m.sig[i].factor + m.sig[i].offset);
  for (int k = 0; k < 300000; ++k) {  // any bit pattern: every exponent, subnormals, NaN payloads
    const std::uint64_t bits = rng();
    double x = 0;
    std::memcpy(&x, &bits, sizeof x);
    v.push_back(x);
  }
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 100000; ++k) v.push_back(u(rng) * std::pow(10.0, static_cast<double>(k % 40 - 20)));
  std::size_t bad = 0;
  for (const double x : v) {
    if (ours(x) == printf_g10(x)) continue;
    if (++bad <= 10) ADD_FAILURE() << "%.10g of " << printf_g10(x) << " gives " << ours(x);
  }
  EXPECT_EQ(bad, 0u) << v.size() << " values";
  // A short buffer: cut and terminated, never overrun.
  char small[6];
  EXPECT_EQ(format_value(-123.456789, small, sizeof small), 5u);
  EXPECT_STREQ(small, "-123.");
}

TEST(DecodeFormat, SignalsFromTheirRawBitsEqualPrintfG10) {
  // Every signal of the protocol over its whole raw range: the ends, the sign boundary, small
  // values (leading fraction zeros), and random bit patterns of its length.
  std::mt19937_64 rng(20261226);
  std::size_t bad = 0, n = 0, direct = 0;
  for (const can::MessageDef& m : can::kMessages) {
    for (std::uint8_t i = 0; i < m.nsig; ++i) {
      const can::SignalDef& s = m.sig[i];
      const std::uint64_t mask = s.len >= 64 ? ~0ull : (1ull << s.len) - 1u;
      std::vector<std::uint64_t> raws = {0, 1, 2, 5, 9, 10, 11, 99, 100, 101, 1000, 10000, 12345, mask,
                                         mask - 1, mask >> 1, (mask >> 1) + 1};
      for (int k = 0; k < 3000; ++k) raws.push_back(rng() & mask);
      direct += s.offset == 0.0 && (s.factor == 1.0 || s.factor == 0.1 || s.factor == 0.01 ||
                                    s.factor == 0.001 || s.factor == 0.0001);
      for (const std::uint64_t r : raws) {
        char b[48];
        format_signal(s, r & mask, b, sizeof b);
        ++n;
        if (std::string(b) == printf_g10(can::from_raw(s, r & mask))) continue;
        if (++bad <= 10) ADD_FAILURE() << s.name << " raw " << (r & mask) << ": " << b;
      }
    }
  }
  EXPECT_EQ(bad, 0u) << n << " values";
  EXPECT_GT(direct, 50u);  // the integer path is the one taken for most of the table
}

TEST(DecodeFormat, JsonlAndCsvLinesEqualTheirPrintfReference) {
  // Random payloads of every message (mostly CRC failures: their signals are printed all the
  // same), unknown ids, 11-bit ids, negative and odd timestamps.
  std::mt19937_64 rng(7);
  Decoder dec;
  std::size_t lines = 0;
  for (int k = 0; k < 20000; ++k) {
    can::Frame f;
    const can::MessageDef& m = can::kMessages[static_cast<std::size_t>(k) % can::kNumMsgs];
    f.extended = k % 97 != 0;
    f.id = f.extended ? can::make_id(m.msg, static_cast<std::uint8_t>(k % 16))
                      : static_cast<std::uint32_t>(k % 0x800);
    if (k % 89 == 0) {  // unknown
      f.extended = true;
      f.id = 0x1FFFFFF0u;
    }
    f.dlc = k % 53 == 0 ? 3 : m.dlc;
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    std::int64_t t = 1700000000000000LL + std::int64_t{k} * 977;
    if (k % 31 == 0) t = -static_cast<std::int64_t>(rng() % 100000000);  // before the epoch
    const CandumpRecord r = rec(f, t);
    const Decoded d = dec.decode(r);
    std::string j, c;
    append_jsonl(j, r, d);
    append_csv(c, r, d);
    ASSERT_EQ(j, ref_jsonl(r, d)) << k;
    ASSERT_EQ(c, ref_csv(r, d)) << k;
    ++lines;
  }
  EXPECT_EQ(lines, 20000u);
}

TEST(TimeJudge, ALoneJumpIsFlaggedAndNotAdopted) {
  TimeJudge clock;
  std::vector<std::pair<std::int64_t, bool>> out;
  auto emit = [&](const CandumpRecord& r, bool jump) { out.emplace_back(r.t_us, jump); };
  const std::int64_t t0 = 1700000000000000LL;
  for (int k = 0; k < 10; ++k) {
    CandumpRecord r;
    r.t_us = t0 + std::int64_t{k} * 1000 + (k == 4 ? 100000000LL * 1000000LL : 0);
    clock.feed(r, emit);
  }
  clock.finish(emit);
  ASSERT_EQ(out.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(out[static_cast<std::size_t>(k)].second, k == 4) << k;  // only the outlier
    EXPECT_EQ(out[static_cast<std::size_t>(k)].first % 1000000000LL,
              (t0 + std::int64_t{k} * 1000) % 1000000000LL)
        << k;
  }
}

TEST(TimeJudge, ARealGapIsAcceptedAndAHeldFrameIsReleasedAtTheEnd) {
  TimeJudge clock;
  std::vector<std::pair<std::int64_t, bool>> out;
  auto emit = [&](const CandumpRecord& r, bool jump) { out.emplace_back(r.t_us, jump); };
  CandumpRecord r;
  for (int k = 0; k < 20; ++k) {  // a gap of 1e6 s after the 10th frame: the later ones agree
    r.t_us = 1700000000000000LL + std::int64_t{k} * 1000 + (k >= 10 ? 1000000LL * 1000000LL : 0);
    clock.feed(r, emit);
  }
  EXPECT_EQ(out.size(), 20u);
  r.t_us += 3600LL * 1000000LL;  // the last frame an hour later: held, nothing after it
  clock.feed(r, emit);
  EXPECT_TRUE(clock.holding());
  clock.finish(emit);
  ASSERT_EQ(out.size(), 21u);
  for (const auto& [t, jump] : out) EXPECT_FALSE(jump) << t;
}

TEST(SurfaceDecoder, ATimeJumpFrameLeavesItsStreamAsItWas) {
  // FastToolface frames 1 ms apart, the 5th 1e8 s ahead: it alone is flagged; its counter is
  // taken, so the next frame is ok (no gap), and no later frame is stale.
  Decoder dec;
  TimeJudge clock;
  std::vector<Status> st;
  auto emit = [&](const CandumpRecord& r, bool jump) { st.push_back(dec.decode(r, jump).status); };
  for (int k = 0; k < 240; ++k) {
    const std::vector<double> phys(can::def(can::Msg::kFastToolface).nsig, 0.0);
    const can::Frame f =
        can::pack(can::Msg::kFastToolface, 0, static_cast<std::uint8_t>(k & 15), phys.data(), phys.size());
    const std::int64_t t =
        1700000000000000LL + std::int64_t{k} * 1000 + (k == 4 ? 100000000LL * 1000000LL : 0);
    clock.feed(rec(f, t), emit);
  }
  clock.finish(emit);
  ASSERT_EQ(st.size(), 240u);
  for (std::size_t k = 0; k < st.size(); ++k)
    EXPECT_EQ(st[k], k == 4 ? Status::kTimeJump : Status::kOk) << k << " " << to_string(st[k]);
  EXPECT_EQ(dec.stats().lost, 0u);
}

TEST(SurfaceCandump, ErrorFramesAreTheirOwnKindOfLine) {
  CandumpRecord r;
  const char* why = nullptr;
  // candump -L prints an error frame's id with CAN_ERR_FLAG (0x20000000) as 8 hex digits.
  EXPECT_EQ(parse_candump_line("(1.000000) vcan0 20000080#0000000000000000", r, why), LineKind::kErrorFrame);
  EXPECT_TRUE(r.error);
  EXPECT_EQ(r.frame.id, 0x80u);
  EXPECT_EQ(parse_candump_line("(1.000000) can0 20000004#0004000000000000", r, why), LineKind::kErrorFrame);
  EXPECT_EQ(r.frame.data[1], 0x04u);
  // Bits above 29 set are no id at all; an ordinary 29-bit id is a frame.
  EXPECT_EQ(parse_candump_line("(1.000000) can0 40000000#00", r, why), LineKind::kMalformed);
  EXPECT_EQ(parse_candump_line("(1.000000) can0 1FFFFFFF#00", r, why), LineKind::kFrame);
  EXPECT_FALSE(r.error);
}

TEST(SurfaceLineReader, AByteOrderMarkIsDroppedFromTheFirstLineOnly) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  const std::string text = "\xEF\xBB\xBF(1.000000) can0 123#00\n\xEF\xBB\xBF(2.000000) can0 123#00\n";
  ASSERT_EQ(std::fwrite(text.data(), 1, text.size(), f), text.size());
  std::rewind(f);
  LineReader reader(f, 16);
  std::string_view line;
  bool too_long = false;
  ASSERT_TRUE(reader.next(line, too_long));
  EXPECT_EQ(line, "(1.000000) can0 123#00");
  ASSERT_TRUE(reader.next(line, too_long));
  EXPECT_EQ(line, "\xEF\xBB\xBF(2.000000) can0 123#00");  // not at the start: a malformed line
  EXPECT_FALSE(reader.next(line, too_long));
  EXPECT_EQ(std::fclose(f), 0);
}

TEST(SurfaceLineReader, TheStopFlagEndsAnEndlessLineWithoutReadingMore) {
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  const std::string text = "(1.000000) can0 123#00\n" + std::string(3 * LineReader::kMaxLine, 'a');
  ASSERT_EQ(::write(p[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  volatile std::sig_atomic_t stop = 0;
  LineReader reader(p[0], &stop, 1024);
  std::string_view line;
  bool too_long = false;
  ASSERT_TRUE(reader.next(line, too_long));
  EXPECT_EQ(line, "(1.000000) can0 123#00");
  ASSERT_TRUE(reader.next(line, too_long));  // the endless line: reported once, cut
  EXPECT_TRUE(too_long);
  EXPECT_EQ(line.size(), LineReader::kMaxLine);
  stop = 1;  // the write end stays open: without the flag the reader would wait for more
  EXPECT_FALSE(reader.next(line, too_long));
  EXPECT_TRUE(reader.stopped());
  EXPECT_FALSE(reader.error());
  ::close(p[0]);
  ::close(p[1]);
}
