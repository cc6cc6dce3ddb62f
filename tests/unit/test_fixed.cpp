// The Q31.32 fixed-point scalar (S4): arithmetic edge cases (rails, saturation, rounding), the
// portable uint64 paths against the __int128 fast paths, sqrt/atan2/sin/cos/hypot against double on
// dense grids, the static solution over the sphere against double, and the degenerate inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <type_traits>

#include "mwd/algo/calibration.hpp"
#include "mwd/algo/conversion_track.hpp"
#include "mwd/algo/dynamic.hpp"
#include "mwd/algo/fixed.hpp"
#include "mwd/algo/static_solution.hpp"

using namespace mwd::algo;

namespace {

constexpr double kD2R = 0.017453292519943295769;
constexpr double kPiD = 3.14159265358979323846;
constexpr double kR2D = 57.295779513082320876798;
constexpr double kLsb = 1.0 / 4294967296.0;

double d(Q32 q) { return static_cast<double>(q); }

double ang_diff_deg(double a_deg, double b_deg) {
  double x = std::fmod(a_deg - b_deg, 360.0);
  if (x > 180.0) x -= 360.0;
  if (x < -180.0) x += 360.0;
  return std::fabs(x);
}

struct ErrStat {
  double max = 0, sum_sq = 0;
  long n = 0;
  void add(double e) {
    max = std::max(max, std::fabs(e));
    sum_sq += e * e;
    ++n;
  }
  double rms() const { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }
};

// Compile-time construction: k<Q32>() is a constant expression.
constexpr Q32 kHalf = k<Q32>(0.5);
static_assert(kHalf.raw() == (std::int64_t{1} << 31), "0.5 is exact");
static_assert(Q32(1).raw() == (std::int64_t{1} << 32), "1 is exact");
static_assert(Q32(-3).raw() == -(std::int64_t{3} << 32), "-3 is exact");
static_assert(k<Q32>(1e-12).raw() == 0, "below half an LSB rounds to 0");
static_assert(k<Q32>(1.5 * kLsb).raw() == 2, "1.5 LSB rounds away from zero");
static_assert(k<Q32>(-1.5 * kLsb).raw() == -2, "symmetric rounding");
static_assert(Q32(1e300).saturated() && Q32(-1e300).saturated(), "out of range saturates");
// Like double: trivially default-constructible (no zeroing of arrays written before they are
// read), while value-initialisation is zero, also at compile time.
static_assert(std::is_trivially_default_constructible_v<Q32> && std::is_trivially_copyable_v<Q32>,
              "Q32 is as trivial as double");
static_assert(Q32{}.raw() == 0 && Q32().raw() == 0, "value-initialised is zero");

}  // namespace

TEST(Fixed, ConversionsAndRounding) {
  EXPECT_EQ(d(Q32(0.25)), 0.25);
  EXPECT_EQ(d(Q32(-123456.75)), -123456.75);
  EXPECT_NEAR(d(Q32(0.1)), 0.1, 0.5 * kLsb);
  EXPECT_EQ(static_cast<int>(Q32(-2.75)), -2);
  EXPECT_EQ(static_cast<int>(Q32(2.75)), 2);
  EXPECT_FLOAT_EQ(static_cast<float>(Q32(1.25)), 1.25f);
  EXPECT_TRUE(Q32(std::numeric_limits<double>::quiet_NaN()).saturated());
  EXPECT_TRUE(Q32(std::numeric_limits<double>::infinity()).saturated());
  EXPECT_TRUE(Q32(1 << 30).raw() > 0);
  EXPECT_FALSE(Q32(2147483647).saturated());  // 2³¹ − 1 is the largest integer, still finite
  EXPECT_TRUE(Q32(2147483648LL).saturated());
  EXPECT_TRUE(Q32(-2147483647 - 1).saturated());
  EXPECT_FALSE(isfinite(Q32(3e9)));
  EXPECT_TRUE(isfinite(Q32(2e9)));
  EXPECT_TRUE(isfinite_(Q32(2e9)));
  EXPECT_FALSE(isfinite_(Q32::rail(true)));
  EXPECT_EQ(Q32::from_raw(std::numeric_limits<std::int64_t>::min()), Q32::rail(true));
  // Products and quotients round to nearest, ties away from zero.
  const Q32 lsb = Q32::from_raw(1), half = Q32(0.5);
  EXPECT_EQ((lsb * half).raw(), 1);   // 0.5 LSB → 1
  EXPECT_EQ((-lsb * half).raw(), -1);
  EXPECT_EQ((lsb * Q32(0.49)).raw(), 0);
  EXPECT_EQ((Q32(1) / Q32(3)).raw(), 1431655765);  // 2³²/3 = 1431655765.33
  EXPECT_EQ((Q32(2) / Q32(3)).raw(), 2863311531);  // 2863311530.67
  EXPECT_EQ((Q32(-2) / Q32(3)).raw(), -2863311531);
  EXPECT_EQ((Q32::from_raw(1) / Q32(2)).raw(), 1);  // 0.5 LSB → 1
}

TEST(Fixed, SaturationOnOverflow) {
  const Q32 big = Q32(2e9), mx = Q32::max_value();
  EXPECT_TRUE((big + big).saturated());
  EXPECT_GT(big + big, Q32());
  EXPECT_TRUE((-big - big).saturated());
  EXPECT_LT(-big - big, Q32());
  EXPECT_TRUE((mx + Q32::from_raw(1)).saturated());
  EXPECT_FALSE((mx + Q32()).saturated());
  EXPECT_TRUE((big * big).saturated());
  EXPECT_TRUE((big * -big).saturated());
  EXPECT_LT(big * -big, Q32());
  EXPECT_TRUE((big / Q32(1e-3)).saturated());
  EXPECT_TRUE((Q32(1) / Q32()).saturated());
  EXPECT_GT(Q32(1) / Q32(), Q32());
  EXPECT_LT(Q32(-1) / Q32(), Q32());
  EXPECT_TRUE((Q32() / Q32()).saturated());
  EXPECT_EQ(Q32(5) / Q32::rail(false), Q32());
  // Sticky rails: nothing brings a saturated value back to finite.
  const Q32 r = Q32::rail(false);
  EXPECT_TRUE((r - big).saturated());
  EXPECT_TRUE((r * Q32()).saturated());
  EXPECT_TRUE((r / big).saturated());
  EXPECT_TRUE(sqrt(r).saturated());
  EXPECT_TRUE(atan2(r, Q32(1)).saturated());
  EXPECT_TRUE(sin(r).saturated());
  EXPECT_EQ(abs(Q32::rail(true)), Q32::rail(false));
  EXPECT_EQ(abs(-mx), mx);
  EXPECT_EQ(sqrt(Q32(-4)), Q32());
  EXPECT_EQ(atan2(Q32(), Q32()), Q32());
  // Compound assignment is the same arithmetic.
  Q32 a = big;
  a *= big;
  EXPECT_TRUE(a.saturated());
}

