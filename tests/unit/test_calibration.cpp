// Calibration: the model and its inverse (double and float), ratiometric and temperature handling,
// the CRCs, the flash blob (round trip, every corruption refused), and the JSON calibration file.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "mwd/algo/calibration.hpp"
#include "mwd/algo/fixed.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/crc.hpp"
#include "mwd/sim/calib_json.hpp"

using namespace mwd::algo;
using mwd::fw::BlobStatus;
using mwd::fw::crc32_ieee;
using mwd::fw::crc8_j1850;
using mwd::fw::deserialize_calibration;
using mwd::fw::kCalibBlobSize;
using mwd::fw::serialize_calibration;
using mwd::sim::calibration_from_json;
using mwd::sim::calibration_to_json;

namespace {

constexpr std::uint8_t kCheckInput[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
static_assert(crc32_ieee(kCheckInput, 9) == 0xCBF43926u, "CRC-32 check value");
static_assert(crc8_j1850(kCheckInput, 9) == 0x4B, "CRC-8/SAE-J1850 check value");

template <class T>
struct Tol;
template <>
struct Tol<double> {
  static constexpr double rel = 1e-12;
};
template <>
struct Tol<float> {
  static constexpr double rel = 1e-5;
};

template <class T>
class CalibrationTest : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(CalibrationTest, Scalars);

/// A random calibration of ISCWSA size (a probe as it comes off the calibration stand).
Calibration<double> random_calibration(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Calibration<double> c;
  for (std::size_t i = 0; i < 3; ++i) {
    c.accel.bias[i].c = {0.0004 * n(rng), 2e-6 * n(rng), 2e-8 * n(rng), 1e-10 * n(rng)};
    c.accel.scale[i].c = {1.0 + 0.0005 * n(rng), 1e-5 * n(rng), 1e-7 * n(rng), 1e-10 * n(rng)};
    c.mag.bias[i].c = {70.0 * n(rng), 0.3 * n(rng), 2e-3 * n(rng), 1e-5 * n(rng)};
    c.mag.scale[i].c = {1.0 + 0.0016 * n(rng), 2e-5 * n(rng), 1e-7 * n(rng), 1e-10 * n(rng)};
  }
  const double mis = 0.2 * 0.017453292519943295769;  // 0.2° in rad
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      c.accel.misalignment(i, j) = i == j ? 1.0 + 1e-4 * n(rng) : mis * n(rng);
      c.mag.misalignment(i, j) = i == j ? 1.0 + 1e-4 * n(rng) : mis * n(rng);
    }
  }
  c.temp_ref_c = 25.0;
  c.temp_min_c = -20.0;
  c.temp_max_c = 175.0;
  c.ratiometric = true;
  c.vsup_nominal_v = 24.0;
  c.serial = static_cast<std::uint32_t>(rng());
  return c;
}

Vec3<double> random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3<double> v;
  do {
    v = Vec3<double>(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-3);
  return v / v.norm();
}

template <class T>
bool same_poly(const TempPoly<T>& a, const TempPoly<T>& b) {
  return a.c == b.c;
}

template <class T>
bool same_triad(const TriadCal<T>& a, const TriadCal<T>& b) {
  for (std::size_t i = 0; i < 3; ++i) {
    if (!same_poly(a.bias[i], b.bias[i]) || !same_poly(a.scale[i], b.scale[i])) return false;
  }
  return a.misalignment == b.misalignment;
}

/// Exact equality of every field.
template <class T>
bool same(const Calibration<T>& a, const Calibration<T>& b) {
  return same_triad(a.accel, b.accel) && same_triad(a.mag, b.mag) && a.temp_ref_c == b.temp_ref_c &&
         a.temp_min_c == b.temp_min_c && a.temp_max_c == b.temp_max_c && a.ratiometric == b.ratiometric &&
         a.vsup_nominal_v == b.vsup_nominal_v && a.serial == b.serial;
}

/// A calibration that differs from anything a test blob holds: detects a partial write of `out`.
template <class T>
Calibration<T> sentinel() {
  Calibration<T> c;
  c.serial = 0xDEADBEEFu;
  c.temp_ref_c = T(-7);
  c.accel.bias[0].c[0] = T(0.125);
  c.mag.scale[2].c[1] = T(0.5);
  c.mag.misalignment(1, 2) = T(0.25);
  return c;
}

std::vector<std::uint8_t> blob_of(const Calibration<double>& c) {
  std::vector<std::uint8_t> b(kCalibBlobSize);
  EXPECT_EQ(serialize_calibration(c, b.data(), b.size()), kCalibBlobSize);
  return b;
}

