// Dynamic-error correction for a multiplexed ADC: the thesis' method (`seed`) and our phase-track
// resampler (`resample`), which refers every channel of a frame to one instant.
//
// The model (DOMAIN.md §3). Under torsion about the tool axis only the toolface φ(t) moves. Write
// the transverse part of each triad as a complex number, Z = −x + i·y. From the forward model
// (DOMAIN.md §2):
//     Zg(t) = sin θ · e^{iφ(t)}
//     Zm(t) = [sin ϑ sin θ − cos ϑ cos α cos θ − i cos ϑ sin α] · e^{iφ(t)}
// so both transverse vectors are constant phasors turned by the same e^{iφ(t)}, while gz and mz
// stay put. A channel converted at t_c sees Z(t_c) = Z(t*)·e^{iδc}, δc = φ(t_c) − φ(t*): the
// "artificial non-orthogonality" μ of the thesis is δ of the second channel of a pair.
//
// De-rotating a pair exactly. With Z* = u + i v the transverse vector at the reference instant t*:
//     x(t_x) = −Re(Z* e^{iδx}) = −(u cos δx − v sin δx)
//     y(t_y) =  Im(Z* e^{iδy}) =   u sin δy + v cos δy
// a 2×2 linear system in (u, v) with determinant cos(δx − δy); then x* = −u, y* = v. To first
// order this is x* = x − δx·y, y* = y + δy·x, the thesis' m̃x = mx − kx μ my, m̃y = my + ky μ mx with
// kx = δx/μ, ky = δy/μ (docs/dynamic-correction.md relates that to the printed 6 and 8).
//
// Everything here is templated on the scalar, fixed-size, allocation-free; times are int64 ns.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/fixed.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/algo/scalar.hpp"
#include "mwd/algo/static_solution.hpp"

namespace mwd::algo {

/// One frame as the correction methods see it: g in g, m in units of the reference B-total, and
/// the conversion instant of each of gx, gy, gz, mx, my, mz.
template <class T>
struct TimedFrame {
  Vec3<T> g = Vec3<T>::Zero(), m = Vec3<T>::Zero();
  std::array<std::int64_t, 6> t_ns{};  ///< gx gy gz mx my mz
  std::int64_t t_ref_ns = 0;           ///< the instant the result should refer to (the gx instant)
  std::uint32_t flags = 0;
  std::uint32_t seq = 0;
  bool usable = true;  ///< all six sensor channels present and finite
};

/// A frame's vectors referred to one instant, ready for the static solution.
template <class T>
struct CorrectedFrame {
  Vec3<T> g = Vec3<T>::Zero(), m = Vec3<T>::Zero();
  std::int64_t t_ref_ns = 0;
  std::uint32_t flags = 0;
  std::uint32_t seq = 0;
};

/// A frame passed on as it was measured (no correction applied).
template <class T>
CorrectedFrame<T> uncorrected(const TimedFrame<T>& f) {
  CorrectedFrame<T> c;
  c.g = f.g;
  c.m = f.m;
  c.t_ref_ns = f.t_ref_ns;
  c.flags = f.flags;
  c.seq = f.seq;
  return c;
}

/// The in-order output of a correction method: a fixed ring of N ready frames. A method never
/// holds more than N ready frames between two pops (the pipeline drains after every push); were
/// it to, the oldest would be dropped. Indices wrap by comparison, not by a free-running counter
/// modulo N: N need not be a power of two (the remainder was a library division on the M0), and
/// nothing goes out of order when a counter would pass 2³².
template <class T, unsigned N>
class FrameQueue {
 public:
  void push(const CorrectedFrame<T>& c) {
    buf_[tail_] = c;
    tail_ = next(tail_);
    if (size_ < N) {
      ++size_;
    } else {
      head_ = tail_;  // full: the oldest was overwritten
    }
  }
  bool pop(CorrectedFrame<T>& out) {
    if (size_ == 0) return false;
    out = buf_[head_];
    head_ = next(head_);
    --size_;
    return true;
  }