TEST(Fixed, PortablePathsMatchFastPaths) {
  std::mt19937_64 rng(12345);
  long n = 0;
  for (int i = 0; i < 200000; ++i) {
    std::uint64_t a = rng(), b = rng();
    const int sa = static_cast<int>(rng() % 64), sb = static_cast<int>(rng() % 64);
    a >>= sa;
    b >>= sb;
    const auto p = fixed::detail::mul_u64_portable(a, b);
    const auto f = fixed::detail::mul_u64(a, b);
    ASSERT_EQ(p.hi, f.hi);
    ASSERT_EQ(p.lo, f.lo);
    if (b == 0) continue;
    const std::uint64_t hi = a % b, lo = rng();
    std::uint64_t r1 = 0, r2 = 0;
    const std::uint64_t q1 = fixed::detail::div_u128_portable(hi, lo, b, r1);
    const std::uint64_t q2 = fixed::detail::div_u128(hi, lo, b, r2);
    ASSERT_EQ(q1, q2) << hi << ":" << lo << " / " << b;
    ASSERT_EQ(r1, r2);
    ++n;
  }
  EXPECT_GT(n, 100000);
  // Outside the contract (hi >= d, d = 0 included): both paths give 2^64 - 1 remainder 0.
  const struct {
    std::uint64_t hi, lo, d;
  } outside[] = {{5, 1, 5}, {6, 0, 5}, {0, 7, 0}, {~0ull, ~0ull, 1}};
  for (const auto& c : outside) {
    std::uint64_t r1 = 1, r2 = 1;
    EXPECT_EQ(fixed::detail::div_u128_portable(c.hi, c.lo, c.d, r1), ~0ull);
    EXPECT_EQ(fixed::detail::div_u128(c.hi, c.lo, c.d, r2), ~0ull);
    EXPECT_EQ(r1, 0u);
    EXPECT_EQ(r2, 0u);
  }
  // The fast square root (estimate + Newton + exact correction) against the bit-by-bit reference.
  for (int i = 0; i < 200000; ++i) {
    const int sh = static_cast<int>(rng() % 128);
    fixed::detail::U128 v{rng(), rng()};
    if (sh >= 64) {
      v = {0, v.hi >> (sh - 64)};
    } else if (sh > 0) {
      v = {v.hi >> sh, (v.lo >> sh) | (v.hi << (64 - sh))};
    }
    ASSERT_EQ(fixed::detail::isqrt128(v), fixed::detail::isqrt128_bitwise(v)) << v.hi << ":" << v.lo;
  }
  for (std::uint64_t k : {0ull, 1ull, 2ull, 3ull, 4ull, 0xFFFFFFFFull, 0xFFFFFFFFFFFFFFFFull}) {
    ASSERT_EQ(fixed::detail::isqrt128({0, k}), fixed::detail::isqrt128_bitwise({0, k}));
    if (k == ~0ull) continue;  // roots ≥ 2⁶⁴ − ½ do not fit; see below
    ASSERT_EQ(fixed::detail::isqrt128({k, 0}), fixed::detail::isqrt128_bitwise({k, 0}));
    ASSERT_EQ(fixed::detail::isqrt128({k, k}), fixed::detail::isqrt128_bitwise({k, k}));
  }
  EXPECT_EQ(fixed::detail::isqrt128({~0ull, ~0ull}), ~0ull);
  std::printf("fixed: fast path %s; portable == fast on %ld products and quotients\n",
              fixed::detail::kHaveInt128 ? "__int128" : "none (portable only)", n);
}

TEST(Fixed, Armv6mPrimitives) {
  // The 32×32→64 product (16-bit halves with MWD_FIXED_ARMV6M) against the uint64 product.
  std::mt19937_64 rng(777);
  const std::uint32_t edge32[] = {0u, 1u, 2u, 0xFFFFu, 0x10000u, 0x10001u, 0x7FFFFFFFu, 0x80000000u,
                                  0x80000001u, 0xFFFF0000u, 0x0000FFFFu, 0xFFFFFFFEu, 0xFFFFFFFFu};
  for (const std::uint32_t a : edge32) {
    for (const std::uint32_t b : edge32) {
      ASSERT_EQ(fixed::detail::mul32x32(a, b), static_cast<std::uint64_t>(a) * b) << a << " " << b;
    }
  }
  for (int i = 0; i < 200000; ++i) {
    const auto a = static_cast<std::uint32_t>(rng() >> (rng() % 33)), b = static_cast<std::uint32_t>(rng() >> (rng() % 33));
    ASSERT_EQ(fixed::detail::mul32x32(a, b), static_cast<std::uint64_t>(a) * b) << a << " " << b;
  }
  // Double → Q32 from the bits (the run-time path) against the double arithmetic (constexpr path).
  auto check = [](double v) {
    ASSERT_EQ(fixed::detail::from_double_bits(v), fixed::detail::from_double_arith(v)) << v;
  };
  const double inf = std::numeric_limits<double>::infinity();
  for (const double v : {0.0, -0.0, kLsb, -kLsb, 0.5 * kLsb, -0.5 * kLsb, 0.49999999999 * kLsb, 1.5 * kLsb,
                         2.5 * kLsb, -2.5 * kLsb, 2147483648.0, -2147483648.0, 2147483647.9999998, -2147483647.9999998,
                         2147483647.0, 1073741824.0, std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::min(), std::numeric_limits<double>::max(), inf, -inf,
                         std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::quiet_NaN()}) {
    check(v);
  }
  for (int i = 0; i < 200000; ++i) {
    std::uint64_t bits = rng();
    double v = 0;
    std::memcpy(&v, &bits, sizeof v);
    check(v);  // every exponent
    // Values in range, and exact ties (k + ½ LSB) of either sign.
    const double u = std::ldexp(static_cast<double>(rng() >> 11), -static_cast<int>(rng() % 90));
    check(u);
    check(-u);
    const double tie = (static_cast<double>(rng() >> 12) + 0.5) * kLsb;
    check(tie);
    check(-tie);
    check(std::nextafter(tie, 0.0));
    check(std::nextafter(tie, inf));
  }
  EXPECT_EQ(Q32(0.1).raw(), fixed::detail::from_double_arith(0.1));
#if defined(MWD_FIXED_ARMV6M)
  // The product on 32-bit words (operator* on armv6-m) against mul_shift<32> on the 128-bit
  // product: every magnitude class of either factor, both signs, and the overflow edge.
  auto check_mul = [](std::int64_t a, std::int64_t b) {
    bool ok = true;
    const std::int64_t r = fixed::detail::mul_shift<32>(a, b, ok);
    const Q32 want = ok ? Q32::from_raw(r) : Q32::rail((a < 0) != (b < 0));
    const Q32 qa = Q32::from_raw(a), qb = Q32::from_raw(b);
    if (qa.saturated() || qb.saturated()) return;
    ASSERT_EQ((qa * qb).raw(), want.raw()) << a << " * " << b;
  };
  for (int i = 0; i < 1000000; ++i) {
    auto a = static_cast<std::int64_t>(rng() >> (1 + rng() % 63)), b = static_cast<std::int64_t>(rng() >> (1 + rng() % 63));
    if (rng() & 1) a = -a;
    if (rng() & 1) b = -b;
    check_mul(a, b);
  }
  for (const std::int64_t e : {0LL, 1LL, 0x7FFFFFFFLL, 0x80000000LL, 0xFFFFFFFFLL, 0x100000000LL, 0xFFFF00000000LL,
                               0x10000FFFFFFFFLL, 0x7FFFFFFFFFFFFFFELL, 0x40000000FFFFFFFFLL, 0x5A827999FCEF3242LL}) {
    for (const std::int64_t f : {0LL, 1LL, 0x7FFFFFFFLL, 0x80000000LL, 0xFFFFFFFFLL, 0x100000000LL, 0x1FFFFFFFFLL,
                                 0xFFFF00000000LL, 0x10000FFFFFFFFLL, 0x5A827999FCEF3242LL, 0x7FFFFFFFFFFFFFFELL}) {
      check_mul(e, f);
      check_mul(-e, f);
      check_mul(e - 1, -f);
      check_mul(e + 1, f + 1);
    }
  }
  // The rounding edge and the largest products that fit (√(2⁶³)·2¹⁶ is about 0xB504F333F9DE6484 >> 16).
  for (std::int64_t d = -3; d <= 3; ++d) {
    check_mul(0xB504F333F9DELL + d, 0xB504F333F9DELL);
    check_mul(0x80000000LL + d, 0x80000000LL);
  }
  // The division's reciprocal (table, two Newton steps, exact correction) against the bitwise
  // quotient: every table boundary ±2, the ends, and random normalised divisors.
  auto check_recip = [](std::uint32_t d) {
    const std::uint32_t v = fixed::detail::reciprocal32_bitwise(d);
    ASSERT_EQ(fixed::detail::reciprocal32(d), v) << d;
    // Without the correction: never above the quotient, at most 2 below it.
    const std::uint32_t near = fixed::detail::reciprocal32_near(d);
    ASSERT_LE(near, v) << d;
    ASSERT_LE(v - near, 2u) << d;
  };
  for (std::uint32_t i = 1024; i <= 2048; ++i) {
    const std::uint32_t b = i == 2048 ? 0xFFFFFFFFu : i << 21;
    for (std::uint32_t dd = 0; dd < 3; ++dd) {
      if (b - dd >= 0x80000000u) check_recip(b - dd);
      if (b + dd >= b) check_recip(b + dd);
    }
  }
  for (int i = 0; i < 1000000; ++i) check_recip(static_cast<std::uint32_t>(rng()) | 0x80000000u);
  for (std::uint32_t d = 0x80000000u; d < 0x80010000u; ++d) check_recip(d);
  for (std::uint32_t d = 0xFFFFFFFFu; d > 0xFFFF0000u; --d) check_recip(d);
#endif
  // reciprocal32_near on every target (the host replays the M0's bits): never above the exact
  // reciprocal, at most 2 below it; the table's boundaries, the ends and random divisors.
  std::mt19937_64 rng_near(7);
  // reciprocal32_coarse (one Newton step): never above it either, (2³² + v)·d/2⁶⁴ within 2⁻¹⁹ of 1.
  auto check_near = [](std::uint32_t d) {
    const std::uint32_t v = fixed::detail::reciprocal32_any(d), near = fixed::detail::reciprocal32_near(d);
    ASSERT_LE(near, v) << d;
    ASSERT_LE(v - near, 2u) << d;
    const std::uint32_t coarse = fixed::detail::reciprocal32_coarse(d);
    ASSERT_LE(coarse, v) << d;
    const long double rel = (4294967296.0L + coarse) * d / 18446744073709551616.0L;
    ASSERT_GT(rel, 1.0L - 1.0L / 524288.0L) << d;
  };
  for (std::uint32_t i = 1024; i < 2048; ++i)
    for (std::uint32_t dd = 0; dd < 3; ++dd) {
      check_near((i << 21) + dd);
      if (((i << 21) - dd) >= 0x80000000u) check_near((i << 21) - dd);
    }
  check_near(0xFFFFFFFFu);
  for (int i = 0; i < 200000; ++i) check_near(static_cast<std::uint32_t>(rng_near()) | 0x80000000u);
}

