// The probe's packing from its own scalar (fw/can/messages.hpp Packer, RawScale): the raw step of
// every signal of the table for float and Q31.32 values is to_raw's of the same value in double.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "mwd/algo/fixed.hpp"
#include "mwd/fw/can/messages.hpp"
#include "mwd/fw/can/telemetry.hpp"

namespace can = mwd::fw::can;
using mwd::algo::fixed::Q32;

namespace {

std::int64_t raw_of_float(const can::RawScale& k, float v) {
  return can::detail::scale_float(v, k);
}

std::int64_t raw_of_q32(const can::RawScale& k, std::int64_t q) {
  const std::uint64_t mag = q < 0 ? 0 - static_cast<std::uint64_t>(q) : static_cast<std::uint64_t>(q);
  return can::detail::scale_exact(q < 0, mag, -32, k);
}

/// to_raw's result as a signed raw step (to_raw masks to the signal's length).
std::int64_t old_raw(const can::SignalDef& s, double v) {
  const std::uint64_t r = can::to_raw(s, v);
  return s.is_signed ? can::sign_extend(r, s.len) : static_cast<std::int64_t>(r);
}
std::int64_t masked(const can::SignalDef& s, std::int64_t r) {
  const std::uint64_t u = static_cast<std::uint64_t>(r) & can::low_mask(s.len);
  return s.is_signed ? can::sign_extend(u, s.len) : static_cast<std::int64_t>(u);
}

template <class F>
void for_each_signal(F&& f) {
  for (const can::MessageDef& m : can::kMessages)
    for (std::size_t i = 2; i < m.nsig; ++i) f(m.sig[i]);
}

}  // namespace

TEST(ProbePacking, FloatsGiveToRawsSteps) {
  std::mt19937_64 rng(20261225);
  std::size_t n = 0;
  for_each_signal([&](const can::SignalDef& s) {
    const can::RawScale k = can::raw_scale(s);
    const double lo = s.min - 0.1 * (s.max - s.min) - 1, hi = s.max + 0.1 * (s.max - s.min) + 1;
    std::uniform_real_distribution<double> u(lo, hi);
    auto check = [&](float v) {
      ASSERT_EQ(masked(s, raw_of_float(k, v)), old_raw(s, static_cast<double>(v))) << s.name << " " << v;
      ++n;
    };
    for (int j = 0; j < 20000; ++j) check(static_cast<float>(u(rng)));
    // Ties of the raw step that a float holds exactly (a quarter of the step and its multiples),
    // the range's ends and the values next to them, signed zeros, non-finite values.
    for (std::int64_t r = k.rmin - 8; r <= k.rmin + 8; ++r)
      for (double q : {0.0, 0.25, 0.5, 0.75}) check(static_cast<float>((static_cast<double>(r) + q) * s.factor + s.offset));
    for (std::int64_t r = k.rmax - 8; r <= k.rmax + 8; ++r)
      for (double q : {0.0, 0.25, 0.5, 0.75}) check(static_cast<float>((static_cast<double>(r) + q) * s.factor + s.offset));
    for (float v : {0.0f, -0.0f, static_cast<float>(s.min), static_cast<float>(s.max), 1e-30f, -1e-30f, 1e30f, -1e30f,
                    std::nextafter(static_cast<float>(s.max), 1e30f), std::nextafter(static_cast<float>(s.min), -1e30f),
                    std::numeric_limits<float>::denorm_min(), -std::numeric_limits<float>::denorm_min(),
                    std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                    std::numeric_limits<float>::quiet_NaN()})
      check(v);
  });
  EXPECT_GT(n, 1000000u);
}

