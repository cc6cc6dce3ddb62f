// Scalar helpers shared by every algorithm in algo/.
//
// The algorithms are templates on the scalar type T (double, float, and the fixed-point Q type of
// S4). They never call std:: math directly: they call the unqualified functions below, which reach
// the std:: overloads for built-in types and, by argument-dependent lookup, the overloads a custom
// scalar type defines in its own namespace. No #if on the scalar type anywhere in algo/.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "mwd/algo/float_math.hpp"

namespace mwd::algo {

template <class T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// A constant of type T from a double literal (exact for double, rounded for float/fixed).
template <class T>
constexpr T k(double v) {
  return static_cast<T>(v);
}

namespace detail {
using std::abs;
using std::atan2;
using std::cos;
using std::isfinite;
using std::sin;
using std::sqrt;
template <class T>
T do_sqrt(T v) { return sqrt(v); }
template <class T>
T do_atan2(T y, T x) { return atan2(y, x); }
template <class T>
T do_sin(T v) { return sin(v); }
template <class T>
T do_cos(T v) { return cos(v); }
// float: our own portable sin/cos/atan2 (float_math.hpp): faster on the M4F than libm, and the
// same bits on every target.
template <>
inline float do_atan2<float>(float y, float x) { return fmath::atan2(y, x); }
template <>
inline float do_sin<float>(float v) { return fmath::sin(v); }
template <>
inline float do_cos<float>(float v) { return fmath::cos(v); }
// sin and cos of one angle: as the two calls, unless the type has a fused one (float here; a
// custom scalar's own sincos(T, T&, T&) by ADL, which is preferred to this template).
template <class T>
void sincos(T v, T& s, T& c) {
  s = do_sin(v);
  c = do_cos(v);
}
inline void sincos(float v, float& s, float& c) { fmath::sincos(v, s, c); }
template <class T>
void do_sincos(T v, T& s, T& c) { sincos(v, s, c); }
// sin and cos where ~1e-9 is enough: floating point's own (the same bits as sincos_); a custom
// scalar's own sincos_fast(T, T&, T&) by ADL (fixed point: 32-bit words, fixed.hpp).
inline void sincos_fast(float v, float& s, float& c) { fmath::sincos(v, s, c); }
inline void sincos_fast(double v, double& s, double& c) { sincos(v, s, c); }
template <class T>
void do_sincos_fast(T v, T& s, T& c) { sincos_fast(v, s, c); }
// atan2 where ~1e-9 is enough: floating point's own (atan2_'s bits); fixed point's atan2_fast by ADL.
inline float atan2_fast(float y, float x) { return do_atan2<float>(y, x); }
inline double atan2_fast(double y, double x) { return do_atan2<double>(y, x); }
template <class T>
T do_atan2_fast(T y, T x) { return atan2_fast(y, x); }
// √ where ~1e-9 relative is enough: floating point's own (sqrt_'s bits); fixed point's sqrt_fast by ADL.
inline float sqrt_fast(float v) { return std::sqrt(v); }
inline double sqrt_fast(double v) { return std::sqrt(v); }
template <class T>
T do_sqrt_fast(T v) { return sqrt_fast(v); }
template <class T>
T do_abs(T v) { return abs(v); }
// Built-in floating point: √(x² + y²) as written (the magnitudes here cannot overflow or underflow,
// and std::hypot is several times slower); a custom scalar's own hypot is found by ADL.
inline float hypot(float x, float y) { return std::sqrt(x * x + y * y); }
inline double hypot(double x, double y) { return std::sqrt(x * x + y * y); }
template <class T>
T do_hypot(T x, T y) { return hypot(x, y); }
// √(x² + y²) > t: floating point compares hypot (the same bits as before); a custom scalar's own
// hypot_exceeds is found by ADL.
inline bool hypot_exceeds(float x, float y, float t) { return hypot(x, y) > t; }
inline bool hypot_exceeds(double x, double y, double t) { return hypot(x, y) > t; }
template <class T>
bool do_hypot_exceeds(T x, T y, T t) { return hypot_exceeds(x, y, t); }
template <class T>
bool do_isfinite(T v) { return isfinite(v); }
inline float recip(float v) { return 1.0f / v; }
inline double recip(double v) { return 1.0 / v; }
template <class T>
T do_recip(T v) { return recip(v); }
}  // namespace detail

template <class T>
T sqrt_(T v) { return detail::do_sqrt(v); }
template <class T>
T atan2_(T y, T x) { return detail::do_atan2(y, x); }
template <class T>
T sin_(T v) { return detail::do_sin(v); }
template <class T>
T cos_(T v) { return detail::do_cos(v); }
/// s = sin_(v), c = cos_(v), bit for bit; faster where the type computes both at once.
template <class T>
void sincos_(T v, T& s, T& c) { detail::do_sincos(v, s, c); }
/// sin and cos to ~1e-9 (fixed point: fixed::sincos_fast); floating point: sincos_, bit for bit.
template <class T>
void sincos_fast_(T v, T& s, T& c) { detail::do_sincos_fast(v, s, c); }
/// atan2 to ~1e-9 rad (fixed point: fixed::atan2_fast); floating point: atan2_, bit for bit.
template <class T>
T atan2_fast_(T y, T x) { return detail::do_atan2_fast(y, x); }
/// √ to ~2⁻³¹ relative (fixed point: fixed::sqrt_fast); floating point: sqrt_, bit for bit.
template <class T>
T sqrt_fast_(T v) { return detail::do_sqrt_fast(v); }
template <class T>
T abs_(T v) { return detail::do_abs(v); }
template <class T>
bool isfinite_(T v) { return detail::do_isfinite(v); }
/// √(x² + y²) without squaring in T: for fixed point the squares of small components (< 1e-5)
/// fall below the resolution, so sqrt_(x*x + y*y) would lose the whole value.
template <class T>
T hypot_(T x, T y) { return detail::do_hypot(x, y); }
/// hypot_(x, y) > t, where only the comparison is wanted: fixed point compares the exact 128-bit
/// sum of squares with t² (no square root: on the Cortex-M0 ~320 instructions against hypot's
/// ~560, scripts/mcu_profile.sh); floating point compares hypot_ itself.
template <class T>
bool hypot_exceeds_(T x, T y, T t) { return detail::do_hypot_exceeds(x, y, t); }

/// 1/v, for a reciprocal that is multiplied by next: floating point divides (1/v exactly rounded),
/// fixed point takes its own faster reciprocal, within 2⁻³⁰ relative (fixed.hpp recip: ~320
/// instructions on a Cortex-M0 against a Q31.32 division's ~1 000).
template <class T>
T recip_(T v) { return detail::do_recip(v); }
/// a/b: floating point divides; fixed point multiplies by recip_(b) (within 2⁻³⁰ relative).
template <class T>
T quot_(T a, T b) {
  static_assert(std::numeric_limits<T>::is_specialized, "include the scalar's header (fixed.hpp for Q32) first");
  if constexpr (std::numeric_limits<T>::is_exact) {
    return a * recip_(b);
  } else {
    return a / b;
  }
}

/// a/d and b/d: floating point divides; fixed point takes d's reciprocal once (recip_) and
/// multiplies.
template <class T>
void divide_both(T a, T b, T d, T& a_out, T& b_out) {
  static_assert(std::numeric_limits<T>::is_specialized, "include the scalar's header (fixed.hpp for Q32) first");
  if constexpr (std::numeric_limits<T>::is_exact) {
    const T inv = recip_(d);
    a_out = a * inv;
    b_out = b * inv;
  } else {
    a_out = a / d;
    b_out = b / d;
  }
}

template <class T>
bool all_finite(const Vec3<T>& v) {
  return isfinite_(v.x()) && isfinite_(v.y()) && isfinite_(v.z());
}

/// Constants as variable templates, so that they are computed at compile time for every scalar: a
/// k<T>() call inside an expression may run at run time (in Q31.32 that decodes the IEEE fields,
/// ~100 Cortex-M0 instructions). Hot code takes its constants the same way (a constexpr local).
template <class T>
inline constexpr T kPi = k<T>(3.14159265358979323846);
template <class T>
inline constexpr T kTwoPi = k<T>(6.28318530717958647693);
template <class T>
inline constexpr T kDegPerRad = k<T>(57.295779513082320876798);
template <class T>
inline constexpr T kRadPerDeg = k<T>(0.017453292519943295769);

template <class T>
constexpr T pi() { return kPi<T>; }
template <class T>
constexpr T two_pi() { return kTwoPi<T>; }

/// Wraps an angle in radians to [0, 2π).
template <class T>
T wrap_2pi(T a) {
  const T tp = two_pi<T>();
  // atan2 results lie in [-π, π]; one conditional add is enough for them, the loops cover the rest.
  int guard = 0;
  while (a < T(0) && guard++ < 64) a += tp;
  while (!(a < tp) && guard++ < 128) a -= tp;
  if (!(a < tp) || a < T(0)) a = T(0);  // non-finite or pathologically large input
  return a;
}

/// Wraps an angle in radians to [-π, π).
template <class T>
T wrap_pi(T a) {
  return wrap_2pi<T>(a + pi<T>()) - pi<T>();
}

template <class T>
T deg2rad(T deg) { return deg * kRadPerDeg<T>; }
template <class T>
T rad2deg(T rad) { return rad * kDegPerRad<T>; }

}  // namespace mwd::algo
