// Sensor calibration: the per-triad model, raw readings → calibrated readings, its exact inverse (for
// the simulator), and the value checks a calibration must pass before the probe uses it.
//
// Model, per triad (accelerometer in g, magnetometer in nT), see docs/calibration.md:
//   dt = clamp(temp, temp_min, temp_max) − temp_ref            (0 if the temperature is not valid)
//   u_i = (raw_i − bias_i(dt)) · scale_i(dt)                   i = x, y, z
//   calibrated = misalignment · u
// with bias_i and scale_i cubic polynomials in dt. Before that, if the calibration is ratiometric,
// both triads are rescaled by vsup_nominal / vsup: the sensors' outputs are proportional to their
// supply, so a reading taken at a low supply reads low by the same factor.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "mwd/algo/flags.hpp"
#include "mwd/algo/scalar.hpp"

namespace mwd::algo {

/// A cubic in the temperature offset dt = temp − temp_ref: c0 + c1·dt + c2·dt² + c3·dt³.
template <class T>
struct TempPoly {
  std::array<T, 4> c{};

  /// Evaluates the polynomial at dt (Horner). Fixed point starts from the highest non-zero
  /// coefficient: a linear calibration then costs one product, not three (measured on the M0:
  /// 1.7 k a frame less for 12), with the same bits (0·dt + c is c). With an FPU the full Horner
  /// is cheaper than the tests (+40 a frame on the M4F).
  T eval(T dt) const {
    if constexpr (std::numeric_limits<T>::is_exact) {
      if (c[3] == T(0)) return c[2] == T(0) ? c[1] * dt + c[0] : (c[2] * dt + c[1]) * dt + c[0];
    }
    return ((c[3] * dt + c[2]) * dt + c[1]) * dt + c[0];
  }

  /// The constant polynomial c0.
  static TempPoly constant(T c0) { return TempPoly{{c0, T(0), T(0), T(0)}}; }
};

namespace detail {
template <class T>
std::array<TempPoly<T>, 3> unit_polys() {
  const TempPoly<T> one = TempPoly<T>::constant(k<T>(1.0));
  return {one, one, one};
}
}  // namespace detail

/// One triad's calibration: calibrated = misalignment · ((raw − bias(dt)) ∘ scale(dt)).
/// bias in the triad's unit (g or nT); scale and misalignment dimensionless.
/// Default-constructed: the identity (zero bias, unit scale, identity misalignment).
template <class T>
struct TriadCal {
  std::array<TempPoly<T>, 3> bias{};
  std::array<TempPoly<T>, 3> scale = detail::unit_polys<T>();
  Mat3<T> misalignment = Mat3<T>::Identity();
};

namespace detail {
template <class U, class T>
TempPoly<U> cast_poly(const TempPoly<T>& p) {
  return TempPoly<U>{{static_cast<U>(p.c[0]), static_cast<U>(p.c[1]), static_cast<U>(p.c[2]), static_cast<U>(p.c[3])}};
}

template <class U, class T>
TriadCal<U> cast_triad(const TriadCal<T>& t) {
  TriadCal<U> r;
  for (std::size_t i = 0; i < 3; ++i) {
    r.bias[i] = cast_poly<U>(t.bias[i]);
    r.scale[i] = cast_poly<U>(t.scale[i]);
  }
  r.misalignment = t.misalignment.template cast<U>();
  return r;
}
}  // namespace detail

/// The probe's calibration (what the flash blob and the JSON file hold).
/// Default-constructed: the identity calibration.
template <class T>
struct Calibration {
  TriadCal<T> accel;       ///< bias in g
  TriadCal<T> mag;         ///< bias in nT
  T temp_ref_c = T(25);    ///< temperature the polynomials are referred to
  T temp_min_c = T(-20);   ///< calibrated range: outside it the polynomials are held at the end
  T temp_max_c = T(175);
  bool ratiometric = true;  ///< rescale both triads by vsup_nominal / vsup
  T vsup_nominal_v = T(24);
  std::uint32_t serial = 0;  ///< probe serial number the calibration belongs to

  static Calibration identity() { return Calibration{}; }