void fix_crc(std::vector<std::uint8_t>& b) {
  const std::uint32_t crc = crc32_ieee(b.data(), kCalibBlobSize - 4);
  for (std::size_t i = 0; i < 4; ++i) b[kCalibBlobSize - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

std::uint32_t load_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

float load_f32(const std::uint8_t* p) {
  const std::uint32_t u = load_u32(p);
  float f = 0.0F;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

}  // namespace

// ------------------------------------------------------------------------------------------ CRCs

TEST(Crc, CheckValues) {
  EXPECT_EQ(crc32_ieee(kCheckInput, sizeof kCheckInput), 0xCBF43926u);
  EXPECT_EQ(crc8_j1850(kCheckInput, sizeof kCheckInput), 0x4B);
  EXPECT_EQ(crc32_ieee(kCheckInput, 0), 0u);
  EXPECT_EQ(crc8_j1850(kCheckInput, 0), 0x00);
}

TEST(Crc, AutosarVectors) {
  // AUTOSAR CRC library test vectors (CRC-8 SAE J1850 and CRC-32 IEEE 802.3).
  struct V {
    std::vector<std::uint8_t> data;
    std::uint8_t crc8;
    std::uint32_t crc32;
  };
  const V vs[] = {
      {{0x00, 0x00, 0x00, 0x00}, 0x59, 0x2144DF1Cu},
      {{0xF2, 0x01, 0x83}, 0x37, 0x24AB9D77u},
      {{0x0F, 0xAA, 0x00, 0x55}, 0x79, 0xB6C9B287u},
      {{0xFF, 0xFF, 0xFF, 0xFF}, 0x74, 0xFFFFFFFFu},
  };
  for (const V& v : vs) {
    EXPECT_EQ(crc8_j1850(v.data.data(), v.data.size()), v.crc8);
    EXPECT_EQ(crc32_ieee(v.data.data(), v.data.size()), v.crc32);
  }
}

static_assert(mwd::fw::crc32_ieee_bitwise(kCheckInput, 9) == 0xCBF43926u, "CRC-32 check value, bitwise");

// The MCU images' CRC-32 without the table (MWD_CRC32_BITWISE): the same value for every input.
TEST(Crc, Crc32BitwiseEqualsTable) {
  std::mt19937_64 rng(20261225);
  std::vector<std::uint8_t> b(600);
  for (int k = 0; k < 2000; ++k) {
    const std::size_t n = static_cast<std::size_t>(rng() % b.size());
    for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(rng());
    const auto init = static_cast<std::uint32_t>(k % 3 == 0 ? 0 : rng());
    ASSERT_EQ(mwd::fw::crc32_ieee_bitwise(b.data(), n, init), mwd::fw::crc32_ieee_table(b.data(), n, init))
        << k;
  }
  for (unsigned v = 0; v < 256; ++v) {
    const auto byte = static_cast<std::uint8_t>(v);
    EXPECT_EQ(mwd::fw::crc32_ieee_bitwise(&byte, 1), mwd::fw::crc32_ieee_table(&byte, 1)) << v;
  }
}

TEST(Crc, Crc32Chains) {
  for (std::size_t split = 0; split <= sizeof kCheckInput; ++split) {
    const std::uint32_t a = crc32_ieee(kCheckInput, split);
    EXPECT_EQ(crc32_ieee(kCheckInput + split, sizeof kCheckInput - split, a), 0xCBF43926u) << split;
  }
}

// ------------------------------------------------------------------------------------ the model

TEST(TempPoly, Horner) {
  const TempPoly<double> p{{1.0, 2.0, 3.0, 4.0}};
  EXPECT_EQ(p.eval(0.0), 1.0);
  EXPECT_EQ(p.eval(2.0), 1.0 + 4.0 + 12.0 + 32.0);
  EXPECT_EQ(p.eval(-1.0), 1.0 - 2.0 + 3.0 - 4.0);
  EXPECT_EQ(TempPoly<double>::constant(3.5).eval(100.0), 3.5);
}

TYPED_TEST(CalibrationTest, DefaultIsIdentity) {
  using T = TypeParam;
  EXPECT_TRUE(same(Calibration<T>{}, Calibration<T>::identity()));
  const Calibration<T> c = Calibration<T>::identity();
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(c.accel.bias[i].c[k], T(0));
      EXPECT_EQ(c.mag.scale[i].c[k], k == 0 ? T(1) : T(0));
    }
  }
  EXPECT_TRUE(c.accel.misalignment == Mat3<T>::Identity());
  EXPECT_TRUE(check_calibration(c).ok());
}

TYPED_TEST(CalibrationTest, IdentityLeavesVectorsUnchanged) {
  using T = TypeParam;
  const Calibration<T> cal = Calibration<T>::identity();
  std::mt19937_64 rng(1);
  for (int n = 0; n < 200; ++n) {
    const Vec3<T> g0 = (random_unit(rng) * 1.3).cast<T>();
    const Vec3<T> m0 = (random_unit(rng) * 48000.0).cast<T>();
    for (const T temp : {T(-50), T(25), T(80), T(200)}) {
      for (const bool tv : {false, true}) {
        for (const bool vv : {false, true}) {
          Vec3<T> g = g0, m = m0;
          apply_calibration(cal, g, m, temp, tv, cal.vsup_nominal_v, vv);
          EXPECT_TRUE(g == g0);
          EXPECT_TRUE(m == m0);
        }
      }
    }
  }
}

TYPED_TEST(CalibrationTest, ApplyUndoesRawFromTrue) {
  using T = TypeParam;
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> temp_d(-20.0, 175.0);
  std::uniform_real_distribution<double> vsup_d(19.0, 30.0);
  double worst_g = 0, worst_m = 0;
  for (int n = 0; n < 300; ++n) {
    const Calibration<double> cd = random_calibration(rng);
    ASSERT_TRUE(check_calibration(cd).ok());
    const Calibration<T> cal = cd.cast<T>();
    const Vec3<T> g_true = (random_unit(rng) * 1.0).cast<T>();
    const Vec3<T> m_true = (random_unit(rng) * 50000.0).cast<T>();
    const T temp = static_cast<T>(temp_d(rng));
    const T dt = temp - cal.temp_ref_c;
    Vec3<T> g, m;
    raw_from_true(cal.accel, g_true, dt, g);
    raw_from_true(cal.mag, m_true, dt, m);
    // Alternately at the nominal supply (valid or not) and at another supply the sensors follow.
    const bool at_nominal = n % 2 == 0;
    const T vsup = at_nominal ? cal.vsup_nominal_v : static_cast<T>(vsup_d(rng));
    if (!at_nominal) {
      g *= vsup / cal.vsup_nominal_v;
      m *= vsup / cal.vsup_nominal_v;
    }
    const std::uint32_t flags = apply_calibration(cal, g, m, temp, true, vsup, !at_nominal || n % 4 == 0);
    EXPECT_EQ(flags, 0u);
    worst_g = std::max(worst_g, static_cast<double>((g - g_true).norm() / g_true.norm()));
    worst_m = std::max(worst_m, static_cast<double>((m - m_true).norm() / m_true.norm()));
  }
  EXPECT_LE(worst_g, Tol<T>::rel);
  EXPECT_LE(worst_m, Tol<T>::rel);
}

TYPED_TEST(CalibrationTest, RawFromTrueActuallyCalibrates) {
  // The model must do something: with ISCWSA-size errors the raw reading differs from the truth.
  using T = TypeParam;
  std::mt19937_64 rng(5);
  const Calibration<T> cal = random_calibration(rng).cast<T>();
  const Vec3<T> m_true(T(20000), T(-15000), T(42000));
  Vec3<T> raw;
  raw_from_true(cal.mag, m_true, T(50), raw);
  EXPECT_GT(static_cast<double>((raw - m_true).norm()), 10.0);
}