TEST(Fixed, ToDoubleFromTheBitsIsTheConversion) {
  // Q32 → double from the integer (operator double on armv6-m) against the hardware conversion:
  // every bit length, the ties of the rounding to 53 bits (even and odd mantissas, and the carry
  // into the next power of two), both signs and the rails.
  std::mt19937_64 rng(77);
  long n = 0;
  auto check = [&n](std::int64_t raw) {
    const double want = static_cast<double>(raw) * (1.0 / 4294967296.0);
    const double got = fixed::detail::to_double_bits(raw);
    std::uint64_t bw = 0, bg = 0;
    std::memcpy(&bw, &want, sizeof bw);
    std::memcpy(&bg, &got, sizeof bg);
    ASSERT_EQ(bw, bg) << raw << ": " << want << " vs " << got;
    ++n;
  };
  for (int i = 0; i < 2000000; ++i) {
    auto v = static_cast<std::int64_t>(rng() >> (1 + rng() % 63));
    check(v);
    check(-v);
  }
  for (int top = 0; top < 63; ++top) {
    const std::uint64_t p = 1ull << top;
    for (const std::uint64_t low : {0ull, 1ull, 2ull, 3ull}) {
      // Above 53 bits: the half-way points (low = 1: tie to even below; 3: tie, odd, rounds up).
      const int sh = top > 52 ? top - 52 : 0;
      const std::uint64_t half = sh > 0 ? 1ull << (sh - 1) : 0;
      for (const std::uint64_t u : {p, p | low, p | (low << sh), p | (low << sh) | half, p | (low << sh) | (half - 1),
                                    p | (low << sh) | (half + 1), (p << 1) - 1, (p << 1) - 1 - half}) {
        if (u >= (1ull << 63)) continue;
        check(static_cast<std::int64_t>(u));
        check(-static_cast<std::int64_t>(u));
      }
    }
  }
  check(0);
  check(Q32::kMaxRaw);
  check(-Q32::kMaxRaw);
  EXPECT_GT(n, 4000000);
  EXPECT_EQ(static_cast<double>(Q32(-2.5)), -2.5);  // the operator (bits on armv6-m)
  EXPECT_EQ(static_cast<double>(Q32::from_raw(3)), 3.0 / 4294967296.0);
}

