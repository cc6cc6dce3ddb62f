// The static solution: forward model and inverse of DOMAIN.md §2, with quality control.
//
// Frames and units
//   Tool frame Rk: z along the tool axis (down-hole), x/y across it. Base frame R0: z down, x to
//   magnetic north. Gravity in R0 is (0,0,1) g; the Earth field is B·(cos ϑ, 0, sin ϑ), ϑ = dip
//   (positive below horizontal).
//   g: accelerometer triad in g. m: magnetometer triad in units of the reference B-total (the
//   firmware divides nT by the reference B-total before calling; this keeps every scalar type,
//   including fixed point, at magnitudes near 1).
//   Angles in radians: inclination θ in [0, π], azimuth α and toolface φ in [0, 2π).
//
// Forward model:  g = Aφ Aθ G0,  m = Aφ Aθ Aα M0, with
//   Aφ = [[cφ, sφ, 0], [−sφ, cφ, 0], [0, 0, 1]], Aθ = [[cθ, 0, −sθ], [0, 1, 0], [sθ, 0, cθ]].
// Inverse (derived from the forward model by undoing Aφ then Aθ; not the thesis' printed formula,
//   which is wrong, see DOMAIN.md §2):
//   φ = atan2(gy, −gx), θ = atan2(√(gx²+gy²), gz),
//   α = atan2(−(mx sφ + my cφ), (mx cφ − my sφ) cθ + mz sθ).
// Near vertical (θ < mtf_threshold) the reported toolface is the magnetic toolface
//   MTF = atan2(−my, mx) (→ α + φ as θ → 0); above it, the gravity toolface GTF = φ.
#pragma once

#include <cstdint>

#include "mwd/algo/flags.hpp"
#include "mwd/algo/scalar.hpp"

