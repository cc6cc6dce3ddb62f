// fw::Line (firmware/include/mwd/fw/text.hpp): the stdio-free formatting that writes the MCU
// images' frames CSV and the host comparator's, so both print identical text from identical
// values. And the raw-frame log rows (raw_log.hpp) that mwd-probe-host parses back.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/raw_log.hpp"
#include "mwd/fw/text.hpp"

using mwd::fw::Line;

namespace {

std::string fixed(double v, int decimals) {
  Line<64> l;
  l.fixed(v, decimals);
  return l.c_str();
}

}  // namespace

TEST(FwText, IntegersAtTheirLimits) {
  Line<128> l;
  l.u64(0).ch(' ').u64(std::numeric_limits<std::uint64_t>::max());
  EXPECT_STREQ(l.c_str(), "0 18446744073709551615");
  l.clear();
  l.i64(std::numeric_limits<std::int64_t>::min()).ch(' ').i64(-1).ch(' ').i64(0).ch(' ').i64(
      std::numeric_limits<std::int64_t>::max());
  EXPECT_STREQ(l.c_str(), "-9223372036854775808 -1 0 9223372036854775807");
  l.clear();
  l.hex(0x18D00030u, 8).ch(' ').hex(0xABCu, 3).ch(' ').hex(0x5u, 2).ch(' ').hex(0x1234u, 2);
  EXPECT_STREQ(l.c_str(), "18D00030 ABC 05 34");  // zero-padded, upper case, low digits kept
}

TEST(FwText, FixedRoundsHalfAwayFromZero) {
  EXPECT_EQ(fixed(1.5, 0), "2");
  EXPECT_EQ(fixed(-1.5, 0), "-2");
  EXPECT_EQ(fixed(2.25, 1), "2.3");  // 2.25 is exact in binary: half away from zero
  EXPECT_EQ(fixed(-2.25, 1), "-2.3");
  EXPECT_EQ(fixed(0.000049, 4), "0.0000");
  EXPECT_EQ(fixed(-0.00004, 4), "0.0000");  // no "-0.0000": a negative that rounds to zero is zero
  EXPECT_EQ(fixed(-0.00006, 4), "-0.0001");
  EXPECT_EQ(fixed(359.788739, 6), "359.788739");
  EXPECT_EQ(fixed(0.05, 9), "0.050000000");  // leading zeros of the fraction kept
  EXPECT_EQ(fixed(50117.177, 3), "50117.177");
  EXPECT_EQ(fixed(-12.0, 2), "-12.00");
}

TEST(FwText, FixedNonFiniteAndOverflow) {
  EXPECT_EQ(fixed(std::nan(""), 3), "nan");
  EXPECT_EQ(fixed(std::numeric_limits<double>::infinity(), 3), "inf");
  EXPECT_EQ(fixed(-std::numeric_limits<double>::infinity(), 3), "-inf");
  EXPECT_EQ(fixed(1e19, 0), "ovf");
  EXPECT_EQ(fixed(-1e10, 9), "ovf");  // 1e10 * 1e9 is beyond the 64-bit integer part
  EXPECT_EQ(fixed(9.1e9, 9), "9100000000.000000000");
}

TEST(FwText, TruncatesSafelyAndSaysSo) {
  Line<8> l;
  l.str("abcdef");
  EXPECT_FALSE(l.truncated());
  EXPECT_EQ(l.size(), 6u);
  l.str("ghij");
  EXPECT_TRUE(l.truncated());
  EXPECT_STREQ(l.c_str(), "abcdefg");  // N-1 characters and the terminator
  EXPECT_EQ(l.size(), 7u);
  l.fixed(1.25, 2);  // nothing more fits
  EXPECT_STREQ(l.c_str(), "abcdefg");
  l.clear();
  EXPECT_FALSE(l.truncated());
  EXPECT_EQ(l.size(), 0u);
  EXPECT_STREQ(l.c_str(), "");
}

TEST(FwText, FlagNamesInTableOrderJoinedByBars) {
  namespace algo = mwd::algo;
  Line<512> l;
  l.flag_names(0);
  EXPECT_STREQ(l.c_str(), "");
  l.flag_names(algo::kFlagDip | algo::kFlagGTotal);  // table order, not argument order
  EXPECT_STREQ(l.c_str(), "G_TOTAL|DIP");
  l.clear();
  l.flag_names(1u << 30);  // an unnamed bit prints nothing
  EXPECT_STREQ(l.c_str(), "");
  // Every flag's name appears once, in table order, when all bits are set.
  std::uint32_t all = 0;
  std::string expect;
  for (const auto& fn : algo::kFlagNames) {
    all |= fn.bit;
    expect += (expect.empty() ? "" : "|") + std::string(fn.name);
  }
  l.flag_names(all);
  ASSERT_FALSE(l.truncated());
  EXPECT_EQ(l.c_str(), expect);
}

TEST(FwText, RawLogRowMatchesItsHeader) {
  Line<512> h;
  mwd::fw::format_raw_header(h);
  EXPECT_EQ(std::string(h.c_str()).rfind("seq,flags,present,gx_code,gx_t_ns,gx_flags,gy_code", 0), 0u)
      << h.c_str();
  EXPECT_NE(std::string(h.c_str()).find(",temp_code,temp_t_ns,temp_flags\n"), std::string::npos);
  mwd::fw::RawFrame r{};
  r.seq = 4294967295u;
  r.flags = 4;
  r.present = 255;
  for (std::size_t i = 0; i < mwd::algo::kNumChannels; ++i) {
    r.code[i] = static_cast<std::int32_t>(i) - 3;
    r.t_ns[i] = 1000000 * static_cast<std::int64_t>(i);
    r.ch_flags[i] = static_cast<std::uint32_t>(i % 2);
  }
  Line<512> l;
  mwd::fw::format_raw_row(r, l);
  ASSERT_FALSE(l.truncated());
  const std::string row = l.c_str();
  EXPECT_EQ(row.rfind("4294967295,4,255,-3,0,0,-2,1000000,1,-1,2000000,0,", 0), 0u) << row;
  auto commas = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(commas(row), commas(h.c_str()));
  EXPECT_EQ(row.back(), '\n');
}