 private:
  static unsigned next(unsigned i) { return i + 1 == N ? 0 : i + 1; }
  CorrectedFrame<T> buf_[N]{};
  unsigned head_ = 0, tail_ = 0, size_ = 0;
};

/// A time difference in ns as seconds, as T (differences are small, so fixed point copes).
template <class T>
T seconds_of_ns(std::int64_t d_ns) {
  return static_cast<T>(static_cast<double>(d_ns) * 1e-9);
}

/// float: without the double detour, which a single-precision FPU (Cortex-M4F) does in software
/// (~130 instructions a call); differences within ±1 s go through int32 → float (exact to 2^24 ns,
/// i.e. 17 ms, then rounded to 24 bits: 6e-8 relative, far below the timestamps' own accuracy).
template <>
inline float seconds_of_ns<float>(std::int64_t d) {
  // −1e9 < d < 1e9 as one unsigned comparison (wraps, no signed overflow).
  if (static_cast<std::uint64_t>(d) + 999999999u <= 1999999998u)
    return static_cast<float>(static_cast<std::int32_t>(d)) * 1e-9f;
  return static_cast<float>(static_cast<double>(d) * 1e-9);
}

/// Q31.32: without the double detour, which a core without an FPU does in software (on the
/// Cortex-M0 about 250 instructions: int64 → double, a product, double → Q31.32). For |d| < 2³¹ ns
/// the raw value d·2³²/10⁹ = 4d + d·0.294967296 is formed in integers, the fraction as
/// (|d|·K + 2³¹) >> 32 with K = round(0.294967296·2³²): within 0.15 LSB of the exact product before
/// the rounding (so it is the correctly rounded value except within 0.15 LSB of a tie; 1 LSB is
/// 2.3e-10 s). Wider differences take the double path.
template <>
inline Q32 seconds_of_ns<Q32>(std::int64_t d) {
  if (static_cast<std::uint64_t>(d) + 2147483647u <= 4294967294u) {  // |d| < 2³¹, as one compare
    const std::uint32_t m = static_cast<std::uint32_t>(d < 0 ? -d : d);
    constexpr std::uint32_t kFrac = 1266874890u;  // round(0.294967296 · 2³²) (0.29 below it: 1266874889.71)
    const std::uint64_t frac = (fixed::detail::mul32x32(m, kFrac) + 0x80000000u) >> 32;
    const auto raw = static_cast<std::int64_t>((static_cast<std::uint64_t>(m) << 2) + frac);
    return Q32::from_raw(d < 0 ? -raw : raw);
  }
  return static_cast<Q32>(static_cast<double>(d) * 1e-9);
}

/// Seconds between two instants, as T.
template <class T>
T seconds(std::int64_t t1_ns, std::int64_t t0_ns) {
  return seconds_of_ns<T>(t1_ns - t0_ns);
}

/// Exact de-rotation of one triad's transverse pair to the reference instant; returns false when
/// the pair is degenerate (|cos(δx − δy)| small: the body turned by nearly 90° between them).
template <class T>
bool derotate_pair(T x, T y, T dx, T dy, T& x_ref, T& y_ref) {
  T cx, sx, cy, sy;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_fast_ writes them
  constexpr T kMinDet = k<T>(0.5);  // a compile-time constant (scalar.hpp kPi)
  if constexpr (std::numeric_limits<T>::is_exact) {
    // δx is 0 where x is the reference conversion (gx, the frame's t_ref): then x is already at
    // the reference instant and only y turns, y_ref = (y + sin δy·x)/cos δy (the system below with
    // sin 0 = 0, cos 0 = 1; one sincos, one quotient and one product instead of a sincos more
    // and four products; ~600 Cortex-M0 instructions).
    if (dx == T(0)) {
      sincos_fast_(dy, sy, cy);
      x_ref = x;
      if (abs_(cy) < kMinDet) {
        y_ref = y;
        return false;
      }
      y_ref = quot_(y + sy * x, cy);
      return true;
    }
    sincos_fast_(dx, sx, cx);
  } else {
    sincos_fast_(dx, sx, cx);  // floating point: sincos_
  }
  sincos_fast_(dy, sy, cy);  // to ~1e-9 in fixed point (~1e-7°)
  const T det = cx * cy + sx * sy;  // cos(δx − δy)
  if (abs_(det) < kMinDet) {
    x_ref = x;
    y_ref = y;
    return false;
  }
  // [cx −sx; sy cy]·[u; v] = [−x; y]
  T u, v;  // NOLINT(cppcoreguidelines-pro-type-member-init): divide_both writes them
  divide_both(-x * cy + sx * y, cx * y + sy * x, det, u, v);
  x_ref = -u;
  y_ref = v;
  return true;
}

// ---------------------------------------------------------------------------------------------
// The thesis' method (DOMAIN.md §4), for any poll sequence.
// ---------------------------------------------------------------------------------------------

template <class T>
struct SeedConfig {
  T gtotal_ref = k<T>(1.0);   ///< |g| the verification aims at (g)
  T btotal_ref = k<T>(1.0);   ///< |m| the verification aims at (× reference B-total)
  /// |gx·gy| / |g|² below this: the rough μ is singular (toolface near 0/90/180/270°); not applied.
  T singular_gxgy = k<T>(0.02);
  T max_mu_rad = k<T>(0.5);   ///< a rough μ beyond this is not a small rotation: not applied
};

/// Minimises |target − |f(μ)|| by stepping μ up or down from μ0 and halving the step (the thesis'
/// "verification"). f returns |v|² for a given μ.
template <class T, class NormSq>
T verify_by_stepping(T mu0, T target, NormSq&& norm_sq) {
  auto cost = [&](T mu) { return abs_(target - sqrt_(norm_sq(mu))); };
  T mu = mu0, best = cost(mu0);
  T h = abs_(mu0) * k<T>(0.1);
  if (h < k<T>(1e-5)) h = k<T>(1e-5);
  for (int it = 0; it < 64 && h > k<T>(1e-8); ++it) {
    const T up = cost(mu + h), dn = cost(mu - h);
    if (up < best && !(dn < up)) {
      mu += h;
      best = up;
    } else if (dn < best) {
      mu -= h;
      best = dn;
    } else {
      h *= k<T>(0.5);
    }
  }
  return mu;
}

template <class T>
CorrectedFrame<T> correct_seed(const TimedFrame<T>& f, const SeedConfig<T>& cfg) {
  CorrectedFrame<T> out;
  out.g = f.g;
  out.m = f.m;
  out.t_ref_ns = f.t_ns[0];
  out.flags = f.flags;
  out.seq = f.seq;
  if (!f.usable) return out;
  const T gx = f.g.x(), gy = f.g.y(), gz = f.g.z();
  const T dt_gy = seconds<T>(f.t_ns[1], f.t_ns[0]);
  if (!(dt_gy > T(0))) return out;  // gx and gy at one instant: nothing to correct
  const T s = gx * gx + gy * gy + gz * gz;
  const T gxgy = gx * gy;
  if (abs_(gxgy) < cfg.singular_gxgy * s) {
    out.flags |= kFlagCorrection;
    return out;
  }
  // 1. Rough μ from the accelerometer norm: gy = gy0 − μ·gx ⇒ |g|² ≈ g_ref² − 2μ·gx·gy.
  const T mu0 = (cfg.gtotal_ref * cfg.gtotal_ref - s) / (k<T>(2.0) * gxgy);
  if (!(abs_(mu0) < cfg.max_mu_rad)) {
    out.flags |= kFlagCorrection;
    return out;
  }
  // 2. Verification: step μ until |g_ref − |g̃|| is least, g̃y = gy + μ·gx.
  const T mu = verify_by_stepping<T>(mu0, cfg.gtotal_ref, [&](T m_) {
    const T y = gy + m_ * gx;
    return gx * gx + y * y + gz * gz;
  });
  out.g.y() = gy + mu * gx;
  // 3. Magnetometer de-rotation with the multiples of μ that the slot timing gives:
  //    k_c = (t_c − t_gx) / (t_gy − t_gx)  (constant rate between the instants).
  const T kx = seconds<T>(f.t_ns[3], f.t_ns[0]) / dt_gy;
  const T ky = seconds<T>(f.t_ns[4], f.t_ns[0]) / dt_gy;
  const T mx = f.m.x(), my = f.m.y(), mz = f.m.z();
  // 4. Verification against the reference B-total: vary μ for the magnetometer.
  const T mu_m = verify_by_stepping<T>(mu, cfg.btotal_ref, [&](T m_) {
    const T x = mx - kx * m_ * my, y = my + ky * m_ * mx;
    return x * x + y * y + mz * mz;
  });
  out.m.x() = mx - kx * mu_m * my;
  out.m.y() = my + ky * mu_m * mx;
  return out;
}

// ---------------------------------------------------------------------------------------------
// The phase-track resampler: every channel of a frame referred to the frame's gx instant.
//
// It tracks φ at each frame's reference instant, fits a cubic φ(t) through four neighbouring
// frames (n−2 .. n+1, with the real timestamps), takes δc = P(t_c) − P(t*) for every conversion of
// frame n and de-rotates both pairs exactly. The phases themselves come from the corrected frames,
// so frames n and n+1 are corrected, re-fitted and corrected again (three passes). Latency: one
// frame. Memory: four frames.
// ---------------------------------------------------------------------------------------------

template <class T>
class PhaseResampler {
 public:
  static constexpr int kWindow = 4;  ///< frames n−2, n−1, n, n+1
  static constexpr int kNewtonSteps = 4;