  template <class U>
  Calibration<U> cast() const {
    Calibration<U> r;
    r.accel = detail::cast_triad<U>(accel);
    r.mag = detail::cast_triad<U>(mag);
    r.temp_ref_c = static_cast<U>(temp_ref_c);
    r.temp_min_c = static_cast<U>(temp_min_c);
    r.temp_max_c = static_cast<U>(temp_max_c);
    r.ratiometric = ratiometric;
    r.vsup_nominal_v = static_cast<U>(vsup_nominal_v);
    r.serial = serial;
    return r;
  }
};

/// Determinant of a 3×3 matrix.
template <class T>
T det3(const Mat3<T>& a) {
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}

/// Inverse of a 3×3 matrix (adjugate / determinant); false, `inv` untouched, if it is singular.
template <class T>
bool inverse3(const Mat3<T>& a, Mat3<T>& inv) {
  const T det = det3(a);
  if (!(det != T(0)) || !isfinite_(det)) return false;
  Mat3<T> adj;
  adj(0, 0) = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
  adj(0, 1) = a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2);
  adj(0, 2) = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  adj(1, 0) = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2);
  adj(1, 1) = a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0);
  adj(1, 2) = a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2);
  adj(2, 0) = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  adj(2, 1) = a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1);
  adj(2, 2) = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  inv = adj / det;
  return true;
}

namespace detail {
/// Applies one triad's model at dt; a non-finite result becomes the zero vector (flagged invalid by
/// the solver), so that finite readings never turn into NaN.
template <class T>
void apply_triad(const TriadCal<T>& c, T dt, Vec3<T>& v) {
  Vec3<T> u;
  for (int i = 0; i < 3; ++i) {
    const auto a = static_cast<std::size_t>(i);
    u(i) = (v(i) - c.bias[a].eval(dt)) * c.scale[a].eval(dt);
  }
  if constexpr (std::numeric_limits<T>::is_exact) {
    // Fixed point: the product written out, in Eigen's order (each row left to right, so the
    // same bits even where a sum saturates); measured on the M0: 650 a frame less than Eigen's.
    const Mat3<T>& a = c.misalignment;
    v = Vec3<T>(a(0, 0) * u(0) + a(0, 1) * u(1) + a(0, 2) * u(2),  //
                a(1, 0) * u(0) + a(1, 1) * u(1) + a(1, 2) * u(2),  //
                a(2, 0) * u(0) + a(2, 1) * u(1) + a(2, 2) * u(2));
  } else {
    v = c.misalignment * u;
  }
  if (!all_finite(v)) v = Vec3<T>::Zero();
}
}  // namespace detail

/// Raw readings → calibrated readings, in place. g in g, m in nT, temp_c in °C, vsup_v in V.
///
/// 1. Ratiometric: if cal.ratiometric, vsup_valid, and vsup_v > 0.25 · vsup_nominal_v (> 0), both
///    triads are multiplied by vsup_nominal_v / vsup_v. Otherwise no supply correction.
/// 2. Bias and scale at the temperature: the polynomials are evaluated at dt = temp_c − temp_ref_c;
///    if !temp_valid, at dt = 0 (temp_ref_c). A temperature outside [temp_min_c, temp_max_c] is
///    clamped to that range and kFlagTempRange is returned; a non-finite temperature claimed valid
///    is evaluated at temp_ref_c and also returns kFlagTempRange.
/// 3. Misalignment.
/// Returns 0 or kFlagTempRange. A triad whose result is not finite comes out as the zero vector.
template <class T>
std::uint32_t apply_calibration(const Calibration<T>& cal, Vec3<T>& g, Vec3<T>& m, T temp_c, bool temp_valid,
                                T vsup_v, bool vsup_valid) {
  std::uint32_t flags = 0;

  constexpr T kMinSupply = k<T>(0.25);  // a compile-time constant (scalar.hpp kPi)
  if (cal.ratiometric && vsup_valid && isfinite_(vsup_v) && cal.vsup_nominal_v > T(0) &&
      vsup_v > kMinSupply * cal.vsup_nominal_v) {
    const T r = quot_(cal.vsup_nominal_v, vsup_v);  // fixed point: × a reciprocal
    g *= r;
    m *= r;
  }

  T dt = T(0);
  if (temp_valid) {
    if (!isfinite_(temp_c)) {
      flags |= kFlagTempRange;
    } else {
      T t = temp_c;
      if (t < cal.temp_min_c) {
        t = cal.temp_min_c;
        flags |= kFlagTempRange;
      } else if (t > cal.temp_max_c) {
        t = cal.temp_max_c;
        flags |= kFlagTempRange;
      }
      dt = t - cal.temp_ref_c;
    }
  }

  detail::apply_triad(cal.accel, dt, g);
  detail::apply_triad(cal.mag, dt, m);
  return flags;
}