TEST(Fixed, DivisionWordPathsMatchFastPath) {
  // The 128/64 division (on armv6-m: 32-bit words, software normalisation, reciprocal digit
  // estimates) against div_u128 (__int128 where the compiler has it): random and edge cases.
  std::mt19937_64 rng(4242);
  long n = 0;
  auto check = [&n](std::uint64_t hi, std::uint64_t lo, std::uint64_t d) {
    if (d == 0) return;
    hi %= d;
    std::uint64_t r1 = 1, r2 = 2;
    const std::uint64_t q1 = fixed::detail::div_u128_portable(hi, lo, d, r1);
    const std::uint64_t q2 = fixed::detail::div_u128(hi, lo, d, r2);
    ASSERT_EQ(q1, q2) << hi << ":" << lo << " / " << d;
    ASSERT_EQ(r1, r2) << hi << ":" << lo << " / " << d;
    ++n;
  };
  for (int i = 0; i < 300000; ++i) {
    const std::uint64_t d = rng() >> (rng() % 64), lo = rng() >> (rng() % 4 == 0 ? rng() % 64 : 0);
    check(rng(), lo, d);
    check(d - 1, lo, d);     // hi = d − 1: the largest quotients
    check(d - 1, ~0ull, d);  // and lo all ones
    check(rng() >> (rng() % 64), lo, d);
    check(0, lo, d);                     // hi = 0
    check(rng(), lo, d | (1ull << 63));  // normalised already (no shift)
    check(rng(), lo, (d >> 32) | 1u);    // one-word divisors
  }
  for (int b = 0; b < 64; ++b) {
    for (int c = 0; c < 64; ++c) {
      const std::uint64_t p = 1ull << b, m = ~0ull >> c;  // a divisor with one bit; all ones
      for (const std::uint64_t d : {p, m, p + 1, p - 1, p | m >> 1}) {
        check(d - 1, ~0ull, d);
        check(d - 1, 0, d);
        check(0, ~0ull >> c, d);
        check(0, 1ull << c, d);
        check(1ull << c, ~0ull, d);
        check(d >> 1, m, d);
        check(d - 2, m, d);  // hi just below d
      }
    }
  }
  EXPECT_GT(n, 1000000);
  // The software leading-zero count (armv6-m) against the loop.
  for (int b = 0; b < 64; ++b) {
    const std::uint64_t v = 1ull << b;
    ASSERT_EQ(fixed::detail::clz64_fast(v), fixed::detail::clz64(v));
    ASSERT_EQ(fixed::detail::clz64_fast(v | (v - 1)), fixed::detail::clz64(v));
    ASSERT_EQ(fixed::detail::clz64_fast(v | (b == 0 ? 0 : rng() >> (64 - b))), fixed::detail::clz64(v));
  }
  EXPECT_EQ(fixed::detail::clz64_fast(0), 64);
  // floor(√v) of 64-bit values (on armv6-m a 32-bit loop below 2³²): r² ≤ v < (r + 1)².
  auto check_sqrt = [](std::uint64_t v) {
    const std::uint64_t r = fixed::detail::isqrt64_floor(v);
    const auto sq = fixed::detail::mul_u64(r, r), sq1 = fixed::detail::mul_u64(r + 1, r + 1);
    ASSERT_TRUE(sq.hi == 0 && sq.lo <= v) << v;
    ASSERT_TRUE(sq1.hi != 0 || sq1.lo > v) << v;
  };
  for (int b = 0; b < 64; ++b) {
    const std::uint64_t p = 1ull << b;
    for (const std::uint64_t v : {p, p - 1, p + 1, p | (p - 1)}) check_sqrt(v);
  }
  for (std::uint64_t k = 0; k < 70000; ++k) {
    check_sqrt(k * k);
    check_sqrt(k * k - 1);
    check_sqrt(k * k + k);
    check_sqrt(rng() >> (rng() % 64));
    // Squares of wide roots and their neighbours (armv6-m: the Karatsuba step's correction).
    const std::uint64_t w = static_cast<std::uint32_t>(rng()) >> (rng() % 16);
    if (w > 1) {
      check_sqrt(w * w);
      check_sqrt(w * w - 1);
      check_sqrt(w * w + 2 * w);  // the largest value with root w
    }
  }
  check_sqrt(0xFFFFFFFFull * 0xFFFFFFFFull);
  check_sqrt(~0ull);
}

TEST(Fixed, SqrtAndHypotAccuracy) {
  ErrStat rel, hyp;
  // Integer loop counters throughout (cert-flp30-c): the point is computed from the counter.
  for (int k = 0;; ++k) {
    const double v = 1e-6 * std::pow(1.0007, k);  // 1e-6 .. 2e9 geometrically (50349 values)
    if (v >= 2e9) break;
    const Q32 q(v);
    const double want = std::sqrt(d(q));
    const double got = d(sqrt(q));
    ASSERT_LE(std::fabs(got - want), 0.5 * kLsb + 1e-9 * want) << v;
    rel.add((got - want) / kLsb);
  }
  for (int ia = 0; ia <= 437; ++ia) {    // a = -3 .. 3 by 0.0137
    for (int ib = 0; ib <= 192; ++ib) {  // b = -3 .. 3 by 0.0311
      const double a = -3.0 + 0.0137 * ia, b = -3.0 + 0.0311 * ib;
      const Q32 qa(a), qb(b);
      const double want = std::hypot(d(qa), d(qb));
      hyp.add((d(hypot(qa, qb)) - want) / kLsb);
    }
  }
  EXPECT_LE(rel.max, 0.5 + 1e-6);
  EXPECT_LE(hyp.max, 0.5 + 1e-6);
  std::printf("fixed sqrt: max %.3f LSB, rms %.3f LSB over %ld values; hypot max %.3f LSB rms %.3f LSB\n", rel.max,
              rel.rms(), rel.n, hyp.max, hyp.rms());
}

TEST(Fixed, Atan2Accuracy) {
  ErrStat e;
  // The unit circle, densely, and radii from 1e-6 to 1e5 (nT-sized values).
  for (double r : {1e-6, 1e-3, 0.3, 1.0, 3.9, 1e3, 1e5}) {
    for (int i = 0; i < 20000; ++i) {
      const double a = -kR2D * 0 + (static_cast<double>(i) / 20000.0 * 360.0 - 180.0) * kD2R;
      const Q32 y(r * std::sin(a)), x(r * std::cos(a));
      const double want = std::atan2(d(y), d(x));
      const double got = d(atan2(y, x));
      double err = got - want;
      if (err > 3.14159) err -= 2 * 3.141592653589793;
      if (err < -3.14159) err += 2 * 3.141592653589793;
      e.add(err);
    }
  }
  // Axes and the diagonal exactly.
  EXPECT_NEAR(d(atan2(Q32(1), Q32(1))), 0.7853981633974483, 2 * kLsb);
  EXPECT_NEAR(d(atan2(Q32(0), Q32(-1))), 3.141592653589793, kLsb);
  EXPECT_NEAR(d(atan2(Q32(-1), Q32(0))), -1.5707963267948966, kLsb);
  EXPECT_EQ(d(atan2(Q32(0), Q32(2))), 0.0);
  EXPECT_LT(e.max, 1e-9);
  std::printf("fixed atan2: max %.3e rad (%.3e deg), rms %.3e rad over %ld points\n", e.max, e.max * kR2D, e.rms(),
              e.n);
}