  /// Feeds a frame. Ready frames (in order, at most two per call) are taken with pop().
  void push(const TimedFrame<T>& f) {
    if (!f.usable) {
      // It cannot take part in the phase track: emit what is held, pass it through, start over.
      emit_held();
      queue(uncorrected(f));
      count_ = 0;
      return;
    }
    add(f);
    if (count_ >= 2) {
      refine();
      queue(correct_frame(count_ - 2));
    }
  }

  /// End of data: the held frame comes out (corrected by extrapolation of the fit).
  void finish() {
    emit_held();
    count_ = 0;
  }

  bool pop(CorrectedFrame<T>& out) { return out_.pop(out); }

 private:
  static constexpr unsigned kQueue = 4;

  struct Slot {
    TimedFrame<T> f;
    T rho = T(0);   ///< raw (skewed) phase, unwrapped relative to the window's oldest frame
    T corr = T(0);  ///< corrected − raw phase, from the last correction pass
    bool use_m = false;
    T phase() const { return rho + corr; }
  };

  void queue(const CorrectedFrame<T>& c) { out_.push(c); }

  void emit_held() {
    if (count_ == 0) return;
    if (count_ == 1) {
      CorrectedFrame<T> c = uncorrected(frames_[0].f);
      c.flags |= kFlagCorrection;  // a lone frame: no rotation rate to correct with
      queue(c);
    } else {
      queue(correct_frame(count_ - 1));
    }
  }