/// The exact inverse of one triad's model at the temperature offset dt: the raw reading that
/// calibrates to `calibrated` (no supply scaling: a simulator multiplies the result by
/// vsup / vsup_nominal itself for a ratiometric probe). The misalignment must be invertible and the
/// scales non-zero (true of every calibration that passes check_calibration); otherwise `raw` is the
/// zero vector.
template <class T>
void raw_from_true(const TriadCal<T>& c, const Vec3<T>& calibrated, T dt, Vec3<T>& raw) {
  raw = Vec3<T>::Zero();
  Mat3<T> inv;
  if (!inverse3(c.misalignment, inv)) return;
  const Vec3<T> u = inv * calibrated;
  Vec3<T> r;
  for (int i = 0; i < 3; ++i) {
    const auto ax = static_cast<std::size_t>(i);
    const T s = c.scale[ax].eval(dt);
    if (!(s != T(0))) return;
    r(i) = u(i) / s + c.bias[ax].eval(dt);
  }
  raw = r;
}

/// What check_calibration found wrong: the JSON key path of the offending field (`key`, then
/// `[row]` and `[col]` when they are ≥ 0) and a description. ok() when nothing is wrong.
struct CalibrationIssue {
  const char* key = nullptr;
  int row = -1;
  int col = -1;
  const char* what = nullptr;
  std::int32_t temp_tenths = 0;  ///< where a polynomial leaves its range, in 0.1 °C (when at_temp)
  bool at_temp = false;
  bool ok() const { return key == nullptr; }
};

/// The largest magnitude check_calibration accepts in any number of a calibration. No real one
/// comes near (biases are below 1e5 nT and 50 g, temperatures within ±1000 °C), and every value
/// within it is held exactly enough by every scalar: Q31.32 ends at ±2.1e9, so a finite float
/// beyond that would sit at the fixed-point probe's rail.
inline constexpr double kCalibMaxAbs = 1e6;

/// Plausible values of a calibration over its temperature range [temp_min_c, temp_max_c] (docs/
/// input-handling.md): every scale polynomial within [0.5, 2] (the nominal scale is 1), every
/// accelerometer bias within ±1 g and magnetometer bias within ±1e5 nT (beyond, the bias is larger
/// than gravity or twice the earth's field: no working sensor), every misalignment element off the
/// diagonal within ±0.1 (5.7°) and on it within ±[0.8, 1.25]. The polynomials are evaluated at
/// kCalibTempSamples evenly spaced temperatures, both ends included.
inline constexpr double kCalibScaleMin = 0.5;
inline constexpr double kCalibScaleMax = 2.0;
inline constexpr double kCalibAccelBiasMaxG = 1.0;
inline constexpr double kCalibMagBiasMaxNT = 1e5;
inline constexpr double kCalibMisalignOffMax = 0.1;
inline constexpr double kCalibMisalignDiagMin = 0.8;
inline constexpr double kCalibMisalignDiagMax = 1.25;
/// The Cortex-M0 image checks at fewer temperatures (MWD_CALIB_TEMP_SAMPLES, board.cmake): in soft
/// double 66 of them cost ~2 M instructions at every boot, past the watchdog's first window. The
/// host tools that write a blob check at all 66, so a blob they wrote passes on the probe too.
#if defined(MWD_CALIB_TEMP_SAMPLES)
inline constexpr int kCalibTempSamples = MWD_CALIB_TEMP_SAMPLES;
#else
inline constexpr int kCalibTempSamples = 66;
#endif
static_assert(kCalibTempSamples >= 2, "both ends of the temperature range are checked");

/// det3 of a float matrix in double arithmetic, every product, difference and sum rounded to float:
/// det3<float>'s value, bit for bit, without float arithmetic. A product of two floats is exact in
/// double, and a double sum or difference of two floats rounded to float is the float operation's
/// correctly rounded result (53 ≥ 2·24 + 2 bits: rounding twice is innocuous).
namespace detail {
/// v, through an empty asm: GCC knows the theorem below and would turn (float)(double op double),
/// or a comparison of two widened floats, back into the float operation (on the M0 a soft-float
/// call, the very code this is meant to keep out; on the host the test would compare float with
/// float).
inline double opaque_double(double v) {
#if defined(__GNUC__) && defined(__arm__)
  __asm__("" : "+r"(v));
#elif defined(__GNUC__)
  __asm__("" : "+m"(v));
#endif
  return v;
}
}  // namespace detail