TEST(Fixed, HypotExceedsIsTheExactComparison) {
  // hypot_exceeds(a, b, t) is √(a² + b²) > t on the exact squares: against unsigned __int128
  // squares of the raw values (the test's own arithmetic), on random operands of every magnitude,
  // on ties (t the exact root of a Pythagorean triple, and one LSB either side) and on the rails;
  // and hypot(a, b) > t agrees with it but where hypot's root rounds down onto t.
  std::mt19937_64 rng(4711);
  auto next = [&] { return static_cast<std::uint64_t>(rng()); };
  __extension__ typedef unsigned __int128 Wide;  // the test's own 128-bit arithmetic (GCC, Clang)
  auto exact = [](Q32 a, Q32 b, Q32 t) {
    const auto ma = static_cast<Wide>(Q32::mag(a.raw())), mb = static_cast<Wide>(Q32::mag(b.raw()));
    if (t.raw() < 0) return true;
    const auto ut = static_cast<Wide>(t.raw());
    return ma * ma + mb * mb > ut * ut;
  };
  long n_true = 0, n_false = 0, n_differ = 0;
  for (int i = 0; i < 200000; ++i) {
    const int sa = static_cast<int>(next() % 40), sb = static_cast<int>(next() % 40);
    const auto ra = static_cast<std::int64_t>(next() >> (24 + sa)) * ((next() & 1) ? 1 : -1);
    const auto rb = static_cast<std::int64_t>(next() >> (24 + sb)) * ((next() & 1) ? 1 : -1);
    const Q32 a = Q32::from_raw(ra), b = Q32::from_raw(rb);
    const Q32 h = hypot(a, b);
    const std::int64_t dt = static_cast<std::int64_t>(next() % 7) - 3;  // t near the root
    const Q32 t = Q32::from_raw(h.raw() + dt);
    const bool want = exact(a, b, t), got = hypot_exceeds(a, b, t);
    ASSERT_EQ(got, want) << ra << " " << rb << " " << t.raw();
    (want ? n_true : n_false)++;
    if (got != (h > t)) {
      ++n_differ;
      EXPECT_EQ(h, t);  // only where the rounded root is t itself
    }
  }
  EXPECT_GT(n_true, 50000);
  EXPECT_GT(n_false, 50000);
  // Exact ties: 3-4-5 at several scales; the boundary is strict.
  for (int sh = 0; sh < 20; ++sh) {
    const Q32 a = Q32::from_raw(std::int64_t{3} << sh), b = Q32::from_raw(std::int64_t{4} << sh);
    const Q32 t = Q32::from_raw(std::int64_t{5} << sh);
    EXPECT_FALSE(hypot_exceeds(a, b, t));
    EXPECT_TRUE(hypot_exceeds(a, b, Q32::from_raw(t.raw() - 1)));
  }
  EXPECT_TRUE(hypot_exceeds(Q32(0), Q32(0), Q32(-1)));
  EXPECT_FALSE(hypot_exceeds(Q32(0), Q32(0), Q32(0)));
  EXPECT_TRUE(hypot_exceeds(Q32::rail(false), Q32(0), Q32(1e9)));
  EXPECT_TRUE(hypot_exceeds(Q32::rail(true), Q32(0), Q32(1e9)));
  std::printf("hypot_exceeds: %ld true, %ld false, %ld where hypot > t differs (root rounded onto t)\n", n_true,
              n_false, n_differ);
}

TEST(Fixed, RatioQ32IsTheRoundedQuotient) {
  // atan2's ratio: round(num·2³²/den) (half up) for 0 ≤ num ≤ den, against the test's own 128-bit
  // division, at every magnitude of den and num ≤ den, and at the rounding ties (den = 2·k + 1
  // style values with an exact half) and num = den. In every fixed build (the armv6-m one takes
  // the one-digit 3-by-2 path).
  __extension__ typedef unsigned __int128 Wide;
  std::mt19937_64 rng(1337);
  auto next = [&] { return static_cast<std::uint64_t>(rng()); };
  auto want = [](std::uint64_t num, std::uint64_t den) {
    const Wide n = static_cast<Wide>(num) << 32;
    const auto q = static_cast<std::uint64_t>(n / den), r = static_cast<std::uint64_t>(n % den);
    return r >= den - r ? q + 1 : q;
  };
  long n_up = 0;
  for (int i = 0; i < 300000; ++i) {
    const std::uint64_t den = (next() >> (next() % 63)) | 1u;
    const std::uint64_t num = den > 1 ? next() % (den + 1) : next() % 2;
    const std::uint64_t got = fixed::detail::ratio_q32(num, den);
    ASSERT_EQ(got, want(num, den)) << num << " / " << den;
    if (got != static_cast<std::uint64_t>((static_cast<Wide>(num) << 32) / den)) ++n_up;
  }
  EXPECT_GT(n_up, 100000);  // about half round up
  // Ties: num·2³² = (q + ½)·den exactly, den = 2·d' (num = 2q + 1, den = 2³³ / … ): den = 2^k.
  for (int k = 1; k < 63; ++k) {
    const std::uint64_t den = 1ull << k, num = den - 1;
    EXPECT_EQ(fixed::detail::ratio_q32(num, den), want(num, den)) << k;
  }
  EXPECT_EQ(fixed::detail::ratio_q32(0, 7), 0u);
  EXPECT_EQ(fixed::detail::ratio_q32(7, 7), 1ull << 32);
  EXPECT_EQ(fixed::detail::ratio_q32(~0ull, ~0ull), 1ull << 32);
  EXPECT_EQ(fixed::detail::ratio_q32(1, 2), 1ull << 31);
}

TEST(Fixed, SinCosAccuracy) {
  ErrStat es, ec;
  for (int k = 0; k <= 273597; ++k) {  // -100 .. 100 rad by 0.000731 (integer counter: cert-flp30-c)
    const Q32 q(-100.0 + 0.000731 * k);
    const double x = d(q);
    es.add(d(sin(q)) - std::sin(x));
    ec.add(d(cos(q)) - std::cos(x));
  }
  EXPECT_LT(es.max, 1e-9);
  EXPECT_LT(ec.max, 1e-9);
  EXPECT_EQ(sin(Q32()), Q32());
  EXPECT_EQ(cos(Q32()), Q32(1));
  // Large angles stay accurate (range reduction in 128 bits).
  const Q32 big(1e6);
  EXPECT_NEAR(d(sin(big)), std::sin(d(big)), 1e-8);
  std::printf("fixed sin: max %.3e rms %.3e; cos: max %.3e rms %.3e over %ld angles in [-100, 100] rad\n", es.max,
              es.rms(), ec.max, ec.rms(), es.n);
}

TEST(Fixed, SinCosFastAccuracy) {
  // The 32-bit-word sin/cos (the tracker's linearisation and the de-rotation): within 1e-9 of
  // the true values on [-16, 16] rad (measured: 5.1e-10), exact at 0, odd, and sincos itself beyond 16 rad.
  ErrStat es, ec;
  auto check = [&](Q32 q) {
    Q32 s, c;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_fast writes them
    fixed::sincos_fast(q, s, c);
    const double x = d(q);
    es.add(d(s) - std::sin(x));
    ec.add(d(c) - std::cos(x));
    Q32 sn, cn;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_fast writes them
    fixed::sincos_fast(-q, sn, cn);
    EXPECT_EQ(sn, -s) << x;
    EXPECT_EQ(cn, c) << x;
  };
  for (int k = 0; k <= 437636; ++k) check(Q32(-16.0 + 0.0000731 * k));  // by 0.0000731 rad
  for (int k = -40; k <= 40; ++k) {  // the reduction's edges: near multiples of pi/4 and pi/2
    for (int j = -3; j <= 3; ++j) {
      const std::int64_t centre = static_cast<std::int64_t>(std::llround(k * (kPiD / 4) * 4294967296.0));
      if (centre + j > -(std::int64_t{1} << 36) && centre + j < (std::int64_t{1} << 36))
        check(Q32::from_raw(centre + j));
    }
  }
  for (const std::int64_t r : {std::int64_t{1}, std::int64_t{3350074490}, std::int64_t{3350074491},
                               std::int64_t{1} << 29, (std::int64_t{1} << 29) - 1, (std::int64_t{1} << 36) - 1})
    check(Q32::from_raw(r));
  EXPECT_LT(es.max, 1e-9);
  EXPECT_LT(ec.max, 1e-9);
  Q32 s, c;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_fast writes them
  fixed::sincos_fast(Q32(), s, c);
  EXPECT_EQ(s, Q32());
  EXPECT_EQ(c, Q32(1));
  // Beyond 16 rad, and the rails: sincos's bits.
  for (const Q32 q : {Q32(16.0), Q32(-16.0), Q32(1e6), Q32::rail(false), Q32::rail(true)}) {
    Q32 s2, c2;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos writes them
    fixed::sincos(q, s, c);
    fixed::sincos_fast(q, s2, c2);
    EXPECT_EQ(s2, s);
    EXPECT_EQ(c2, c);
  }
  std::printf("fixed sincos_fast: sin max %.3e rms %.3e; cos max %.3e rms %.3e over %ld angles in [-16, 16] rad\n",
              es.max, es.rms(), ec.max, ec.rms(), es.n);
}