  /// Phase of a transverse vector (Z = −x + i·y): gravity when the tool is off vertical enough,
  /// else the magnetic one (they turn together; only increments matter).
  static T raw_phase(const Vec3<T>& g, const Vec3<T>& m, bool use_m) {
    return use_m ? atan2_(m.y(), -m.x()) : atan2_(g.y(), -g.x());
  }

  void add(const TimedFrame<T>& f) {
    Slot s;
    s.f = f;
    // Below ~2.9° inclination the gravity phase is too weak: use the magnetic one. With hysteresis
    // (2.6°..3.2°), so noise near the threshold does not flip the source (and restart the track)
    // frame after frame.
    const T gxy2 = f.g.x() * f.g.x() + f.g.y() * f.g.y();
    const bool was_m = count_ > 0 && frames_[count_ - 1].use_m;
    s.use_m = gxy2 < (was_m ? k<T>(0.0031160) : k<T>(0.0020578));  // sin²(3.2°), sin²(2.6°)
    if (count_ > 0 && frames_[count_ - 1].use_m != s.use_m) count_ = 0;  // never mix phase sources
    if (count_ == kWindow) {
      for (int i = 1; i < kWindow; ++i) frames_[i - 1] = frames_[i];
      --count_;
      const T base = frames_[0].rho;  // re-base: keeps the unwrapped phases small
      for (int i = 0; i < count_; ++i) frames_[i].rho -= base;
    }
    if (count_ > 0) {
      const Slot& p = frames_[count_ - 1];
      // Unwrap against the increment the previous two frames predict (fast rotation may turn
      // the tool by more than π between frames).
      T pred = T(0);
      if (count_ >= 2) {
        const Slot& pp = frames_[count_ - 2];
        const T dt_prev = seconds<T>(p.f.t_ref_ns, pp.f.t_ref_ns);
        if (dt_prev > T(0)) pred = (p.phase() - pp.phase()) * (seconds<T>(f.t_ref_ns, p.f.t_ref_ns) / dt_prev);
      }
      const T d = raw_phase(f.g, f.m, s.use_m) - raw_phase(p.f.g, p.f.m, s.use_m);
      s.rho = p.rho + pred + wrap_pi(d - pred);
    }
    frames_[count_++] = s;
  }

