// The float sin/cos/atan2 of algo/float_math.hpp against double: accuracy in ulp and radians on
// dense grids, the quadrants and the special values.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>
#include <limits>

#include <gtest/gtest.h>

#include "mwd/algo/float_math.hpp"

namespace fm = mwd::algo::fmath;

namespace {
/// Distance in units in the last place of the float nearest to `want`.
double ulp_error(float got, double want) {
  const float w = static_cast<float>(want);
  const double ulp = static_cast<double>(std::nextafter(std::fabs(w), std::numeric_limits<float>::infinity()) - std::fabs(w));
  return std::fabs(static_cast<double>(got) - want) / ulp;
}
}  // namespace

TEST(FloatMath, SinCosWithinTwoUlpOrTinyAbsoluteError) {
  double worst_s = 0, worst_c = 0, worst_abs = 0;
  for (int i = -2000000; i <= 2000000; ++i) {
    const float x = static_cast<float>(i) * 5e-5f;  // −100 .. 100 rad
    const double xd = static_cast<double>(x);
    const double s = std::sin(xd), c = std::cos(xd);
    const float fs = fm::sin(x), fc = fm::cos(x);
    worst_abs = std::max({worst_abs, std::fabs(static_cast<double>(fs) - s), std::fabs(static_cast<double>(fc) - c)});
    // Near a zero of sin/cos the relative measure is meaningless: judge those absolutely.
    if (std::fabs(s) > 1e-3) worst_s = std::max(worst_s, ulp_error(fs, s));
    if (std::fabs(c) > 1e-3) worst_c = std::max(worst_c, ulp_error(fc, c));
  }
  std::printf("float sin max %.2f ulp, cos max %.2f ulp, max absolute error %.2e over |x| <= 100\n", worst_s, worst_c,
              worst_abs);
  EXPECT_LE(worst_s, 2.0);
  EXPECT_LE(worst_c, 2.0);
  EXPECT_LE(worst_abs, 1.2e-7);
}

TEST(FloatMath, SinCosLargeAndSpecialArguments) {
  for (float x : {1e4f, -1e4f, 9999.5f, 3.1415927f, -1.5707964f, 0.0f, -0.0f, 1e-30f}) {
    EXPECT_NEAR(fm::sin(x), std::sin(static_cast<double>(x)), 2e-7) << x;
    EXPECT_NEAR(fm::cos(x), std::cos(static_cast<double>(x)), 2e-7) << x;
  }
  EXPECT_NEAR(fm::sin(1e6f), std::sin(1e6), 1e-6);  // beyond the reduction: std:: fallback
  EXPECT_TRUE(std::isnan(fm::sin(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(fm::cos(std::numeric_limits<float>::infinity())));
}

TEST(FloatMath, Atan2AllQuadrantsWithin3e7Rad) {
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double a = -3.14159 + 6.28318 * i / 200000.0;
    for (double r : {1e-20, 1e-3, 1.0, 5e4}) {
      const float y = static_cast<float>(r * std::sin(a)), x = static_cast<float>(r * std::cos(a));
      const double want = std::atan2(static_cast<double>(y), static_cast<double>(x));
      worst = std::max(worst, std::fabs(static_cast<double>(fm::atan2(y, x)) - want));
    }
  }
  std::printf("float atan2 max error %.2e rad\n", worst);
  EXPECT_LE(worst, 3e-7);  // 1.3 ulp of a result near π (float ulp there: 2.4e-7)
  // Axes, signed zeros, infinities, NaN: as libm.
  const float inf = std::numeric_limits<float>::infinity();
  for (float y : {0.0f, -0.0f, 1.0f, -1.0f, inf, -inf})
    for (float x : {0.0f, -0.0f, 1.0f, -1.0f, inf, -inf})
      EXPECT_NEAR(fm::atan2(y, x), std::atan2(y, x), 2e-7) << y << "," << x;
  EXPECT_TRUE(std::isnan(fm::atan2(std::numeric_limits<float>::quiet_NaN(), 1.0f)));
}

// sincos_ (algo/scalar.hpp) must give exactly the bits of sin_ and cos_ for every scalar: the
// pipeline uses it in the hot loops, and the MCU images are compared bit for bit with the host.
#include "mwd/algo/fixed.hpp"
#include "mwd/algo/scalar.hpp"

namespace {
/// The bits of a value (NaN payloads and signed zeros included).
std::uint32_t bits(float v) {
  std::uint32_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
std::int64_t bits(mwd::algo::Q32 v) { return v.raw(); }

template <class T>
int sincos_mismatches(double from, double to, int n) {
  int bad = 0;
  for (int i = 0; i <= n; ++i) {
    const T x = static_cast<T>(from + (to - from) * i / n);
    T s{}, c{};
    mwd::algo::sincos_(x, s, c);
    const T s1 = mwd::algo::sin_(x), c1 = mwd::algo::cos_(x);
    if (bits(s) != bits(s1) || bits(c) != bits(c1)) ++bad;
  }
  return bad;
}
}  // namespace

TEST(SinCos, SameBitsAsSinAndCosForEveryScalar) {
  // Every quadrant, the reduction boundaries, small and large angles.
  for (const auto& [from, to] : {std::pair{-7.0, 7.0}, std::pair{-1e-6, 1e-6}, std::pair{-9000.0, 9000.0}}) {
    EXPECT_EQ(sincos_mismatches<float>(from, to, 20011), 0) << from;
    EXPECT_EQ(sincos_mismatches<double>(from, to, 20011), 0) << from;
    EXPECT_EQ(sincos_mismatches<mwd::algo::Q32>(from, to, 4001), 0) << from;
  }
  // Outside float_math's reduction range, NaN and infinity: the library fallback, still the same.
  for (float x : {2e4f, -3e7f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    float s = 0, c = 0;
    mwd::algo::sincos_(x, s, c);
    const float s1 = mwd::algo::sin_(x), c1 = mwd::algo::cos_(x);
    EXPECT_EQ(bits(s), bits(s1)) << x;
    EXPECT_EQ(bits(c), bits(c1)) << x;
  }
  // The fused float path is taken (not the generic two-call template): it must agree with
  // fmath::sin/cos, which it does by construction; check one value against double as well.
  float s = 0, c = 0;
  mwd::algo::sincos_(1.0f, s, c);
  EXPECT_NEAR(s, std::sin(1.0), 1e-7);
  EXPECT_NEAR(c, std::cos(1.0), 1e-7);
}