TEST(Fixed, Atan2FastAccuracy) {
  // The 32-bit-word atan2 (the reported angles, the tracker's raw phase): within 1e-9 rad of the
  // true angle of the Q32 arguments over the circle at radii 1e-6 .. 1e5, the axes exact.
  ErrStat e;
  for (const double r : {1e-6, 1e-4, 3e-3, 0.05, 0.7, 1.0, 13.0, 1e4, 1e5}) {
    for (int k = 0; k < 100003; ++k) {
      const double ang = -kPiD + 2 * kPiD * (k + 0.5) / 100003.0;
      const Q32 y(r * std::sin(ang)), x(r * std::cos(ang));
      const double want = std::atan2(d(y), d(x));
      double err = d(fixed::atan2_fast(y, x)) - want;
      if (err > kPiD) err -= 2 * kPiD;  // ±π: both ends are the same angle
      if (err < -kPiD) err += 2 * kPiD;
      e.add(err);
    }
  }
  // Ratios next to the segment edges and at 1 (|y| = |x|).
  for (int i = 0; i <= 128; ++i) {
    for (const std::int64_t j : {-2, -1, 0, 1, 2}) {
      const std::int64_t xr = std::int64_t{1} << 40, yr = (xr >> 7) * i + j;
      if (yr < 0 || yr > xr) continue;
      for (const int sy : {1, -1})
        for (const int sx : {1, -1}) {
          const Q32 y = Q32::from_raw(sy * yr), x = Q32::from_raw(sx * xr);
          e.add(d(fixed::atan2_fast(y, x)) - std::atan2(d(y), d(x)));
          e.add(d(fixed::atan2_fast(x, y)) - std::atan2(d(x), d(y)));
        }
    }
  }
  EXPECT_LT(e.max, 1e-9);
  EXPECT_EQ(fixed::atan2_fast(Q32(), Q32(1)), Q32());
  EXPECT_EQ(fixed::atan2_fast(Q32(), Q32()), Q32());
  EXPECT_EQ(fixed::atan2_fast(Q32(1), Q32()), fixed::atan2(Q32(1), Q32()));
  EXPECT_EQ(fixed::atan2_fast(Q32(-1), Q32()), fixed::atan2(Q32(-1), Q32()));
  EXPECT_EQ(fixed::atan2_fast(Q32(), Q32(-1)), fixed::atan2(Q32(), Q32(-1)));
  EXPECT_EQ(fixed::atan2_fast(Q32::rail(false), Q32(1)), Q32::rail(false));
  EXPECT_EQ(fixed::atan2_fast(Q32(1), Q32::rail(true)), Q32::rail(false));
  std::printf("fixed atan2_fast: max %.3e rms %.3e over %ld angles\n", e.max, e.rms(), e.n);
}

namespace {
/// Positive Q32 arguments of every magnitude for the root tests: 200 001 values from 1e-9 to 2e9
/// (log-spaced), the 4 999 smallest raw values, and the edges near 1 and the largest.
template <class F>
void for_each_positive_magnitude(F&& check) {
  for (int k = 0; k <= 200000; ++k) check(Q32(std::pow(10.0, -9.0 + 18.3 * k / 200000.0)));
  for (std::int64_t r = 1; r < 5000; ++r) check(Q32::from_raw(r));
  for (const std::int64_t r : {Q32::kMaxRaw - 1, std::int64_t{1} << 62, (std::int64_t{1} << 62) - 1,
                               std::int64_t{3} << 61, (std::int64_t{1} << 32) - 1, (std::int64_t{1} << 32) + 1})
    check(Q32::from_raw(r));
}
}  // namespace

TEST(Fixed, SqrtFastAccuracy) {
  // The 32-bit-word root (the static solution's norms, the tracker's amplitude): within 2^-31
  // relative of the true root of the Q32 argument, or half an LSB where the root is below 1
  // (Q32's own resolution); exact squares exact; the edge values as sqrt.
  double worst = 0;  // error in units of the bound
  long n = 0;
  auto check = [&](Q32 q) {
    const double x = d(q), want = std::sqrt(x), got = d(fixed::sqrt_fast(q));
    const double bound = std::max(want * std::ldexp(1.0, -31), 0.5 * kLsb) + 1e-3 * kLsb;
    worst = std::max(worst, std::fabs(got - want) / bound);
    ++n;
  };
  for_each_positive_magnitude(check);
  EXPECT_LT(worst, 1.0);
  for (const double sq : {1.0, 4.0, 0.25, 9.0, 1.0 / 65536.0, 1048576.0, 0.5625}) {
    EXPECT_EQ(fixed::sqrt_fast(Q32(sq)), Q32(std::sqrt(sq))) << sq;
  }
  EXPECT_EQ(fixed::sqrt_fast(Q32::from_raw(1)), Q32::from_raw(1 << 16));  // √2⁻³² = 2⁻¹⁶
  EXPECT_EQ(fixed::sqrt_fast(Q32()), Q32());
  EXPECT_EQ(fixed::sqrt_fast(Q32(-3.0)), Q32());
  EXPECT_EQ(fixed::sqrt_fast(Q32::rail(false)), Q32::rail(false));
  EXPECT_EQ(fixed::sqrt_fast(Q32::rail(true)), Q32::rail(false));
  std::printf("fixed sqrt_fast: worst %.3f of the bound over %ld values\n", worst, n);
}