TYPED_TEST(CalibrationTest, Ratiometric) {
  using T = TypeParam;
  Calibration<T> cal = Calibration<T>::identity();
  const Vec3<T> g0(T(0.1), T(-0.2), T(0.97));
  const Vec3<T> m0(T(21000), T(-3000), T(43000));
  const T vsup = T(20);
  const T f = vsup / cal.vsup_nominal_v;  // the sensors read low in proportion to their supply
  const double tol = Tol<T>::rel;

  Vec3<T> g = g0 * f, m = m0 * f;
  apply_calibration(cal, g, m, T(25), true, vsup, true);
  EXPECT_LE(static_cast<double>((g - g0).norm() / g0.norm()), tol);
  EXPECT_LE(static_cast<double>((m - m0).norm() / m0.norm()), tol);

  // vsup invalid: not applied.
  g = g0 * f;
  m = m0 * f;
  apply_calibration(cal, g, m, T(25), true, vsup, false);
  EXPECT_TRUE(g == Vec3<T>(g0 * f));
  EXPECT_TRUE(m == Vec3<T>(m0 * f));

  // vsup implausibly low (≤ 25 % of nominal), zero, negative, non-finite: not applied.
  for (const T v : {T(6), T(1), T(0), T(-24), std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity()}) {
    g = g0;
    m = m0;
    apply_calibration(cal, g, m, T(25), true, v, true);
    EXPECT_TRUE(g == g0) << v;
    EXPECT_TRUE(m == m0) << v;
  }

  // Not a ratiometric probe: not applied.
  cal.ratiometric = false;
  g = g0 * f;
  m = m0 * f;
  apply_calibration(cal, g, m, T(25), true, vsup, true);
  EXPECT_TRUE(g == Vec3<T>(g0 * f));
  EXPECT_TRUE(m == Vec3<T>(m0 * f));
}

TYPED_TEST(CalibrationTest, TemperatureClamping) {
  using T = TypeParam;
  std::mt19937_64 rng(7);
  const Calibration<T> cal = random_calibration(rng).cast<T>();
  const Vec3<T> g0(T(0.3), T(0.1), T(-0.9));
  const Vec3<T> m0(T(10000), T(25000), T(-40000));
  auto run = [&](T temp, bool valid, Vec3<T>& g, Vec3<T>& m) {
    g = g0;
    m = m0;
    return apply_calibration(cal, g, m, temp, valid, T(24), false);
  };
  Vec3<T> g, m, g_ref, m_ref;

  EXPECT_EQ(run(T(-20), true, g_ref, m_ref), 0u);
  EXPECT_EQ(run(T(-40), true, g, m), static_cast<std::uint32_t>(kFlagTempRange));
  EXPECT_TRUE(g == g_ref && m == m_ref);

  EXPECT_EQ(run(T(175), true, g_ref, m_ref), 0u);
  EXPECT_EQ(run(T(260), true, g, m), static_cast<std::uint32_t>(kFlagTempRange));
  EXPECT_TRUE(g == g_ref && m == m_ref);

  EXPECT_EQ(run(T(100), true, g, m), 0u);
  EXPECT_FALSE(g == g_ref);

  // Invalid temperature: evaluated at temp_ref, not flagged; a non-finite one claimed valid: flagged.
  EXPECT_EQ(run(T(25), true, g_ref, m_ref), 0u);
  EXPECT_EQ(run(T(260), false, g, m), 0u);
  EXPECT_TRUE(g == g_ref && m == m_ref);
  EXPECT_EQ(run(std::numeric_limits<T>::quiet_NaN(), true, g, m), static_cast<std::uint32_t>(kFlagTempRange));
  EXPECT_TRUE(g == g_ref && m == m_ref);
  EXPECT_EQ(run(-std::numeric_limits<T>::infinity(), true, g, m), static_cast<std::uint32_t>(kFlagTempRange));
  EXPECT_TRUE(g == g_ref && m == m_ref);
}

TYPED_TEST(CalibrationTest, NoNanFromFiniteInputs) {
  using T = TypeParam;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Calibration<T> cal = random_calibration(rng).cast<T>();
  const T big = std::numeric_limits<T>::max();
  for (int n = 0; n < 500; ++n) {
    const double mag = std::pow(10.0, 40.0 * u(rng));
    Vec3<T> g = (Vec3<double>(u(rng), u(rng), u(rng)) * std::min(mag, 1e30)).cast<T>();
    Vec3<T> m = (Vec3<double>(u(rng), u(rng), u(rng)) * std::min(mag, 1e30)).cast<T>();
    if (n % 10 == 0) g = Vec3<T>(big, -big, big);
    const T temp = static_cast<T>(400.0 * u(rng));
    const T vsup = static_cast<T>(30.0 * u(rng));
    apply_calibration(cal, g, m, temp, n % 3 != 0, vsup, n % 2 == 0);
    EXPECT_TRUE(all_finite(g));
    EXPECT_TRUE(all_finite(m));
  }
}

// The Cortex-M0's check of a float calibration in double (MWD_CALIB_CHECK_IN_DOUBLE): its
// determinant is det3<float>'s, bit for bit, so the |det| check decides as in float, at the
// thresholds too.
TEST(CalibrationChecks, DeterminantFloatInDoubleIsFloats) {
#if defined(__aarch64__)
  // GCC contracts float a*b+c into fused multiply-adds on aarch64 (-ffp-contract=fast), so the
  // float determinant here is not the one the MCU builds (-ffp-contract=off) compute.
  GTEST_SKIP() << "float products are contracted into FMA on this target";
#endif
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto check = [](const Mat3<float>& a) {
    const float f = det3(a);
    const double d = det3_float_in_double(a);
    ASSERT_EQ(d, static_cast<double>(f)) << a;
  };
  for (int k = 0; k < 200000; ++k) {
    Mat3<float> a;
    const int kind = k % 4;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double v = 0;
        if (kind == 0) v = (i == j ? 1.0 : 0.0) + 1e-3 * n(rng);  // a misalignment
        if (kind == 1) v = u(rng);
        if (kind == 2) v = std::ldexp(u(rng), static_cast<int>(rng() % 40) - 20);  // wide exponents
        if (kind == 3) v = 1e6 * u(rng);
        a(i, j) = static_cast<float>(v);
      }
    if (kind == 0) {  // scaled so that |det| lies at 0.8 or 1.25, give or take a few ulp
      const float target = (k & 4) ? 0.8f : 1.25f;
      const double c = std::cbrt(static_cast<double>(target) / static_cast<double>(det3(a)));
      a *= static_cast<float>(c);
    }
    check(a);
  }
}