  /// The phase fit (Lagrange through the window's frames, degree count−1 ≤ 3) as
  /// P(t) − P(t_ref).
  T delta(std::int64_t t_ns, std::int64_t t_ref_ns) const {
    const int n = count_;
    T tau[kWindow], ph[kWindow];
    for (int i = 0; i < n; ++i) {
      tau[i] = seconds<T>(frames_[i].f.t_ref_ns, t_ref_ns);
      ph[i] = frames_[i].phase();
    }
    auto eval = [&](T at) {
      T sum = T(0);
      for (int i = 0; i < n; ++i) {
        T w = T(1);
        for (int j = 0; j < n; ++j)
          if (j != i) w *= (at - tau[j]) / (tau[i] - tau[j]);
        sum += w * ph[i];
      }
      return sum;
    };
    return eval(seconds<T>(t_ns, t_ref_ns)) - eval(T(0));
  }

  CorrectedFrame<T> correct_frame(int i) const {
    const TimedFrame<T>& f = frames_[i].f;
    CorrectedFrame<T> c = uncorrected(f);
    const std::int64_t tr = f.t_ref_ns;
    bool ok = derotate_pair<T>(f.g.x(), f.g.y(), delta(f.t_ns[0], tr), delta(f.t_ns[1], tr), c.g.x(), c.g.y());
    ok = derotate_pair<T>(f.m.x(), f.m.y(), delta(f.t_ns[3], tr), delta(f.t_ns[4], tr), c.m.x(), c.m.y()) && ok;
    if (!ok) c.flags |= kFlagCorrection;
    return c;
  }

  /// Corrected phase of frame i with the current fit, unwrapped like its raw phase.
  T corrected_phase(int i) const {
    // Only the pair that carries the phase needs de-rotating here.
    const Slot& s = frames_[i];
    const TimedFrame<T>& f = s.f;
    const std::size_t ix = s.use_m ? 3u : 0u;
    const Vec3<T>& v = s.use_m ? f.m : f.g;
    T x = v.x(), y = v.y();
    (void)derotate_pair<T>(v.x(), v.y(), delta(f.t_ns[ix], f.t_ref_ns), delta(f.t_ns[ix + 1], f.t_ref_ns), x, y);
    return s.rho + wrap_pi(atan2_(y, -x) - atan2_(v.y(), -v.x()));
  }

  /// The phases of the last two frames (n, n+1) must be the phases of their own corrected
  /// vectors: p = F(p), F nonlinear and, at the extrapolated end of the fit, strongly coupled
  /// (|∂F/∂p| can exceed 1, so plain iteration need not converge). Newton's method with a
  /// finite-difference Jacobian solves the 2×2 fixed point in a few steps.
  void refine() {
    const int a = count_ - 2, b = count_ - 1;
    const T h = k<T>(1e-4);
    for (int it = 0; it < kNewtonSteps; ++it) {
      const T pa = frames_[a].phase(), pb = frames_[b].phase();
      const T ra = corrected_phase(a) - pa, rb = corrected_phase(b) - pb;
      frames_[a].corr += h;
      const T ra_a = corrected_phase(a) - (pa + h), rb_a = corrected_phase(b) - pb;
      frames_[a].corr -= h;
      frames_[b].corr += h;
      const T ra_b = corrected_phase(a) - pa, rb_b = corrected_phase(b) - (pb + h);
      frames_[b].corr -= h;
      const T j00 = (ra_a - ra) / h, j01 = (ra_b - ra) / h, j10 = (rb_a - rb) / h, j11 = (rb_b - rb) / h;
      const T det = j00 * j11 - j01 * j10;
      if (!(abs_(det) > k<T>(1e-6))) {
        // Degenerate: fall back to one plain fixed-point step.
        frames_[a].corr += ra;
        frames_[b].corr += rb;
        continue;
      }
      T da = -(j11 * ra - j01 * rb) / det, db = -(-j10 * ra + j00 * rb) / det;
      // Clamp a step to ~29°: the skew itself is at most a few tens of degrees (fast rotation with
      // long slots), a larger step means the linearisation is not to be trusted.
      const T lim = k<T>(0.5);
      da = da > lim ? lim : (da < -lim ? -lim : da);
      db = db > lim ? lim : (db < -lim ? -lim : db);
      frames_[a].corr += da;
      frames_[b].corr += db;
    }
  }

  Slot frames_[kWindow]{};
  int count_ = 0;
  FrameQueue<T, kQueue> out_{};
};

}  // namespace mwd::algo
