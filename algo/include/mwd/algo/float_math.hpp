// sin, cos and atan2 for float, written out in float operations only (no libm).
//
// Why: (1) speed on the Cortex-M4F, whose FPU has no transcendental instructions: newlib's sinf
// and atan2f cost ~100–200 instructions each, these ~25–40; (2) the same result bits on every
// IEEE-754 target: each step is one correctly rounded float operation in a fixed order (the build
// does not contract a*b+c into fused multiply-adds: ISO C++ mode), so the MCU image and the host
// build compute identical floats from identical inputs (tests/mcu compares them).
//
// Accuracy against double (tests/unit/test_float_math.cpp measures it): sin/cos within 2 ulp of
// the correctly rounded value for |x| ≤ 1e4 (three-part Cody–Waite reduction by π/2 and the
// minimax polynomials of Cephes' sinf/cosf on [−π/4, π/4]); atan2 within 3e-7 rad (1.3 ulp of π) (Cephes'
// atanf reduction to |t| ≤ tan(π/8) and its polynomial, then the quadrant). Beyond |x| = 1e4 the
// reduction falls back to std::sin/std::cos (never reached by the pipeline: its angles are
// wrapped phases and small rotations).
#pragma once

#include <cmath>

namespace mwd::algo::fmath {

namespace detail {
// π/2 in three parts: the first two have trailing zero bits, so k·part is exact for |k| < 2^12.
inline constexpr float kPio2Hi = 1.5703125f;
inline constexpr float kPio2Mid = 4.83751296997070312500e-04f;
inline constexpr float kPio2Lo = 7.54978995489188216e-08f;
inline constexpr float kTwoOverPi = 0.636619772367581343f;

inline float sin_poly(float r) {  // r ∈ [−π/4, π/4]
  const float z = r * r;
  return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
}
inline float cos_poly(float r) {
  const float z = r * r;
  return ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z - 0.5f * z + 1.0f;
}
/// x = k·π/2 + r; returns r and the quadrant k mod 4.
inline float reduce(float x, int& quadrant) {
  const float t = x * kTwoOverPi;
  const int k = static_cast<int>(t < 0 ? t - 0.5f : t + 0.5f);  // nearest; |t| < 6400 here
  const float kf = static_cast<float>(k);
  quadrant = k & 3;
  return ((x - kf * kPio2Hi) - kf * kPio2Mid) - kf * kPio2Lo;
}
}  // namespace detail

inline float sin(float x) {
  if (!(x >= -1e4f && x <= 1e4f)) return std::sin(x);  // NaN, inf, huge
  int q = 0;
  const float r = detail::reduce(x, q);
  switch (q) {
    case 0: return detail::sin_poly(r);
    case 1: return detail::cos_poly(r);
    case 2: return -detail::sin_poly(r);
    default: return -detail::cos_poly(r);
  }
}

inline float cos(float x) {
  if (!(x >= -1e4f && x <= 1e4f)) return std::cos(x);
  int q = 0;
  const float r = detail::reduce(x, q);
  switch (q) {
    case 0: return detail::cos_poly(r);
    case 1: return -detail::sin_poly(r);
    case 2: return -detail::cos_poly(r);
    default: return detail::sin_poly(r);
  }
}

/// sin and cos at once: one reduction; exactly the bits of sin(x) and cos(x).
inline void sincos(float x, float& s, float& c) {
  if (!(x >= -1e4f && x <= 1e4f)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  int q = 0;
  const float r = detail::reduce(x, q);
  const float ps = detail::sin_poly(r), pc = detail::cos_poly(r);
  switch (q) {
    case 0: s = ps; c = pc; break;
    case 1: s = pc; c = -ps; break;
    case 2: s = -ps; c = -pc; break;
    default: s = -pc; c = ps; break;
  }
}

inline float atan2(float y, float x) {
  if (x != x || y != y) return x + y;  // NaN in, NaN out
  const float ax = x < 0 ? -x : x, ay = y < 0 ? -y : y;
  if (ax - ax != 0.0f || ay - ay != 0.0f) return std::atan2(y, x);  // infinities: as libm
  if (ay == 0.0f && ax == 0.0f) return std::atan2(y, x);            // signed zeros: as libm
  // a = atan(min/max) ∈ [0, π/4], by Cephes' atanf reduction.
  const bool swap = ay > ax;
  const float t = swap ? ax / ay : ay / ax;  // ∈ [0, 1]
  float base = 0.0f, u = t;
  if (t > 0.4142135623730950f) {  // tan(π/8)
    base = 0.7853981633974483f;   // π/4
    u = (t - 1.0f) / (t + 1.0f);
  }
  const float z = u * u;
  float a = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f) * z * u + u;
  a = base + a;
  if (swap) a = 1.5707963267948966f - a;
  if (x < 0) a = 3.1415926535897932f - a;
  return std::signbit(y) ? -a : a;
}

}  // namespace mwd::algo::fmath