TEST(CalibrationChecks, RefusesBadValues) {
  const Calibration<double> ok = Calibration<double>::identity();
  EXPECT_TRUE(check_calibration(ok).ok());
  struct Case {
    void (*mutate)(Calibration<double>&);
    const char* key;
  };
  const Case cases[] = {
      {[](Calibration<double>& c) { c.accel.scale[1].c[0] = std::nan(""); }, "accel.scale"},
      {[](Calibration<double>& c) { c.mag.bias[2].c[3] = HUGE_VAL; }, "mag.bias_nT"},
      {[](Calibration<double>& c) { c.accel.scale[0].c[0] = 0.49; }, "accel.scale"},
      {[](Calibration<double>& c) { c.mag.scale[2].c[0] = 2.01; }, "mag.scale"},
      {[](Calibration<double>& c) { c.mag.misalignment *= 0.9; }, "mag.misalignment"},   // det 0.729
      {[](Calibration<double>& c) { c.accel.misalignment *= 1.08; }, "accel.misalignment"},  // det 1.26
      {[](Calibration<double>& c) { c.temp_min_c = c.temp_max_c; }, "temp_max_c"},
      {[](Calibration<double>& c) { c.vsup_nominal_v = 0; }, "vsup_nominal_v"},
      {[](Calibration<double>& c) { c.temp_ref_c = -HUGE_VAL; }, "temp_ref_c"},
      // Finite but beyond ±1e6: a float the fixed-point probe would hold at its rail (±2.1e9),
      // found by fuzz_calib_blob; the bound itself is inclusive.
      {[](Calibration<double>& c) { c.mag.bias[0].c[1] = 3e10; }, "mag.bias_nT"},
      {[](Calibration<double>& c) { c.accel.misalignment(2, 1) = -1.000001e6; }, "accel.misalignment"},
      {[](Calibration<double>& c) { c.vsup_nominal_v = 2e6; }, "vsup_nominal_v"},
      {[](Calibration<double>& c) { c.temp_min_c = -5e9; }, "temp_min_c"},
  };
  for (const Case& k : cases) {
    Calibration<double> c = ok;
    k.mutate(c);
    const CalibrationIssue is = check_calibration(c);
    ASSERT_FALSE(is.ok()) << k.key;
    EXPECT_STREQ(is.key, k.key);
    EXPECT_NE(is.what, nullptr);
  }
  // A reflection (det −1) is a valid misalignment as far as the magnitude check goes.
  Calibration<double> c = ok;
  c.accel.misalignment(0, 0) = -1;
  EXPECT_TRUE(check_calibration(c).ok());
  // The magnitude bound is inclusive, and the same in every scalar (on numbers without a tighter
  // range: the supply and a reference temperature far from the calibrated range).
  c = ok;
  c.vsup_nominal_v = 1e6;
  c.temp_ref_c = -1e6;
  EXPECT_TRUE(check_calibration(c).ok());
  EXPECT_TRUE(check_calibration(c.cast<float>()).ok());
  EXPECT_TRUE(check_calibration(c.cast<mwd::algo::Q32>()).ok());
  c.mag.bias[2].c[0] = -1.5e6;
  EXPECT_STREQ(check_calibration(c).what, "magnitude beyond 1e6 (no calibration is that large)");
  EXPECT_FALSE(check_calibration(c.cast<float>()).ok());
  EXPECT_FALSE(check_calibration(c.cast<mwd::algo::Q32>()).ok());
}

// ------------------------------------------------------------------------------------ the blob

TEST(CalibBlob, SizeAndLayout) {
  EXPECT_EQ(kCalibBlobSize, 300u);
  std::mt19937_64 rng(3);
  Calibration<double> c = random_calibration(rng);
  c.serial = 0x01020304u;
  c.vsup_nominal_v = 27.5;
  c.ratiometric = true;
  const std::vector<std::uint8_t> b = blob_of(c);
  EXPECT_EQ(std::memcmp(b.data(), "MWDC", 4), 0);
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(b[6] | b[7] << 8, 288);
  EXPECT_EQ(load_u32(&b[8]), 0x01020304u);
  EXPECT_EQ(b[8], 0x04);  // little-endian
  EXPECT_EQ(load_f32(&b[12]), 25.0f);
  EXPECT_EQ(load_f32(&b[16]), -20.0f);
  EXPECT_EQ(load_f32(&b[20]), 175.0f);
  EXPECT_EQ(b[24], 1);
  EXPECT_EQ(b[25] | b[26] | b[27], 0);
  EXPECT_EQ(load_f32(&b[28]), 27.5f);
  EXPECT_EQ(load_f32(&b[32]), static_cast<float>(c.accel.bias[0].c[0]));
  EXPECT_EQ(load_f32(&b[32 + 4 * 7]), static_cast<float>(c.accel.bias[1].c[3]));
  EXPECT_EQ(load_f32(&b[80]), static_cast<float>(c.accel.scale[0].c[0]));
  EXPECT_EQ(load_f32(&b[128 + 4 * 1]), static_cast<float>(c.accel.misalignment(0, 1)));  // row-major
  EXPECT_EQ(load_f32(&b[128 + 4 * 3]), static_cast<float>(c.accel.misalignment(1, 0)));
  EXPECT_EQ(load_f32(&b[164]), static_cast<float>(c.mag.bias[0].c[0]));
  EXPECT_EQ(load_f32(&b[212 + 4 * 8]), static_cast<float>(c.mag.scale[2].c[0]));
  EXPECT_EQ(load_f32(&b[260 + 4 * 8]), static_cast<float>(c.mag.misalignment(2, 2)));
  EXPECT_EQ(load_u32(&b[296]), crc32_ieee(b.data(), 296));
}

TEST(CalibBlob, CapacityTooSmall) {
  std::vector<std::uint8_t> b(kCalibBlobSize + 8, 0xA5);
  const Calibration<double> c = Calibration<double>::identity();
  for (std::size_t cap = 0; cap < kCalibBlobSize; ++cap) EXPECT_EQ(serialize_calibration(c, b.data(), cap), 0u);
  for (std::uint8_t x : b) EXPECT_EQ(x, 0xA5);  // nothing written
  EXPECT_EQ(serialize_calibration(c, b.data(), b.size()), kCalibBlobSize);
  EXPECT_EQ(b[kCalibBlobSize], 0xA5);
}

TYPED_TEST(CalibrationTest, BlobRoundTrip) {
  using T = TypeParam;
  std::mt19937_64 rng(99);
  for (int n = 0; n < 50; ++n) {
    Calibration<double> c = random_calibration(rng);
    c.ratiometric = n % 2 == 0;
    c.temp_ref_c = 20.0 + n;
    const std::vector<std::uint8_t> b = blob_of(c);
    Calibration<T> out = sentinel<T>();
    ASSERT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kOk);
    // Equal to the original rounded to binary32.
    const Calibration<T> expect = c.cast<float>().cast<T>();
    EXPECT_TRUE(same(out, expect));
    // And the blob of the decoded calibration is the same blob.
    std::vector<std::uint8_t> b2(kCalibBlobSize);
    EXPECT_EQ(serialize_calibration(out, b2.data(), b2.size()), kCalibBlobSize);
    EXPECT_EQ(b, b2);
  }
}