inline double det3_float_in_double(const Mat3<float>& a) {
  auto f = [](double v) { return static_cast<double>(static_cast<float>(detail::opaque_double(v))); };
  auto e = [&a](int i, int j) { return static_cast<double>(a(i, j)); };
  const double m0 = f(f(e(1, 1) * e(2, 2)) - f(e(1, 2) * e(2, 1)));
  const double m1 = f(f(e(1, 0) * e(2, 2)) - f(e(1, 2) * e(2, 0)));
  const double m2 = f(f(e(1, 0) * e(2, 1)) - f(e(1, 1) * e(2, 0)));
  return f(f(f(e(0, 0) * m0) - f(e(0, 1) * m1)) + f(e(0, 2) * m2));
}

namespace detail {
/// The arithmetic of the value checks: T's own. With MWD_CALIB_CHECK_IN_DOUBLE (the Cortex-M0: no
/// float unit, and double is in its image anyway) a float calibration is checked in double with
/// float's results: every float is a double, so each comparison decides as in float, and the
/// determinant is det3_float_in_double. The same decisions, and no soft-float arithmetic in the
/// image (2 KiB of flash; docs/directional-mcu.md).
template <class T>
struct CheckArith {
  using V = T;
  static V of(T v) { return v; }
  static V det(const Mat3<T>& a) { return det3(a); }
};
#if defined(MWD_CALIB_CHECK_IN_DOUBLE)
template <>
struct CheckArith<float> {
  using V = double;
  static V of(float v) { return opaque_double(static_cast<double>(v)); }
  static V det(const Mat3<float>& a) { return det3_float_in_double(a); }
};
#endif

/// Empty if v is finite and within ±kCalibMaxAbs; else what is wrong with it.
template <class T>
const char* calib_number_issue(const T& v) {
  using V = typename CheckArith<T>::V;
  const V x = CheckArith<T>::of(v);
  if (!isfinite_(x)) return "not a finite number";
  if (!(abs_(x) <= k<V>(kCalibMaxAbs))) return "magnitude beyond 1e6 (no calibration is that large)";
  return nullptr;
}

template <class T>
CalibrationIssue check_triad_finite(const TriadCal<T>& t, const char* bias_key, const char* scale_key,
                                    const char* mis_key) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) {
      const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
      if (const char* w = calib_number_issue(t.bias[a].c[b])) return {bias_key, i, j, w};
      if (const char* w = calib_number_issue(t.scale[a].c[b])) return {scale_key, i, j, w};
    }
    for (int j = 0; j < 3; ++j) {
      if (const char* w = calib_number_issue(t.misalignment(i, j))) return {mis_key, i, j, w};
    }
  }
  return {};
}

template <class T>
CalibrationIssue check_triad_values(const TriadCal<T>& t, const char* scale_key, const char* mis_key) {
  using A = CheckArith<T>;
  using V = typename A::V;
  for (int i = 0; i < 3; ++i) {
    const V c0 = A::of(t.scale[static_cast<std::size_t>(i)].c[0]);
    if (!(c0 >= A::of(k<T>(0.5)) && c0 <= A::of(k<T>(2.0))))
      return {scale_key, i, 0, "scale must be within [0.5, 2]"};
  }
  const V d = abs_(A::det(t.misalignment));
  if (!(d >= A::of(k<T>(0.8)) && d <= A::of(k<T>(1.25))))
    return {mis_key, -1, -1, "|determinant| must be within [0.8, 1.25]"};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const V m = abs_(A::of(t.misalignment(i, j)));
      if (i != j && !(m <= A::of(k<T>(kCalibMisalignOffMax))))
        return {mis_key, i, j, "off-diagonal element beyond +-0.1 (a misalignment is a small rotation)"};
      if (i == j && !(m >= A::of(k<T>(kCalibMisalignDiagMin)) && m <= A::of(k<T>(kCalibMisalignDiagMax))))
        return {mis_key, i, j, "diagonal element must be within +-[0.8, 1.25]"};
    }
  }
  return {};
}