TEST(Fixed, RsqrtFastAccuracy) {
  // The 32-bit-word inverse root (the tracker's amplitude prior): within 2^-28 relative of
  // 1/sqrt of the Q32 argument, or one LSB where the result has fewer bits than that (arguments
  // above ~2^8); powers of four exact; v <= 0 and the rails give the positive rail.
  double worst = 0;  // error in units of the bound
  long n = 0;
  auto check = [&](Q32 q) {
    const double x = d(q), want = 1.0 / std::sqrt(x), got = d(fixed::rsqrt_fast(q));
    const double bound = std::max(want * std::ldexp(1.0, -28), kLsb) + 1e-3 * kLsb;
    worst = std::max(worst, std::fabs(got - want) / bound);
    ++n;
  };
  for_each_positive_magnitude(check);
  EXPECT_LT(worst, 1.0);
  for (const double sq : {1.0, 4.0, 0.25, 16.0, 1.0 / 65536.0, 1048576.0}) {
    EXPECT_EQ(fixed::rsqrt_fast(Q32(sq)), Q32(1.0 / std::sqrt(sq))) << sq;
  }
  EXPECT_EQ(fixed::rsqrt_fast(Q32::from_raw(1)), Q32(65536.0));  // 1/sqrt(2^-32) = 2^16
  EXPECT_EQ(fixed::rsqrt_fast(Q32()), Q32::rail(false));
  EXPECT_EQ(fixed::rsqrt_fast(Q32(-3.0)), Q32::rail(false));
  EXPECT_EQ(fixed::rsqrt_fast(Q32::rail(false)), Q32::rail(false));
  EXPECT_EQ(fixed::rsqrt_fast(Q32::rail(true)), Q32::rail(false));
  std::printf("fixed rsqrt_fast: worst %.3f of the bound over %ld values\n", worst, n);
}

TEST(Fixed, EigenOperations) {
  Mat3<Q32> a = Mat3<Q32>::Identity();
  a(0, 1) = Q32(0.01);
  const Vec3<Q32> v(Q32(3), Q32(4), Q32(12));
  EXPECT_NEAR(d(v.norm()), 13.0, 1e-9);
  EXPECT_NEAR(d(v.dot(v)), 169.0, 1e-9);
  const Vec3<Q32> w = a * v;
  EXPECT_NEAR(d(w.x()), 3.04, 1e-9);
  const Vec3<double> wd = w.cast<double>();
  EXPECT_NEAR(wd.z(), 12.0, 1e-12);
  const Vec3<Q32> back = wd.cast<Q32>();
  EXPECT_EQ(back, w);
  EXPECT_EQ(Vec3<Q32>::Zero().norm(), Q32());
  const Mat3<Q32> aa = a * a;
  EXPECT_NEAR(d(aa(0, 1)), 0.02, 1e-9);
}

TEST(Fixed, StaticSolutionOverTheSphereMatchesDouble) {
  SolverConfig<Q32> cq;
  SolverConfig<double> cd;
  double max_inc = 0, max_azi = 0, max_tf = 0;
  long n_checked = 0, n_flagged = 0;
  std::vector<double> incs = {0.0, 0.001, 0.5, 1.0, 4.99, 5.0};
  for (int i = 1; i <= 17; ++i) incs.push_back(10.0 * i);  // 10 .. 170 (integer counters: cert-flp30-c)
  incs.insert(incs.end(), {89.0, 90.0, 91.0, 175.0, 179.0, 179.999, 180.0});
  for (int idip = 0; idip <= 6; ++idip) {
    const double dip = -89.0 + 178.0 * idip / 6.0;  // -89 .. 89 in 7 steps
    cq.dip_ref_rad = Q32(dip * kD2R);
    cd.dip_ref_rad = dip * kD2R;
    for (double inc : incs) {
      for (int itf = 0; itf < 48; ++itf) {
        for (int iazi = 0; iazi < 48; ++iazi) {
          const double tf = 7.5 * itf, azi = 7.5 * iazi;  // 0 .. 352.5
          Vec3<double> g, m;
          forward_model<double>(inc * kD2R, azi * kD2R, tf * kD2R, dip * kD2R, g, m);
          const Solution<double> sd = solve_static<double>(g, m, cd);
          const Solution<Q32> sq = solve_static<Q32>(g.cast<Q32>(), m.cast<Q32>(), cq);
          const std::uint32_t undef = kFlagAziUndefined | kFlagTfUndefined | kFlagGInvalid | kFlagMInvalid;
          if ((sd.flags | sq.flags) & undef) {
            ++n_flagged;
            // The fixed solution flags what double flags (the same undefined set).
            ASSERT_EQ(sd.flags & undef, sq.flags & undef) << inc << " " << azi << " " << tf << " " << dip;
            continue;
          }
          ASSERT_EQ(sd.flags, sq.flags) << inc << " " << azi << " " << tf << " " << dip;
          if (sd.tf_type != sq.tf_type) {
            // Exactly at the GTF/MTF threshold (5°) the last bit decides; nowhere else.
            ASSERT_EQ(inc, 5.0);
            ++n_flagged;
            continue;
          }
          ++n_checked;
          max_inc = std::max(max_inc, ang_diff_deg(d(sq.inc_rad) * kR2D, sd.inc_rad * kR2D));
          const double ea = ang_diff_deg(d(sq.azi_rad) * kR2D, sd.azi_rad * kR2D);
          max_azi = std::max(max_azi, ea);
          max_tf = std::max(max_tf, ang_diff_deg(d(sq.tf_rad) * kR2D, sd.tf_rad * kR2D));
        }
      }
    }
  }
  std::printf("fixed vs double over the sphere (%ld poses, %ld flagged): max inc %.2e deg, azi %.2e deg, tf %.2e deg\n",
              n_checked, n_flagged, max_inc, max_azi, max_tf);
  EXPECT_GT(n_checked, 40000);
  EXPECT_LE(max_inc, 0.005);
  EXPECT_LE(max_azi, 0.005);
  EXPECT_LE(max_tf, 0.005);
}

TEST(Fixed, DegenerateInputsAreFlaggedAndFinite) {
  SolverConfig<Q32> cfg;
  auto check = [&](const Vec3<Q32>& g, const Vec3<Q32>& m, std::uint32_t want) {
    const Solution<Q32> s = solve_static<Q32>(g, m, cfg);
    EXPECT_TRUE(s.flags & want) << std::hex << s.flags;
    for (Q32 v : {s.inc_rad, s.azi_rad, s.tf_rad, s.gtf_rad, s.mtf_rad, s.gtotal_g, s.btotal_rel, s.dip_rad})
      EXPECT_TRUE(isfinite(v));
  };
  const Vec3<Q32> g1(Q32(0.3), Q32(0.4), Q32(0.866)), m1(Q32(0.5), Q32(0.2), Q32(0.8));
  check(Vec3<Q32>::Zero(), m1, kFlagGInvalid);
  check(g1, Vec3<Q32>::Zero(), kFlagMInvalid);
  check(Vec3<Q32>::Zero(), Vec3<Q32>::Zero(), kFlagGInvalid | kFlagMInvalid);
  // Saturated (rail) and beyond-full-scale components.
  check(Vec3<Q32>(Q32::rail(false), Q32(0), Q32(0)), m1, kFlagGInvalid);
  check(g1, Vec3<Q32>(Q32(0), Q32::rail(true), Q32(0)), kFlagMInvalid);
  check(Vec3<Q32>(Q32(2e9), Q32(2e9), Q32(2e9)), m1, kFlagGInvalid);
  // Full-scale ADC codes through a calibration in nT: 2¹⁶ codes × a large gain stay finite.
  Calibration<Q32> cal;
  Vec3<Q32> g(Q32(65535) * Q32(4.0), Q32(65535) * Q32(4.0), Q32(65535) * Q32(4.0));
  Vec3<Q32> m(Q32(1.2e5), Q32(-1.2e5), Q32(1.2e5));
  (void)apply_calibration<Q32>(cal, g, m, Q32(200), true, Q32(24), true);
  EXPECT_TRUE(all_finite(g));
  EXPECT_TRUE(all_finite(m));
  check(g, m * Q32(1.0 / 50000.0), kFlagGInvalid);
}