TEST(CalibBlob, TrailingBytesIgnored) {
  std::mt19937_64 rng(4);
  std::vector<std::uint8_t> b = blob_of(random_calibration(rng));
  b.resize(4096, 0xFF);  // the rest of an erased flash sector
  Calibration<double> out;
  EXPECT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kOk);
}

TYPED_TEST(CalibrationTest, EveryByteCorruptionRefused) {
  using T = TypeParam;
  std::mt19937_64 rng(12345);
  const std::vector<std::uint8_t> good = blob_of(random_calibration(rng));
  const Calibration<T> before = sentinel<T>();
  Calibration<T> out = before;
  std::size_t refused = 0;
  for (std::size_t i = 0; i < kCalibBlobSize; ++i) {
    for (unsigned x = 1; x < 256; ++x) {
      std::vector<std::uint8_t> b = good;
      b[i] = static_cast<std::uint8_t>(b[i] ^ x);
      const BlobStatus s = deserialize_calibration(b.data(), b.size(), out);
      if (s != BlobStatus::kOk) ++refused;
      EXPECT_NE(s, BlobStatus::kOk) << "byte " << i << " xor " << x;
    }
    ASSERT_TRUE(same(out, before)) << "byte " << i;
  }
  EXPECT_EQ(refused, kCalibBlobSize * 255);
}

TYPED_TEST(CalibrationTest, TruncatedBlobRefused) {
  using T = TypeParam;
  std::mt19937_64 rng(6);
  const std::vector<std::uint8_t> good = blob_of(random_calibration(rng));
  const Calibration<T> before = sentinel<T>();
  Calibration<T> out = before;
  for (std::size_t len = 0; len < kCalibBlobSize; ++len) {
    const std::vector<std::uint8_t> b(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len));
    EXPECT_EQ(deserialize_calibration(b.data(), len, out), BlobStatus::kTooShort) << len;
  }
  EXPECT_EQ(deserialize_calibration(nullptr, kCalibBlobSize, out), BlobStatus::kTooShort);
  EXPECT_TRUE(same(out, before));
}

TEST(CalibBlob, HeaderErrorsWithCorrectCrc) {
  std::mt19937_64 rng(8);
  const std::vector<std::uint8_t> good = blob_of(random_calibration(rng));
  const Calibration<double> before = sentinel<double>();
  Calibration<double> out = before;
  auto status = [&](void (*mutate)(std::vector<std::uint8_t>&)) {
    std::vector<std::uint8_t> b = good;
    mutate(b);
    fix_crc(b);
    return deserialize_calibration(b.data(), b.size(), out);
  };
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[4] = 2; }), BlobStatus::kBadVersion);
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[5] = 1; }), BlobStatus::kBadVersion);
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[4] = 0; }), BlobStatus::kBadVersion);
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[0] = 'm'; }), BlobStatus::kBadMagic);
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[6] = 0x1C; }), BlobStatus::kBadLength);
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[24] = 2; }), BlobStatus::kBadValue);   // ratiometric
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[26] = 1; }), BlobStatus::kBadValue);   // pad
  EXPECT_EQ(status([](std::vector<std::uint8_t>& b) { b[8] ^= 1; }), BlobStatus::kOk);        // serial: any
  out = before;
  // A wrong CRC is kBadCrc.
  std::vector<std::uint8_t> b = good;
  b[299] ^= 0x10;
  EXPECT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kBadCrc);
  b = good;
  b[150] ^= 0x01;
  EXPECT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kBadCrc);
  EXPECT_TRUE(same(out, before));
}

// Every bias and scale polynomial is evaluated over [temp_min_c, temp_max_c] (66 temperatures, the
// ends included) and the misalignment's elements are bounded: an absurd coefficient is refused,
// named with the temperature where its polynomial leaves the range; in every scalar.
template <class T>
void expect_range_refusal(const Calibration<double>& c, const char* text) {
  const CalibrationIssue is = check_calibration(c.cast<T>());
  ASSERT_FALSE(is.ok()) << text;
  char buf[128];
  mwd::fw::format_issue(is, buf, sizeof buf);
  EXPECT_STREQ(buf, text);
}