/// The first of n evenly spaced temperatures in [lo, hi] (both ends included) where the polynomial
/// p(temp − ref) leaves [vmin, vmax], as an issue naming the culprit coefficient: c0 if it alone is
/// outside, else the one of c1..c3 whose term is the largest there; ok() if it stays within. T's
/// check arithmetic throughout (a fixed-point rail is outside).
template <class T>
CalibrationIssue check_poly_range(const TempPoly<T>& p, T ref, T lo, T hi, T vmin, T vmax, const char* key, int row,
                                  const char* what) {
  using A = CheckArith<T>;
  using V = typename A::V;
  const V c[4] = {A::of(p.c[0]), A::of(p.c[1]), A::of(p.c[2]), A::of(p.c[3])};
  const V step = (A::of(hi) - A::of(lo)) * A::of(k<T>(1.0 / (kCalibTempSamples - 1)));
  const V min = A::of(vmin), max = A::of(vmax);
  for (int n = 0; n < kCalibTempSamples; ++n) {
    const V temp = n == kCalibTempSamples - 1 ? A::of(hi) : A::of(lo) + step * static_cast<V>(n);
    const V x = temp - A::of(ref);
    const V v = ((c[3] * x + c[2]) * x + c[1]) * x + c[0];
    if (v >= min && v <= max) continue;
    const V terms[4] = {abs_(c[0]), abs_(c[1] * x), abs_(c[2] * x * x), abs_(c[3] * x * x * x)};
    int big = c[0] >= min && c[0] <= max ? 1 : 0;
    for (int j = big + 1; big > 0 && j < 4; ++j)
      if (terms[j] > terms[big]) big = j;
    CalibrationIssue r{key, row, big, what};
    const V tenths = temp * static_cast<V>(10);  // |temp| ≤ 1e6: fits in 32 bits; rounded to nearest
    const V half = A::of(k<T>(0.5));
    r.temp_tenths = static_cast<std::int32_t>(static_cast<int>(tenths + (tenths < static_cast<V>(0) ? -half : half)));
    r.at_temp = true;
    return r;
  }
  return {};
}

/// Every bias and scale polynomial of a triad within its plausible range over [lo, hi].
template <class T>
CalibrationIssue check_triad_ranges(const TriadCal<T>& t, T ref, T lo, T hi, T bias_max, const char* bias_key,
                                    const char* scale_key, const char* bias_what) {
  for (int i = 0; i < 3; ++i) {
    const auto a = static_cast<std::size_t>(i);
    CalibrationIssue r = check_poly_range(t.scale[a], ref, lo, hi, k<T>(kCalibScaleMin), k<T>(kCalibScaleMax),
                                          scale_key, i, "scale leaves [0.5, 2]");
    if (!r.ok()) return r;
    r = check_poly_range(t.bias[a], ref, lo, hi, -bias_max, bias_max, bias_key, i, bias_what);
    if (!r.ok()) return r;
  }
  return {};
}
}  // namespace detail

/// The checks a calibration must pass before the probe uses it (a blob failing them is kBadValue):
/// every number finite and within ±kCalibMaxAbs; every scale c0 within [0.5, 2];
/// |det(misalignment)| within [0.8, 1.25]; temp_min_c < temp_max_c; vsup_nominal_v > 0; then the
/// plausible ranges above (kCalibScaleMin ...), the polynomials over [temp_min_c, temp_max_c].
template <class T>
CalibrationIssue check_calibration(const Calibration<T>& c) {
  if (const char* w = detail::calib_number_issue(c.temp_ref_c)) return {"temp_ref_c", -1, -1, w};
  if (const char* w = detail::calib_number_issue(c.temp_min_c)) return {"temp_min_c", -1, -1, w};
  if (const char* w = detail::calib_number_issue(c.temp_max_c)) return {"temp_max_c", -1, -1, w};
  if (const char* w = detail::calib_number_issue(c.vsup_nominal_v)) return {"vsup_nominal_v", -1, -1, w};
  CalibrationIssue r = detail::check_triad_finite(c.accel, "accel.bias_g", "accel.scale", "accel.misalignment");
  if (!r.ok()) return r;
  r = detail::check_triad_finite(c.mag, "mag.bias_nT", "mag.scale", "mag.misalignment");
  if (!r.ok()) return r;
  using A = detail::CheckArith<T>;
  if (!(A::of(c.temp_min_c) < A::of(c.temp_max_c)))
    return {"temp_max_c", -1, -1, "must be greater than temp_min_c"};
  if (!(A::of(c.vsup_nominal_v) > A::of(T(0)))) return {"vsup_nominal_v", -1, -1, "must be > 0"};
  r = detail::check_triad_values(c.accel, "accel.scale", "accel.misalignment");
  if (!r.ok()) return r;
  r = detail::check_triad_values(c.mag, "mag.scale", "mag.misalignment");
  if (!r.ok()) return r;
  r = detail::check_triad_ranges(c.accel, c.temp_ref_c, c.temp_min_c, c.temp_max_c, k<T>(kCalibAccelBiasMaxG),
                                 "accel.bias_g", "accel.scale", "bias leaves +-1 g");
  if (!r.ok()) return r;
  return detail::check_triad_ranges(c.mag, c.temp_ref_c, c.temp_min_c, c.temp_max_c, k<T>(kCalibMagBiasMaxNT),
                                    "mag.bias_nT", "mag.scale", "bias leaves +-1e5 nT");
}

}  // namespace mwd::algo
