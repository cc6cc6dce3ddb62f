// The static solution: round trip over the sphere for double and float, the undefined set, QC and
// every degenerate input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mwd/algo/fixed.hpp"
#include "mwd/algo/static_solution.hpp"

using namespace mwd::algo;

namespace {

constexpr double kD2R = 0.017453292519943295769;
constexpr double kR2D = 57.295779513082320876798;

double ang_diff_deg(double a_deg, double b_deg) {
  double d = std::fmod(a_deg - b_deg, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return std::fabs(d);
}

template <class T>
struct Tol;
template <>
struct Tol<double> {
  static constexpr double deg = 1e-9;
};
template <>
struct Tol<float> {
  static constexpr double deg = 0.01;
};

template <class T>
class StaticSolutionTest : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(StaticSolutionTest, Scalars);


}  // namespace

TYPED_TEST(StaticSolutionTest, RoundTripOverTheSphere) {
  using T = TypeParam;
  SolverConfig<T> cfg;
  double max_inc = 0, max_azi = 0, max_tf = 0;
  long n_checked = 0, n_undefined = 0;
  std::vector<double> incs = {0.0, 0.001, 0.5, 1.0, 4.99, 5.0};
  for (int i = 1; i <= 17; ++i) incs.push_back(10.0 * i);  // 10 .. 170 (integer counters: cert-flp30-c)
  incs.insert(incs.end(), {89.0, 90.0, 91.0, 175.0, 179.0, 179.999, 180.0});
  for (double B : {20000.0, 45000.0, 70000.0}) {
    for (int idip = 0; idip <= 6; ++idip) {
      const double dip = -89.0 + 178.0 * idip / 6.0;  // -89 .. 89 in 7 steps
      cfg.dip_ref_rad = static_cast<T>(dip * kD2R);
      for (double inc : incs) {
        for (int itf = 0; itf < 24; ++itf) {
          for (int iazi = 0; iazi < 24; ++iazi) {
            const double tf = 15.0 * itf, azi = 15.0 * iazi;  // 0 .. 345
            Vec3<double> g, m;
            forward_model<double>(inc * kD2R, azi * kD2R, tf * kD2R, dip * kD2R, g, m);
            // The probe reads nT; the firmware divides by the reference B-total.
            const Vec3<double> m_nT = m * B;
            const Vec3<T> gt = g.cast<T>();
            const Vec3<T> mt = (m_nT / B).cast<T>();
            const Solution<T> s = solve_static<T>(gt, mt, cfg);
            const bool vertical = inc == 0.0 || inc == 180.0;
            // The flagged set is exactly the undefined cases: the axis exactly vertical.
            const std::uint32_t undef = s.flags & (kFlagAziUndefined | kFlagTfUndefined);
            if (vertical) {
              ++n_undefined;
              ASSERT_TRUE(s.flags & kFlagAziUndefined) << inc;
              if (inc == 0.0) {
                // Only α + φ is defined: the magnetic toolface carries it.
                ASSERT_EQ(s.tf_type, ToolfaceType::kMagnetic);
                ASSERT_FALSE(s.flags & kFlagTfUndefined);
                ASSERT_LT(ang_diff_deg(static_cast<double>(s.tf_rad) * kR2D, azi + tf), Tol<T>::deg);
              } else {
                ASSERT_TRUE(s.flags & kFlagTfUndefined);
              }
            } else if (inc < 5.0 && std::hypot(m.x(), m.y()) < 1e-7) {
              // Field along the tool axis: the magnetic toolface is undefined (azimuth is not).
              ++n_undefined;
              ASSERT_EQ(undef, kFlagTfUndefined) << inc << " " << azi << " " << dip;
            } else {
              ASSERT_EQ(undef, 0u) << "inc " << inc << " azi " << azi << " tf " << tf << " dip " << dip;
              ASSERT_EQ(s.flags, 0u) << "QC flag on a perfect vector, inc " << inc << " dip " << dip;
              max_azi = std::max(max_azi, ang_diff_deg(static_cast<double>(s.azi_rad) * kR2D, azi));
              const double want_tf =
                  s.tf_type == ToolfaceType::kGravity ? tf : std::atan2(-m.y(), m.x()) * kR2D;
              ASSERT_EQ(s.tf_type == ToolfaceType::kMagnetic, inc < 5.0);
              max_tf = std::max(max_tf, ang_diff_deg(static_cast<double>(s.tf_rad) * kR2D, want_tf));
              max_tf = std::max(max_tf, ang_diff_deg(static_cast<double>(s.gtf_rad) * kR2D, tf));
              ++n_checked;
            }
            max_inc = std::max(max_inc, std::fabs(static_cast<double>(s.inc_rad) * kR2D - inc));
            ASSERT_LT(std::fabs(static_cast<double>(s.dip_rad) * kR2D - dip), std::max(Tol<T>::deg, 1e-9));
            ASSERT_LT(std::fabs(static_cast<double>(s.gtotal_g) - 1.0), 1e-6);
            ASSERT_LT(std::fabs(static_cast<double>(s.btotal_rel) - 1.0), 1e-6);
          }
        }
      }
    }
  }
  std::printf("round trip %s: %ld poses, %ld undefined; max error inc %.3g deg, azi %.3g deg, tf %.3g deg\n",
              sizeof(T) == 8 ? "double" : "float", n_checked, n_undefined, max_inc, max_azi, max_tf);
  EXPECT_LE(max_inc, Tol<T>::deg);
  EXPECT_LE(max_azi, Tol<T>::deg);
  EXPECT_LE(max_tf, Tol<T>::deg);
  EXPECT_GT(n_checked, 100000);
}

TYPED_TEST(StaticSolutionTest, MtfTendsToAzimuthPlusToolfaceNearVertical) {
  using T = TypeParam;
  SolverConfig<T> cfg;
  for (double inc : {0.0, 1e-3, 0.01}) {
    Vec3<double> g, m;
    forward_model<double>(inc * kD2R, 100.0 * kD2R, 200.0 * kD2R, 60.0 * kD2R, g, m);
    const Solution<T> s = solve_static<T>(g.cast<T>(), m.cast<T>(), cfg);
    EXPECT_EQ(s.tf_type, ToolfaceType::kMagnetic);
    // MTF = α + φ + O(θ·tan ϑ); at 0.01° inclination and 60° dip within 0.02°.
    EXPECT_LT(ang_diff_deg(static_cast<double>(s.tf_rad) * kR2D, 300.0), 0.02 + Tol<T>::deg) << inc;
  }
}

TYPED_TEST(StaticSolutionTest, MtfThresholdIsConfigurable) {
  using T = TypeParam;
  SolverConfig<T> cfg;
  cfg.mtf_threshold_rad = static_cast<T>(3.0 * kD2R);
  Vec3<double> g, m;
  forward_model<double>(4.0 * kD2R, 10.0 * kD2R, 20.0 * kD2R, 60.0 * kD2R, g, m);
  EXPECT_EQ((solve_static<T>(g.cast<T>(), m.cast<T>(), cfg).tf_type), ToolfaceType::kGravity);
  cfg.mtf_threshold_rad = static_cast<T>(5.0 * kD2R);
  EXPECT_EQ((solve_static<T>(g.cast<T>(), m.cast<T>(), cfg).tf_type), ToolfaceType::kMagnetic);
}

TEST(StaticSolution, DomainErratumCase) {
  // θ=30°, φ=40°, α=60°, ϑ=70°: the derived inverse returns 60°, the thesis' printed formula 17.5°.
  Vec3<double> g, m;
  const double th = 30 * kD2R, ph = 40 * kD2R, al = 60 * kD2R, di = 70 * kD2R;
  forward_model<double>(th, al, ph, di, g, m);
  const Solution<double> s = solve_static<double>(g, m, SolverConfig<double>{});
  EXPECT_NEAR(s.azi_rad * kR2D, 60.0, 1e-12);
  EXPECT_NEAR(s.inc_rad * kR2D, 30.0, 1e-12);
  EXPECT_NEAR(s.tf_rad * kR2D, 40.0, 1e-12);
  const double printed = std::atan((-m.x() * std::sin(ph) - m.y() * std::cos(ph)) /
                                   ((-m.x() * std::cos(ph) + m.y() * std::sin(ph)) * std::sin(th) + m.z() * std::cos(th)));
  EXPECT_NEAR(printed * kR2D, 17.5, 0.05);
}

TEST(StaticSolution, ForwardModelMatchesDomainFormulas) {
  // DOMAIN.md §2's component formulas, written out, against the matrix product.
  const double th = 0.7, ph = 2.1, al = 4.0, di = -0.9;
  Vec3<double> g, m;
  forward_model<double>(th, al, ph, di, g, m);
  using std::cos;
  using std::sin;
  EXPECT_NEAR(g.x(), -cos(ph) * sin(th), 1e-15);
  EXPECT_NEAR(g.y(), sin(ph) * sin(th), 1e-15);
  EXPECT_NEAR(g.z(), cos(th), 1e-15);
  const Mat3<double> Ap = (Mat3<double>() << cos(ph), sin(ph), 0, -sin(ph), cos(ph), 0, 0, 0, 1).finished();
  const Mat3<double> At = (Mat3<double>() << cos(th), 0, -sin(th), 0, 1, 0, sin(th), 0, cos(th)).finished();
  const Mat3<double> Aa = (Mat3<double>() << cos(al), sin(al), 0, -sin(al), cos(al), 0, 0, 0, 1).finished();
  const Vec3<double> M0(cos(di), 0, sin(di));
  EXPECT_LT((Ap * At * Aa * M0 - m).norm(), 1e-15);
  EXPECT_LT((Ap * At * Vec3<double>(0, 0, 1) - g).norm(), 1e-15);
}

TYPED_TEST(StaticSolutionTest, DegenerateInputsAreFlaggedAndFinite) {
  using T = TypeParam;
  const SolverConfig<T> cfg;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  const Vec3<T> g_ok(T(-0.5), T(0.3), T(0.8));
  const Vec3<T> m_ok(T(0.4), T(-0.2), T(0.89));
  struct Case {
    const char* name;
    Vec3<T> g, m;
    std::uint32_t must;
  } const cases[] = {
      {"zero g", Vec3<T>::Zero(), m_ok, kFlagGInvalid | kFlagAziUndefined},
      {"zero m", g_ok, Vec3<T>::Zero(), kFlagMInvalid | kFlagAziUndefined},
      {"nan g", Vec3<T>(nan, T(0), T(1)), m_ok, kFlagGInvalid},
      {"inf m", g_ok, Vec3<T>(T(0), inf, T(0)), kFlagMInvalid},
      {"-inf g", Vec3<T>(T(0), T(0), -inf), m_ok, kFlagGInvalid},
      {"saturated g", Vec3<T>(T(5), T(0), T(1)), m_ok, kFlagGInvalid},
      {"saturated m", g_ok, Vec3<T>(T(0), T(-7), T(0)), kFlagMInvalid},
      {"huge g", Vec3<T>(std::numeric_limits<T>::max(), T(0), T(0)), m_ok, kFlagGInvalid},
      {"denormal g", Vec3<T>(std::numeric_limits<T>::denorm_min(), T(0), T(0)), m_ok, kFlagGInvalid},
      {"all nan", Vec3<T>(nan, nan, nan), Vec3<T>(nan, nan, nan), kFlagGInvalid | kFlagMInvalid},
      {"vertical up", Vec3<T>(T(0), T(0), T(1)), m_ok, kFlagAziUndefined},
      {"vertical down", Vec3<T>(T(0), T(0), T(-1)), m_ok, kFlagAziUndefined | kFlagTfUndefined},
      {"vertical field", g_ok, g_ok, kFlagAziUndefined},
  };
  for (const auto& c : cases) {
    const Solution<T> s = solve_static<T>(c.g, c.m, cfg);
    EXPECT_EQ(s.flags & c.must, c.must) << c.name;
    for (T v : {s.inc_rad, s.azi_rad, s.tf_rad, s.gtf_rad, s.mtf_rad, s.gtotal_g, s.btotal_rel, s.dip_rad})
      EXPECT_TRUE(std::isfinite(v)) << c.name;
    EXPECT_GE(s.azi_rad, T(0)) << c.name;
    EXPECT_LT(s.azi_rad, two_pi<T>()) << c.name;
    EXPECT_GE(s.tf_rad, T(0)) << c.name;
    EXPECT_LT(s.tf_rad, two_pi<T>()) << c.name;
  }
}

TEST(StaticSolution, VerticalFieldMakesAzimuthUndefined) {
  // m parallel to g: a field with |dip| = 90°, no horizontal component.
  Vec3<double> g, m;
  forward_model<double>(0.6, 1.0, 2.0, 90.0 * kD2R, g, m);
  SolverConfig<double> cfg;
  cfg.dip_ref_rad = 90.0 * kD2R;
  const Solution<double> s = solve_static<double>(g, m, cfg);
  EXPECT_TRUE(s.flags & kFlagAziUndefined);
  EXPECT_FALSE(s.flags & kFlagTfUndefined);
  EXPECT_EQ(s.azi_rad, 0.0);
  EXPECT_NEAR(s.inc_rad, 0.6, 1e-12);
}

TEST(StaticSolution, QualityFlagsAgainstTheReference) {
  SolverConfig<double> cfg;  // 1 g ± 0.003, B ± 300 nT of 50 000 (relative), dip 60° ± 0.25°
  Vec3<double> g, m;
  forward_model<double>(0.5, 1.0, 2.0, 60.0 * kD2R, g, m);
  EXPECT_EQ(solve_static<double>(g, m, cfg).flags, 0u);
  EXPECT_EQ(solve_static<double>(g * 1.0029, m, cfg).flags, 0u);
  EXPECT_EQ(solve_static<double>(g * 1.0031, m, cfg).flags, kFlagGTotal);
  EXPECT_EQ(solve_static<double>(g * 0.9969, m, cfg).flags, kFlagGTotal);
  EXPECT_EQ(solve_static<double>(g, m * (1.0 + 299.0 / 50000.0), cfg).flags, 0u);
  EXPECT_EQ(solve_static<double>(g, m * (1.0 + 301.0 / 50000.0), cfg).flags, kFlagBTotal);
  EXPECT_EQ(solve_static<double>(g, m * (1.0 - 301.0 / 50000.0), cfg).flags, kFlagBTotal);
  Vec3<double> g2, m2;
  forward_model<double>(0.5, 1.0, 2.0, 60.24 * kD2R, g2, m2);
  EXPECT_EQ(solve_static<double>(g2, m2, cfg).flags, 0u);
  forward_model<double>(0.5, 1.0, 2.0, 60.26 * kD2R, g2, m2);
  EXPECT_EQ(solve_static<double>(g2, m2, cfg).flags, kFlagDip);
  forward_model<double>(0.5, 1.0, 2.0, -60.0 * kD2R, g2, m2);  // southern hemisphere vs northern ref
  EXPECT_EQ(solve_static<double>(g2, m2, cfg).flags, kFlagDip);
  cfg.dip_tol_rad = 1.0 * kD2R;  // configurable
  forward_model<double>(0.5, 1.0, 2.0, 60.9 * kD2R, g2, m2);
  EXPECT_EQ(solve_static<double>(g2, m2, cfg).flags, 0u);
}

// both_toolfaces = false (the firmware's setting) skips the toolface that is not reported: every
// other output is the same, bit for bit, and the skipped one is 0. Poses on both sides of the MTF
// threshold (5°) and at vertical.
template <class T>
void check_only_the_reported_toolface() {
  SolverConfig<T> both, one;
  one.both_toolfaces = false;
  int n_mtf = 0, n_gtf = 0;
  for (double inc : {0.0, 1.0, 4.9, 5.1, 30.0, 89.0, 120.0}) {
    for (int itf = 0; itf < 8; ++itf) {
      const double tf = 3.0 + 47.0 * itf;
      Vec3<T> g, m;
      forward_model<T>(static_cast<T>(inc * kD2R), static_cast<T>(1.2), static_cast<T>(tf * kD2R),
                       static_cast<T>(60.0 * kD2R), g, m);
      const Solution<T> a = solve_static<T>(g, m, both), b = solve_static<T>(g, m, one);
      EXPECT_EQ(a.inc_rad, b.inc_rad);
      EXPECT_EQ(a.azi_rad, b.azi_rad);
      EXPECT_EQ(a.tf_rad, b.tf_rad);
      EXPECT_EQ(a.tf_type, b.tf_type);
      EXPECT_EQ(a.flags, b.flags);
      EXPECT_EQ(a.gtotal_g, b.gtotal_g);
      EXPECT_EQ(a.btotal_rel, b.btotal_rel);
      EXPECT_EQ(a.dip_rad, b.dip_rad);
      if (b.tf_type == ToolfaceType::kMagnetic) {
        ++n_mtf;
        EXPECT_EQ(b.mtf_rad, a.mtf_rad);
        EXPECT_EQ(b.gtf_rad, T(0));
      } else {
        ++n_gtf;
        EXPECT_EQ(b.gtf_rad, a.gtf_rad);
        EXPECT_EQ(b.mtf_rad, T(0));
        EXPECT_NE(a.mtf_rad, T(0));  // computed when both are wanted
      }
    }
  }
  EXPECT_GT(n_mtf, 10);
  EXPECT_GT(n_gtf, 10);
}

TYPED_TEST(StaticSolutionTest, OnlyTheReportedToolfaceWhenBothAreNotWanted) {
  check_only_the_reported_toolface<TypeParam>();
}

TEST(StaticSolution, OnlyTheReportedToolfaceInFixedPoint) { check_only_the_reported_toolface<fixed::Q32>(); }

TEST(StaticSolution, InputFlagsPassThrough) {
  Vec3<double> g, m;
  forward_model<double>(0.5, 1.0, 2.0, 60.0 * kD2R, g, m);
  const auto s = solve_static<double>(g, m, SolverConfig<double>{}, kFlagSaturated | kFlagLate);
  EXPECT_EQ(s.flags, kFlagSaturated | kFlagLate);
}

TEST(Scalar, WrapKeepsRangeForAnyInput) {
  for (double a : {-1e6, -7.0, -1e-300, 0.0, 3.0, 6.283185307179586, 6.2831853071795862, 1e6,
                   std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const double w = wrap_2pi(a);
    EXPECT_GE(w, 0.0) << a;
    EXPECT_LT(w, two_pi<double>()) << a;
  }
  EXPECT_NEAR(wrap_2pi(-0.5), two_pi<double>() - 0.5, 1e-15);
  EXPECT_NEAR(wrap_pi(4.0), 4.0 - two_pi<double>(), 1e-15);
}