TEST(CalibrationChecks, PolynomialsAreCheckedOverTheTemperatureRange) {
  struct Case {
    void (*mutate)(Calibration<double>&);
    const char* text;
  };
  // temp_min_c −20, temp_max_c 175, temp_ref_c 25: the samples are −20, −17, ..., 175 °C.
  const Case cases[] = {
      // The issue's case: a magnetometer scale c3 of 1e5 is out at once (−9e9 at −20 °C).
      {[](Calibration<double>& c) { c.mag.scale[0].c[3] = 1e5; }, "mag.scale[0][3]: scale leaves [0.5, 2] at -20.0 C"},
      // 1 + 1e-6·dt³ passes 2 beyond dt = 100: first at 127 °C.
      {[](Calibration<double>& c) { c.accel.scale[2].c[3] = 1e-6; },
       "accel.scale[2][3]: scale leaves [0.5, 2] at 127.0 C"},
      {[](Calibration<double>& c) { c.mag.scale[1].c[1] = -0.02; }, "mag.scale[1][1]: scale leaves [0.5, 2] at 52.0 C"},
      {[](Calibration<double>& c) { c.accel.bias[0].c[1] = 0.01; }, "accel.bias_g[0][1]: bias leaves +-1 g at 127.0 C"},
      {[](Calibration<double>& c) { c.accel.bias[1].c[0] = 1.5; }, "accel.bias_g[1][0]: bias leaves +-1 g at -20.0 C"},
      {[](Calibration<double>& c) { c.mag.bias[2].c[2] = 5.0; }, "mag.bias_nT[2][2]: bias leaves +-1e5 nT at 169.0 C"},
      {[](Calibration<double>& c) { c.mag.misalignment(0, 2) = 0.2; },
       "mag.misalignment[0][2]: off-diagonal element beyond +-0.1 (a misalignment is a small rotation)"},
      {[](Calibration<double>& c) {
         c.accel.misalignment(0, 0) = 0.75;
         c.accel.misalignment(1, 1) = 1.2;
       },
       "accel.misalignment[0][0]: diagonal element must be within +-[0.8, 1.25]"},
  };
  const Calibration<double> good = Calibration<double>::identity();
  for (const Case& k : cases) {
    Calibration<double> c = good;
    k.mutate(c);
    expect_range_refusal<double>(c, k.text);
    expect_range_refusal<float>(c, k.text);
    expect_range_refusal<mwd::algo::Q32>(c, k.text);
    const std::vector<std::uint8_t> b = blob_of(c);  // the probe's boot refuses it too
    Calibration<double> out;
    EXPECT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kBadValue) << k.text;
  }
  // Only the calibrated range counts: the same cubic on a range where it stays within passes.
  Calibration<double> c = good;
  c.accel.scale[2].c[3] = 1e-6;
  c.temp_max_c = 120;
  EXPECT_TRUE(check_calibration(c).ok());
  // Calibrations of every probe a stand produces pass, in every scalar; so do the range's edges.
  std::mt19937_64 rng(17);
  for (int n = 0; n < 200; ++n) {
    const Calibration<double> r = random_calibration(rng);
    ASSERT_TRUE(check_calibration(r).ok()) << n;
    ASSERT_TRUE(check_calibration(r.cast<float>()).ok()) << n;
    ASSERT_TRUE(check_calibration(r.cast<mwd::algo::Q32>()).ok()) << n;
  }
  c = Calibration<double>::identity();
  c.accel.scale[0].c = {1.25, 0.0101, 0, 0};  // 0.80 at −20 °C, 2.76 at 175: out from 100 °C (2.0075)
  EXPECT_STREQ(check_calibration(c).what, "scale leaves [0.5, 2]");
  EXPECT_EQ(check_calibration(c).col, 1);
  EXPECT_EQ(check_calibration(c).temp_tenths, 1000);
  c.accel.scale[0].c = {1.25, 0.0025, 0, 0};  // 1.1375 .. 1.625
  c.mag.bias[0].c = {0, 0, 0, 0.9999e5 / (150.0 * 150.0 * 150.0)};  // 99990 nT at 175 °C
  c.accel.misalignment(1, 0) = -0.1;
  EXPECT_TRUE(check_calibration(c).ok()) << check_calibration(c).key;
  c.mag.bias[0].c[3] = 1.0001e5 / (150.0 * 150.0 * 150.0);  // the end is a sample: 100010 nT there
  expect_range_refusal<double>(c, "mag.bias_nT[0][3]: bias leaves +-1e5 nT at 175.0 C");
}

// A refused value is named (deserialize_calibration's issue, format_issue's text): what the boot
// line, mwd-sim calib and the Linux probe print, so that a field engineer knows what to fix.
TEST(CalibBlob, BadValueRefusalNamesTheValue) {
  std::mt19937_64 rng(9);
  const Calibration<double> good = random_calibration(rng);
  struct Case {
    void (*mutate)(Calibration<double>&);
    const char* text;
  };
  const Case cases[] = {
      {[](Calibration<double>& c) { c.accel.scale[1].c[0] = std::nan(""); }, "accel.scale[1][0]: not a finite number"},
      {[](Calibration<double>& c) { c.mag.bias[2].c[3] = HUGE_VAL; }, "mag.bias_nT[2][3]: not a finite number"},
      {[](Calibration<double>& c) { c.accel.misalignment(2, 1) = -HUGE_VAL; },
       "accel.misalignment[2][1]: not a finite number"},
      {[](Calibration<double>& c) { c.temp_max_c = std::nan(""); }, "temp_max_c: not a finite number"},
      {[](Calibration<double>& c) { c.accel.bias[0].c[0] = 1e39; }, "accel.bias_g[0][0]: not a finite number"},
      {[](Calibration<double>& c) { c.mag.bias[0].c[1] = 2e6; },
       "mag.bias_nT[0][1]: magnitude beyond 1e6 (no calibration is that large)"},
      {[](Calibration<double>& c) { c.mag.scale[1].c[0] = 2.5; }, "mag.scale[1][0]: scale must be within [0.5, 2]"},
      {[](Calibration<double>& c) { c.mag.misalignment = Mat3<double>::Zero(); },
       "mag.misalignment: |determinant| must be within [0.8, 1.25]"},
      {[](Calibration<double>& c) { c.vsup_nominal_v = -24; }, "vsup_nominal_v: must be > 0"},
  };
  for (const Case& k : cases) {
    Calibration<double> c = good;
    k.mutate(c);
    const std::vector<std::uint8_t> b = blob_of(c);
    Calibration<double> out;
    mwd::algo::CalibrationIssue issue;
    ASSERT_EQ(deserialize_calibration(b.data(), b.size(), out, &issue), BlobStatus::kBadValue) << k.text;
    char text[128];
    mwd::fw::format_issue(issue, text, sizeof text);
    EXPECT_STREQ(text, k.text);
  }
  // The flag byte and its padding (CRC fixed after the change).
  for (const auto& [at, text] : {std::pair<std::size_t, const char*>{24, "ratiometric: must be 0 or 1"},
                                 {26, "padding: the 3 bytes after ratiometric must be 0"}}) {
    std::vector<std::uint8_t> b = blob_of(good);
    b[at] = 2;
    fix_crc(b);
    Calibration<double> out;
    mwd::algo::CalibrationIssue issue;
    ASSERT_EQ(deserialize_calibration(b.data(), b.size(), out, &issue), BlobStatus::kBadValue) << text;
    char buf[128];
    mwd::fw::format_issue(issue, buf, sizeof buf);
    EXPECT_STREQ(buf, text);
  }
  // A good blob leaves the issue as it was; a short buffer is cut and terminated; none is untouched.
  {
    const std::vector<std::uint8_t> b = blob_of(good);
    Calibration<double> out;
    mwd::algo::CalibrationIssue issue{"sentinel", 7, 8, "kept"};
    ASSERT_EQ(deserialize_calibration(b.data(), b.size(), out, &issue), BlobStatus::kOk);
    EXPECT_STREQ(issue.key, "sentinel");
    EXPECT_EQ(issue.row, 7);
    EXPECT_STREQ(issue.what, "kept");
    char buf[8];
    mwd::fw::format_issue(mwd::algo::CalibrationIssue{"accel.scale", 1, 0, "x"}, buf, sizeof buf);
    EXPECT_STREQ(buf, "accel.s");
    char one[1] = {'z'};
    mwd::fw::format_issue(mwd::algo::CalibrationIssue{"accel.scale", 1, 0, "x"}, one, sizeof one);
    EXPECT_EQ(one[0], '\0');
    char none[1] = {'z'};
    mwd::fw::format_issue(mwd::algo::CalibrationIssue{"accel.scale", 1, 0, "x"}, none, 0);
    EXPECT_EQ(none[0], 'z');
    char wide[64];
    mwd::fw::format_issue(mwd::algo::CalibrationIssue{"k", 12, 345, "w"}, wide, sizeof wide);
    EXPECT_STREQ(wide, "k[12][99]: w");
  }
}