TEST(Fixed, CorrectionMethodsInstantiate) {
  // Every correction method compiles and runs with Q32 (the system test checks the numbers).
  TimedFrame<Q32> f;
  f.g = Vec3<Q32>(Q32(0.3), Q32(0.4), Q32(0.866));
  f.m = Vec3<Q32>(Q32(0.5), Q32(0.2), Q32(0.8));
  PhaseResampler<Q32> rs;
  ConversionTracker<Q32> tr;
  SeedConfig<Q32> sc;
  CorrectedFrame<Q32> c;
  int out = 0;
  for (int n = 0; n < 10; ++n) {
    for (std::size_t i = 0; i < 6; ++i)
      f.t_ns[i] = static_cast<std::int64_t>(n) * 8000000 + static_cast<std::int64_t>(i) * 1000000;
    f.t_ref_ns = f.t_ns[0];
    f.seq = static_cast<std::uint32_t>(n);
    c = correct_seed<Q32>(f, sc);
    rs.push(f);
    tr.push(f);
    while (rs.pop(c)) ++out;
    while (tr.pop(c)) ++out;
  }
  rs.finish();
  tr.finish();
  while (rs.pop(c)) ++out;
  while (tr.pop(c)) ++out;
  EXPECT_EQ(out, 20);
}

TEST(Fixed, OutputHash) {
  // A hash of raw results over a grid: the same on every target (compared with an ARM build).
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](Q32 v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (static_cast<std::uint64_t>(v.raw()) >> (8 * i)) & 0xFFu;
      h *= 1099511628211ull;
    }
  };
  for (int i = -500; i <= 500; ++i) {
    const Q32 a = Q32(i) * Q32(0.0123456789);
    mix(sin(a));
    mix(cos(a));
    mix(sqrt(abs(a)));
    mix(atan2(a, Q32(0.7) - a));
    mix(a / Q32(0.37));
  }
  std::printf("fixed output hash: %016llx\n", static_cast<unsigned long long>(h));
  // Recorded on x86-64 with the __int128 fast paths; the portable-only build and any other target
  // must give the same bits. (Changed with sin/cos' 32-bit series tails: 18 of the 1 001 angles'
  // sin or cos moved by one LSB; and with atan2's ratio rounded to 2⁻³² instead of 2⁻⁶²: its
  // largest error in Fixed.Atan2Accuracy went from 1.6e-10 to 2.5e-10 rad; and with atan's
  // table coefficients a1..a3 rounded to Q1.31: that largest error unchanged at 2.530e-10 rad.)
  EXPECT_EQ(h, 0x8344dff34cf14d21ull);
}

TEST(Fixed, RecipIsWithinItsBoundAndTheSameOnEveryTarget) {
  // recip (the reciprocal that recip_ and quot_ multiply by): relative error below 2⁻³⁰ against the
  // exact 2⁶⁴/|raw| at every magnitude, the specials, and one hash of its bits that the armv6-m
  // build (reciprocal32 from its table and Newton steps) must give as well.
  std::mt19937_64 rng(31337);
  double worst = 0;
  long n = 0;
  auto check = [&](std::int64_t raw) {
    const Q32 v = Q32::from_raw(raw);
    const Q32 r = recip(v);
    const long double exact = 18446744073709551616.0L / static_cast<long double>(raw);  // 2⁶⁴/raw
    if (std::fabs(exact) >= 9.2e18L) {  // at the end of the range (|raw| ≤ 2): the rail or next to it
      EXPECT_TRUE(r.saturated() || std::fabs(static_cast<long double>(r.raw())) >= 9.2e18L) << raw;
      return;
    }
    ASSERT_FALSE(r.saturated()) << raw;
    const long double rel = std::fabs(static_cast<long double>(r.raw()) / exact - 1.0L);
    // Below 2⁻³⁰ relative, or within one LSB where the quotient itself has fewer bits.
    const long double lsb = 1.0L / std::fabs(exact);
    EXPECT_LE(rel, 1.0L / 1073741824.0L + lsb) << raw;
    worst = std::max(worst, static_cast<double>(rel > lsb ? rel - lsb : 0.0L));
    ++n;
  };
  for (int b = 0; b < 63; ++b) {
    const auto p = static_cast<std::int64_t>(1ull << b);
    for (std::int64_t off : {-1, 0, 1}) {
      if (p + off >= 1 && p + off < Q32::kMaxRaw) {
        check(p + off);
        check(-(p + off));
      }
    }
    for (int i = 0; i < 20000; ++i) {
      const std::uint64_t x = rng() >> (63 - b);  // below 2^(b+1)
      if (x >= 1 && x < static_cast<std::uint64_t>(Q32::kMaxRaw)) check((i & 1) ? -static_cast<std::int64_t>(x) : static_cast<std::int64_t>(x));
    }
  }
  std::printf("recip: %ld values, worst relative error beyond one LSB %.2e (bound 2^-30 = %.2e)\n", n, worst,
              1.0 / 1073741824.0);
  EXPECT_EQ(recip(Q32()), Q32::rail(false));
  EXPECT_EQ(recip(Q32::rail(false)).raw(), 0);
  EXPECT_EQ(recip(Q32::rail(true)).raw(), 0);
  EXPECT_EQ(recip(Q32::from_raw(1)), Q32::rail(false));
  EXPECT_EQ(recip(Q32::from_raw(-1)), Q32::rail(true));
  EXPECT_EQ(recip(Q32(1)), Q32(1));
  EXPECT_EQ(recip(Q32(-4)), k<Q32>(-0.25));
  EXPECT_EQ(recip_(2.0), 0.5);  // floating point: the rounded quotient
  EXPECT_EQ(quot_(1.0, 3.0), 1.0 / 3.0);
  EXPECT_LE(std::fabs(d(quot_(Q32(1), Q32(3))) - 1.0 / 3.0), 1e-9);

  std::uint64_t h = 1469598103934665603ull;
  for (int i = 0; i < 200000; ++i) {
    const std::int64_t raw = static_cast<std::int64_t>(rng() >> (1 + i % 63));
    const std::uint64_t bits = static_cast<std::uint64_t>(recip(Q32::from_raw(i & 2 ? -raw : raw)).raw());
    for (int k8 = 0; k8 < 8; ++k8) {
      h ^= (bits >> (8 * k8)) & 0xFFu;
      h *= 1099511628211ull;
    }
  }
  std::printf("recip hash: %016llx\n", static_cast<unsigned long long>(h));
  // Recorded on x86-64 (the armv6-m and portable builds give the same); re-recorded when recip
  // took reciprocal32_near (at most 2 below the floor: worst error beyond one LSB 2.32e-10).
  EXPECT_EQ(h, 0x88c4e047ffaabc12ull);
}