namespace mwd::algo {

enum class ToolfaceType : std::uint8_t { kGravity = 0, kMagnetic = 1 };

inline const char* to_string(ToolfaceType t) { return t == ToolfaceType::kGravity ? "GTF" : "MTF"; }

/// Configuration of the static solution and its QC. All angles in radians.
template <class T>
struct SolverConfig {
  T mtf_threshold_rad = deg2rad(k<T>(5.0));  ///< below this inclination the toolface is MTF
  T gtotal_ref_g = k<T>(1.0);                ///< local gravity
  T dip_ref_rad = deg2rad(k<T>(60.0));       ///< reference magnetic dip
  T gtotal_tol_g = k<T>(0.003);              ///< |G-total − ref| allowed
  T btotal_tol_rel = k<T>(300.0 / 50000.0);  ///< |B-total − ref| / ref allowed (300 nT of 50 000 nT)
  T dip_tol_rad = deg2rad(k<T>(0.25));       ///< |dip − ref| allowed
  T g_full_scale_g = k<T>(4.0);              ///< any |g component| beyond this: invalid
  T m_full_scale_rel = k<T>(4.0);            ///< any |m component| beyond this (× ref B): invalid
  T min_norm = k<T>(1e-3);                   ///< a vector shorter than this (g, or × ref B) is invalid
  /// Horizontal component of a vector, relative to its length, below which a direction is undefined
  /// (1e-7: the axis within 6e-6° of vertical).
  T min_horizontal_rel = k<T>(1e-7);
  /// Both toolfaces (gtf_rad and mtf_rad) in every solution. False: only the reported one (the
  /// other is 0; one atan2 less a frame, ~1 000 Cortex-M0 instructions): the firmware's setting.
  bool both_toolfaces = true;
};

template <class T>
struct Solution {
  T inc_rad = T(0);
  T azi_rad = T(0);
  T tf_rad = T(0);  ///< the reported toolface: GTF or MTF, per tf_type
  ToolfaceType tf_type = ToolfaceType::kGravity;
  T gtf_rad = T(0);
  T mtf_rad = T(0);
  T gtotal_g = T(0);
  T btotal_rel = T(0);  ///< |m| in units of the reference B-total
  T dip_rad = T(0);
  std::uint32_t flags = 0;
};

/// Sensor readings an ideal probe sees in the pose (θ, α, φ) in a field of dip ϑ; m in units of B.
template <class T>
void forward_model(T inc_rad, T azi_rad, T tf_rad, T dip_rad, Vec3<T>& g, Vec3<T>& m) {
  const T st = sin_(inc_rad), ct = cos_(inc_rad);
  const T sp = sin_(tf_rad), cp = cos_(tf_rad);
  const T sa = sin_(azi_rad), ca = cos_(azi_rad);
  const T sd = sin_(dip_rad), cd = cos_(dip_rad);
  g = Vec3<T>(-cp * st, sp * st, ct);
  m = Vec3<T>(-sd * cp * st + cd * (ca * ct * cp - sp * sa),  //
              sd * sp * st - cd * (ca * ct * sp + cp * sa),   //
              cd * ca * st + sd * ct);
}

namespace detail {
template <class T>
bool vector_ok(const Vec3<T>& v, T full_scale, T min_norm, T& norm) {
  norm = T(0);
  if (!all_finite(v)) return false;
  if (abs_(v.x()) > full_scale || abs_(v.y()) > full_scale || abs_(v.z()) > full_scale) return false;
  norm = sqrt_fast_(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  return norm >= min_norm;
}
}  // namespace detail

/// The static inverse with QC. `input_flags` (firmware-side flags) are passed into the result.
/// Never returns a non-finite number: undefined quantities are 0 and flagged.
template <class T>
Solution<T> solve_static(const Vec3<T>& g, const Vec3<T>& m, const SolverConfig<T>& cfg,
                         std::uint32_t input_flags = 0) {
  Solution<T> s;
  s.flags = input_flags;
  T gn, mn;  // NOLINT(cppcoreguidelines-pro-type-member-init): vector_ok writes them
  const bool g_ok = detail::vector_ok(g, cfg.g_full_scale_g, cfg.min_norm, gn);
  const bool m_ok = detail::vector_ok(m, cfg.m_full_scale_rel, cfg.min_norm, mn);
  if (!g_ok) s.flags |= kFlagGInvalid | kFlagAziUndefined;
  if (!m_ok) s.flags |= kFlagMInvalid | kFlagAziUndefined;

  bool gtf_defined = false;
  T sp = T(0), cp = T(1), st = T(0), ct = T(1);
  if (g_ok) {
    const T gxy = hypot_(g.x(), g.y());
    s.gtotal_g = gn;
    s.inc_rad = atan2_fast_(gxy, g.z());
    // Fixed point: each norm's reciprocal once (divide_both: two divisions instead of four).
    // (Scaling the azimuth's terms by gxy·gn instead, with no division at all, loses 0.05° near
    // vertical in fixed point: the products of small values keep only their absolute resolution.)
    divide_both(gxy, g.z(), gn, st, ct);
    if (gxy > cfg.min_horizontal_rel * gn) {
      gtf_defined = true;
      divide_both(g.y(), -g.x(), gxy, sp, cp);
      if (cfg.both_toolfaces || !(s.inc_rad < cfg.mtf_threshold_rad)) s.gtf_rad = wrap_2pi(atan2_fast_(g.y(), -g.x()));
    } else {
      s.flags |= kFlagAziUndefined;
    }
    if (abs_(s.gtotal_g - cfg.gtotal_ref_g) > cfg.gtotal_tol_g) s.flags |= kFlagGTotal;
  }

  bool mtf_defined = false;
  if (m_ok) {
    s.btotal_rel = mn;
    if (hypot_exceeds_(m.x(), m.y(), cfg.min_horizontal_rel * mn)) {
      mtf_defined = true;
      // Not reported above the threshold (tf_type below): computed only if both are wanted.
      if (cfg.both_toolfaces || !g_ok || s.inc_rad < cfg.mtf_threshold_rad) s.mtf_rad = wrap_2pi(atan2_fast_(-m.y(), m.x()));
    }
    if (abs_(mn - T(1)) > cfg.btotal_tol_rel) s.flags |= kFlagBTotal;
  }

  if (g_ok && m_ok) {
    // Dip from g·m and |g×m|: well conditioned over the whole range, unlike asin.
    const T dot = g.x() * m.x() + g.y() * m.y() + g.z() * m.z();
    const T cx = g.y() * m.z() - g.z() * m.y();
    const T cy = g.z() * m.x() - g.x() * m.z();
    const T cz = g.x() * m.y() - g.y() * m.x();
    s.dip_rad = atan2_fast_(dot, sqrt_fast_(cx * cx + cy * cy + cz * cz));
    if (abs_(s.dip_rad - cfg.dip_ref_rad) > cfg.dip_tol_rad) s.flags |= kFlagDip;
    if (gtf_defined) {
      const T num = -(m.x() * sp + m.y() * cp);
      const T den = (m.x() * cp - m.y() * sp) * ct + m.z() * st;
      // Horizontal field component seen by the tool: zero only for a vertical field (|dip| = 90°).
      if (hypot_exceeds_(num, den, cfg.min_horizontal_rel * mn)) {
        s.azi_rad = wrap_2pi(atan2_fast_(num, den));
      } else {
        s.flags |= kFlagAziUndefined;
      }
    }
  }

  const bool use_mtf = g_ok && s.inc_rad < cfg.mtf_threshold_rad;
  s.tf_type = use_mtf ? ToolfaceType::kMagnetic : ToolfaceType::kGravity;
  const bool tf_defined = use_mtf ? mtf_defined : gtf_defined;
  s.tf_rad = use_mtf ? s.mtf_rad : s.gtf_rad;
  if (!tf_defined) {
    s.tf_rad = T(0);
    s.flags |= kFlagTfUndefined;
  }
  if (s.flags & kFlagAziUndefined) s.azi_rad = T(0);

  // Belt and braces: nothing non-finite leaves the solver.
  // cppcheck-suppress constVariable ; false positive: the elements are const pointers, written through
  T* const outs[] = {&s.inc_rad, &s.azi_rad, &s.tf_rad, &s.gtf_rad, &s.mtf_rad, &s.gtotal_g, &s.btotal_rel, &s.dip_rad};
  for (T* o : outs) {
    if (!isfinite_(*o)) {
      *o = T(0);
      s.flags |= kFlagGInvalid;
    }
  }
  return s;
}

}  // namespace mwd::algo