TYPED_TEST(CalibrationTest, BadValuesWithCorrectCrcRefused) {
  using T = TypeParam;
  std::mt19937_64 rng(10);
  const Calibration<double> good = random_calibration(rng);
  const Calibration<T> before = sentinel<T>();
  // cppcheck-suppress constVariable ; false positive: the array's elements are already const pointers
  void (*const mutations[])(Calibration<double>&) = {
      [](Calibration<double>& c) { c.accel.scale[1].c[0] = std::nan(""); },
      [](Calibration<double>& c) { c.mag.scale[0].c[2] = std::nan(""); },
      [](Calibration<double>& c) { c.mag.bias[1].c[0] = HUGE_VAL; },
      [](Calibration<double>& c) { c.accel.misalignment(2, 1) = -HUGE_VAL; },
      [](Calibration<double>& c) { c.temp_max_c = std::nan(""); },
      [](Calibration<double>& c) { c.accel.bias[0].c[0] = 1e39; },  // overflows binary32
      [](Calibration<double>& c) { c.accel.scale[2].c[0] = 0.3; },
      [](Calibration<double>& c) { c.mag.scale[1].c[0] = 2.5; },
      [](Calibration<double>& c) { c.mag.misalignment = Mat3<double>::Zero(); },
      [](Calibration<double>& c) { c.accel.misalignment *= 1.1; },
      [](Calibration<double>& c) { c.temp_min_c = 200; },
      [](Calibration<double>& c) { c.vsup_nominal_v = -24; },
      [](Calibration<double>& c) { c.vsup_nominal_v = 0; },
  };
  int k = 0;
  for (auto mutate : mutations) {
    Calibration<double> c = good;
    mutate(c);
    const std::vector<std::uint8_t> b = blob_of(c);
    ASSERT_EQ(load_u32(&b[296]), crc32_ieee(b.data(), 296));
    Calibration<T> out = before;
    EXPECT_EQ(deserialize_calibration(b.data(), b.size(), out), BlobStatus::kBadValue) << "mutation " << k;
    EXPECT_TRUE(same(out, before)) << "mutation " << k;
    ++k;
  }
}

TEST(CalibBlob, StatusNames) {
  const BlobStatus all[] = {BlobStatus::kOk,        BlobStatus::kTooShort, BlobStatus::kBadMagic, BlobStatus::kBadVersion,
                            BlobStatus::kBadLength, BlobStatus::kBadCrc,   BlobStatus::kBadValue};
  std::vector<std::string> names;
  for (BlobStatus s : all) {
    const std::string n = mwd::fw::to_string(s);
    EXPECT_FALSE(n.empty());
    EXPECT_NE(n, "?");
    for (const std::string& o : names) EXPECT_NE(n, o);
    names.push_back(n);
  }
  EXPECT_STREQ(mwd::fw::to_string(BlobStatus::kOk), "ok");
}

// ------------------------------------------------------------------------------------ JSON file

namespace {

const char* kMinimal = R"({"format": "mwd-calibration", "version": 1})";

/// A valid document with `fragment` spliced in after the version key.
std::string doc_with(const std::string& fragment) {
  return std::string(R"({"format": "mwd-calibration", "version": 1, )") + fragment + "}";
}

/// Parses text expecting failure; returns the error (and checks `out` was left alone).
std::string json_error(const std::string& text) {
  Calibration<double> out = sentinel<double>();
  std::string err;
  EXPECT_FALSE(calibration_from_json(text, out, err)) << text;
  EXPECT_TRUE(same(out, sentinel<double>())) << text;
  EXPECT_FALSE(err.empty());
  return err;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST(CalibJson, RoundTripIsExact) {
  std::mt19937_64 rng(77);
  for (int n = 0; n < 100; ++n) {
    Calibration<double> c = random_calibration(rng);
    c.ratiometric = n % 3 != 0;
    c.temp_ref_c = 25.0 + 1e-3 * n + 1.0 / 3.0;
    c.vsup_nominal_v = 24.0 + std::ldexp(1.0, -40);  // needs all 17 digits
    c.serial = n == 0 ? 0xFFFFFFFFu : c.serial;
    const std::string text = calibration_to_json(c);
    Calibration<double> back;
    std::string err;
    ASSERT_TRUE(calibration_from_json(text, back, err)) << err << "\n" << text;
    EXPECT_TRUE(same(back, c)) << text;
    EXPECT_EQ(calibration_to_json(back), text);
  }
}

TEST(CalibJson, MissingKeysTakeIdentityDefaults) {
  Calibration<double> out = sentinel<double>();
  std::string err;
  ASSERT_TRUE(calibration_from_json(kMinimal, out, err)) << err;
  EXPECT_TRUE(same(out, Calibration<double>::identity()));

  out = sentinel<double>();
  ASSERT_TRUE(calibration_from_json(
      doc_with(R"("serial": 17, "mag": {"bias_nT": [[1,0,0,0],[2,0,0,0],[3,0,0,0]]}, "comment": "x")"), out, err))
      << err;
  Calibration<double> expect;
  expect.serial = 17;
  expect.mag.bias[0].c[0] = 1;
  expect.mag.bias[1].c[0] = 2;
  expect.mag.bias[2].c[0] = 3;
  EXPECT_TRUE(same(out, expect));
}

TEST(CalibJson, MalformedText) {
  EXPECT_NE(json_error("").find("(top level): JSON parse error"), std::string::npos);
  EXPECT_NE(json_error("{\"format\": \"mwd-calibration\",").find("parse error"), std::string::npos);
  const std::string e = json_error(doc_with(R"("accel": {"scale": [[1,0,0,0], [NaN, 0, 0, 0]]})"));
  EXPECT_EQ(e.rfind("accel.scale[1][0]: JSON parse error", 0), 0u) << e;
  const std::string e2 = json_error(doc_with(R"("temp_ref_c": 25,, "temp_min_c": 0)"));
  EXPECT_NE(e2.find("parse error"), std::string::npos) << e2;
  const std::string e3 = json_error("[1, 2, 3]");
  EXPECT_EQ(e3, "(top level): expected a JSON object");
}

TEST(CalibJson, WrongTypes) {
  EXPECT_EQ(json_error(doc_with(R"("mag": {"scale": [[1,0,0,0],["1",0,0,0],[1,0,0,0]]})")),
            "mag.scale[1][0]: expected a number");
  EXPECT_EQ(json_error(doc_with(R"("accel": {"misalignment": [[1,0,0],[0,1,0],[0,null,1]]})")),
            "accel.misalignment[2][1]: expected a number");
  EXPECT_EQ(json_error(doc_with(R"("ratiometric": 1)")).rfind("ratiometric: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("temp_max_c": "150")")), "temp_max_c: expected a number");
  EXPECT_EQ(json_error(doc_with(R"("serial": -1)")).rfind("serial: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("serial": 4294967296)")).rfind("serial: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("serial": 12.5)")).rfind("serial: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("mag": [1, 2, 3])")), "mag: expected an object");
  EXPECT_EQ(json_error(doc_with(R"("comment": 5)")).rfind("comment: ", 0), 0u);
  EXPECT_EQ(json_error(R"({"format": "mwd-calib", "version": 1})").rfind("format: ", 0), 0u);
  EXPECT_EQ(json_error(R"({"version": 1})").rfind("format: ", 0), 0u);
  EXPECT_EQ(json_error(R"({"format": "mwd-calibration"})").rfind("version: ", 0), 0u);
  EXPECT_EQ(json_error(R"({"format": "mwd-calibration", "version": 2})").rfind("version: unsupported", 0), 0u);
  EXPECT_EQ(json_error(R"({"format": "mwd-calibration", "version": "1"})").rfind("version: ", 0), 0u);
}