TEST(ProbePacking, Q32ValuesGiveToRawsSteps) {
  std::mt19937_64 rng(7);
  std::size_t n = 0, ties = 0;
  for_each_signal([&](const can::SignalDef& s) {
    const can::RawScale k = can::raw_scale(s);
    const double lo = s.min - 0.1 * (s.max - s.min) - 1, hi = s.max + 0.1 * (s.max - s.min) + 1;
    std::uniform_real_distribution<double> u(lo, hi);
    auto check = [&](std::int64_t q) {
      const double v = static_cast<double>(Q32::from_raw(q));
      ASSERT_EQ(masked(s, raw_of_q32(k, q)), old_raw(s, v)) << s.name << " raw " << q;
      ++n;
    };
    for (int j = 0; j < 20000; ++j) check(Q32(u(rng)).raw());
    // Q31.32 ties: v/factor = r + ½, q = (2r + 1)·2^(31+shift)/num, an integer when the odd part
    // of num divides 2r + 1; those near the range's ends and its middle, and the raw values next
    // to them.
    std::int64_t odd = k.num;
    int twos = 0;  // num = odd·2^twos
    while (odd % 2 == 0) {
      odd /= 2;
      ++twos;
    }
    for (double centre : {static_cast<double>(k.rmin), static_cast<double>(k.rmax), 0.5 * static_cast<double>(k.rmin + k.rmax)}) {
      const auto j0 = static_cast<std::int64_t>(std::floor((centre - static_cast<double>(k.off)) / static_cast<double>(odd) / 2));
      for (std::int64_t j = j0 - 20; j <= j0 + 20; ++j) {
        // q = (2j + 1)·2^(31 + shift − twos), within ±2⁶⁰ here
        const std::int64_t q = (2 * j + 1) * (std::int64_t{1} << (31 + k.shift - twos));
        for (std::int64_t d = -1; d <= 1; ++d) check(q + d);
        ++ties;
      }
    }
    for (std::int64_t q : {std::int64_t{0}, std::int64_t{1}, std::int64_t{-1}, Q32::kMaxRaw, -Q32::kMaxRaw,
                           Q32::kMaxRaw - 1, std::int64_t{1} << 48, -(std::int64_t{1} << 48), (std::int64_t{1} << 49) + 3})
      check(q);
  });
  EXPECT_GT(ties, 100u);
  EXPECT_GT(n, 1000000u);
}

TEST(ProbePacking, RecordDoublesOfFloatsAndQ32GiveToRawsSteps) {
  // The records (SurveyRecord, DynamicsRecord) carry a T as a double: packed from its bits.
  std::mt19937_64 rng(11);
  for_each_signal([&](const can::SignalDef& s) {
    const can::RawScale k = can::raw_scale(s);
    std::uniform_real_distribution<double> u(s.min - 1, s.max + 1);
    for (int j = 0; j < 5000; ++j) {
      const double vf = static_cast<double>(static_cast<float>(u(rng)));
      ASSERT_EQ(masked(s, can::detail::scale_double_bits(vf, k)), old_raw(s, vf)) << s.name << " " << vf;
      const double vq = static_cast<double>(Q32(u(rng)));
      ASSERT_EQ(masked(s, can::detail::scale_double_bits(vq, k)), old_raw(s, vq)) << s.name << " " << vq;
    }
  });
}

TEST(ProbePacking, SecondsFromNsRoundToNearest) {
  // SurveyRecTime's TEnd (0.01 s) and Span (0.1 s) from integer ns: round to nearest, ties away
  // from zero, clamped; to_raw(1e-9·ns) agrees away from the ties (where its double products
  // round either way).
  mwd::fw::SurveyRecord rec;
  rec.number = 3;
  for (std::int64_t t_end : {std::int64_t{0}, std::int64_t{4999999}, std::int64_t{5000000}, std::int64_t{15000000},
                             std::int64_t{1234567890123}, std::int64_t{-7}, std::int64_t{1} << 62}) {
    rec.t_end_ns = t_end;
    rec.t_start_ns = t_end - 25500000000;  // Span 25.5 s, its maximum
    can::Frame time{};
    can::pack_survey_record<float>(0, rec, [](can::Msg) { return std::uint8_t{0}; }, [&](const can::Frame& f) {
      if (f.id == can::make_id(can::Msg::kSurveyRecTime, 0)) time = f;
    });
    const can::MessageDef& d = can::def(can::Msg::kSurveyRecTime);
    const std::uint64_t want = t_end < 0 ? 0
                               : t_end >= std::int64_t{268435455} * 10000000 ? 268435455
                                                                             : static_cast<std::uint64_t>((t_end + 5000000) / 10000000);
    EXPECT_EQ(can::get_bits(time, d.sig[3].start, d.sig[3].len), want) << t_end;
    EXPECT_EQ(can::get_bits(time, d.sig[4].start, d.sig[4].len), 255u) << t_end;
  }
}

TEST(ProbePacking, FastToolfaceFromFloatIsTheFrameResultsFrame) {
  // The typed packers from T and from a FrameResult's doubles give the same frame.
  mwd::fw::FrameResult r;
  mwd::fw::ResultValues<float> v;
  v.tf_deg = 359.995f;  // rounds past the range: clamped to 359.99
  v.inc_deg = 12.345f;
  r.tf_deg = static_cast<double>(v.tf_deg);
  r.inc_deg = static_cast<double>(v.inc_deg);
  r.seq = 0x12345;
  r.flags = mwd::algo::kFlagWarmup;
  const can::Frame a = can::pack_fast_toolface(3, 5, r, v), b = can::pack_fast_toolface(3, 5, r);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(can::get_bits(a, 16, 16), 35999u);
}