TEST(CalibJson, WrongArraySizes) {
  EXPECT_EQ(json_error(doc_with(R"("accel": {"bias_g": [[0,0,0,0],[0,0,0,0]]})")).rfind("accel.bias_g: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("accel": {"bias_g": [[0,0,0,0],[0,0,0,0],[0,0,0]]})")).rfind("accel.bias_g[2]: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("mag": {"scale": [[1,0,0,0,0],[1,0,0,0],[1,0,0,0]]})")).rfind("mag.scale[0]: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("mag": {"misalignment": [[1,0,0],[0,1,0],[0,0,1],[0,0,0]]})"))
                .rfind("mag.misalignment: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("mag": {"misalignment": [[1,0,0],[0,1],[0,0,1]]})")).rfind("mag.misalignment[1]: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("accel": {"scale": 1})")).rfind("accel.scale: ", 0), 0u);
}

TEST(CalibJson, HugeAndNonFiniteValues) {
  const std::string e = json_error(doc_with(R"("mag": {"bias_nT": [[0,0,0,0],[0,0,1e400,0],[0,0,0,0]]})"));
  EXPECT_EQ(e.rfind("mag.bias_nT[1][2]: ", 0), 0u) << e;
  const std::string e2 = json_error(doc_with(R"("vsup_nominal_v": -1e999)"));
  EXPECT_EQ(e2.rfind("vsup_nominal_v: ", 0), 0u) << e2;
  for (const char* lit : {"NaN", "nan", "Infinity", "-Infinity", "inf"}) {
    const std::string e3 = json_error(doc_with(std::string(R"("accel": {"scale": [[1,0,0,0],[1,0,0,0],[1,0,)") + lit +
                                               ",0]]}"));
    EXPECT_EQ(e3.rfind("accel.scale[2][2]: ", 0), 0u) << e3;
  }
}

TEST(CalibJson, UnknownAndDuplicateKeys) {
  EXPECT_EQ(json_error(doc_with(R"("temp_ref": 25)")), "temp_ref: unknown key");
  EXPECT_EQ(json_error(doc_with(R"("mag": {"bias_g": [[0,0,0,0],[0,0,0,0],[0,0,0,0]]})")).rfind("mag.bias_g: unknown key", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("accel": {"scale": [[1,0,0,0],[1,0,0,0],[1,0,0,0]], "scale": 3})")),
            "accel.scale: duplicate key");
  EXPECT_EQ(json_error(doc_with(R"("serial": 1, "serial": 2)")), "serial: duplicate key");
}

TEST(CalibJson, ValueChecks) {
  EXPECT_EQ(json_error(doc_with(R"("mag": {"scale": [[1,0,0,0],[2.5,0,0,0],[1,0,0,0]]})")).rfind("mag.scale[1][0]: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("accel": {"misalignment": [[0.5,0,0],[0,1,0],[0,0,1]]})"))
                .rfind("accel.misalignment: ", 0),
            0u);
  EXPECT_EQ(json_error(doc_with(R"("temp_min_c": 100, "temp_max_c": 100)")).rfind("temp_max_c: ", 0), 0u);
  EXPECT_EQ(json_error(doc_with(R"("vsup_nominal_v": 0)")).rfind("vsup_nominal_v: ", 0), 0u);
}

TEST(CalibJson, ExampleFileParses) {
  const std::string path = std::string(MWD_SOURCE_DIR) + "/host_sim/data/calibration_example.json";
  const std::string text = read_text(path);
  ASSERT_FALSE(text.empty()) << path;
  Calibration<double> c;
  std::string err;
  ASSERT_TRUE(calibration_from_json(text, c, err)) << err;
  EXPECT_NE(c.serial, 0u);
  EXPECT_TRUE(check_calibration(c).ok());
  // ISCWSA-sized: the example is a plausible probe, not the identity.
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(std::fabs(c.accel.bias[i].c[0]), 0.002);
    EXPECT_LT(std::fabs(c.accel.scale[i].c[0] - 1.0), 0.002);
    EXPECT_LT(std::fabs(c.mag.bias[i].c[0]), 300.0);
    EXPECT_LT(std::fabs(c.mag.scale[i].c[0] - 1.0), 0.005);
  }
  EXPECT_FALSE(same(c, Calibration<double>::identity()));
  // It fits a blob and comes back.
  const std::vector<std::uint8_t> b = blob_of(c);
  Calibration<float> f;
  EXPECT_EQ(deserialize_calibration(b.data(), b.size(), f), BlobStatus::kOk);
  EXPECT_EQ(f.serial, c.serial);
}
