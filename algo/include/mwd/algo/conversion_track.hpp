// Conversion tracker (`track`): the toolface φ(t) fitted to every transverse conversion at its
// own instant, then each frame's pairs de-rotated to its gx instant.
//
// Why. PhaseResampler (dynamic.hpp) takes one phase per frame and interpolates a cubic through four
// frames; with sensor noise the interpolated rate is noisy and, at fast torsion, the cubic's model
// error is large (one sample per frame). Here each of gx, gy, mx, my is a measurement of φ at its
// own conversion instant t_c (DOMAIN.md §3, dynamic.hpp's header):
//     Zp(t) = a·e^{iφ(t)},   Zs(t) = S·e^{iφ(t)},    Z = −x + i·y
// with p the primary triad (gravity; the magnetometer below ~2.9° inclination, where the gravity
// phase is weak), s the secondary one, a > 0 real (it fixes the phase origin) and S complex; both
// nearly constant. So
//     px = −a cos φ,  py = a sin φ,  sx = −(Sr cos φ − Si sin φ),  sy = Sr sin φ + Si cos φ.
//
// The estimator. For the target frame n, the conversions of frames n−kBack .. n+kAhead (n−3..n+2;
// gx gy mx my of each: 4 per frame) are fitted by weighted Gauss–Newton with
//     φ(t) = Σ_k c_k s^k,  s = (t − t*) / T,  t* = frame n's t_ref, T = the window's half span,
// of degree kDegree, jointly with (a, Sr, Si). The weights are 1/σ² of the channel (the noise of
// one conversion; only the ratio σp/σs matters). (a, Sr, Si) carry a prior: the running mean of
// their values in the corrected frames (cumulative, then exponential over kAmpFrames frames), with
// the information of that many frames; at a track start it is empty and the fit finds them
// alone. Gauss–Newton is warm-started from the previous window's polynomial (the newest frame
// from its own raw phase and the previous fit's rate); a cold start (after a restart) starts from
// the frames' raw phases and their finite-difference rates, with more iterations. Then
// δc = P(s_c) − P(0) for frame n's conversions and both pairs are de-rotated exactly with
// derotate_pair (gz, mz untouched; the output format is that of PhaseResampler).
//
// Latency: kAhead = 2 frames. Memory: kBack + 1 + kAhead = 6 frames. Work per frame (the 6-frame
// window, 24 conversions): kIterations = 2 Gauss–Newton iterations (a third only when the second
// still moved a phase by > kStepTol; always running three changed nothing measurable in
// mwd-bench dynamic, one alone lost the track at 5 ms slots), each 24 sin + 24 cos,
// normal equations from moments (the Hankel structure of the polynomial block) and one 9×9
// Cholesky solve (kDegree + 4 unknowns; LDLᵀ in fixed point); then 8 sin/cos for the de-rotation
// and 1 atan2 for the newest frame's raw phase: 104 sin/cos + 1 atan2 (a cold start:
// at most kColdIterations = 6, from kColdMinIterations = 2 on until a step is below kStepTol).
// The window and degree were chosen by measurement (mwd-bench dynamic): a degree above the
// number of frames − 1 follows the noise of the pairs inside a frame; a shorter window or a lower
// degree leaves model error at 5 Hz torsion. Lag 1 (n−4..n+1, degree 5) reached 1.26× the
// simultaneous-sampling toolface RMS at sine 45° 5 Hz, 2 ms slots; lag 2 stays below 1.1×.
//
// Incremental mode (TrackConfig::incremental, the pipeline's `auto`): once warm, each conversion
// is linearised once about the previous fit into a phase measurement with a weight, and a frame's
// polynomial is the linear least-squares fit to the window's measurements (fit_incremental);
// 4 sin/cos per frame for the new conversions instead of 24 per iteration. A full window of kept
// measurements is fitted lean where the secondary triad's share of the information is small: the
// primary pair's well-conditioned conversions only (kLeanSens2, kSecondaryShare; about 8 of 24;
// docs/dynamic-correction.md). Such a lean window of six frames whose pairs all carry weight is
// not fitted by least squares but interpolated (fit_nodes): each frame's pair is one node, its
// weighted mean phase at its weighted mean instant less the pair's spread times half the
// curvature, and the degree-5 polynomial runs through the six nodes (Newton's divided
// differences; the node differences' reciprocals are kept per pairing, 5 new ones a frame): the
// same fit to first order in the slot between a pair's conversions, without the moment sums and
// the 6×6 solve. The new conversions
// lie beyond the previous window: their prediction is the previous fit's second-order Taylor
// polynomial at its last conversion (eval_prev), not the whole polynomial extrapolated. Cold starts
// and mispredictions (kRelinRad) take the Gauss–Newton path above. docs/dynamic-correction.md.
//
// Unusable frames pass through uncorrected and restart the track (like PhaseResampler); a change
// of the primary triad restarts it too and clears the amplitude prior. A degenerate or non-finite
// fit gives the frame uncorrected with kFlagCorrection; nothing non-finite is ever emitted.
//
// Templated on the scalar; fixed-size arrays, no heap, no exceptions, no I/O.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include "mwd/algo/dynamic.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/algo/scalar.hpp"

// Full unrolling of the small fixed-size loops (Cholesky, Horner) where the compiler optimises for
// speed (GCC; -Os builds keep them rolled).
#if defined(__GNUC__) && !defined(__clang__) && !defined(__OPTIMIZE_SIZE__)
#define MWD_TRACK_UNROLL _Pragma("GCC unroll 12")
// One copy of each unrolled solver (it is called from two places; flash matters on the MCUs).
#define MWD_TRACK_NOINLINE __attribute__((noinline))
#else
#define MWD_TRACK_UNROLL
#define MWD_TRACK_NOINLINE
#endif

namespace mwd::algo {

/// Noise of one conversion (1σ) per triad, in the units of TimedFrame (g; × reference B-total).
/// Only their ratio matters (it weights the magnetometer conversions against the accelerometer).
template <class T>
struct TrackConfig {
  T sigma_g = k<T>(1e-4);         ///< accelerometer, g (ISCWSA-size white noise)
  T sigma_m = k<T>(30.0 / 50000.0);  ///< magnetometer, × B-total (30 nT of 50 000 nT)
  T gtotal_ref = k<T>(1.0);          ///< G-total (g), for the cold-start prior on |Zg|
  /// Incremental mode (method `auto`): each conversion is linearised once, when it arrives,
  /// about the previous fit's phase, into a phase measurement with a weight; a warm frame's fit
  /// is then a linear least-squares fit of the polynomial to the stored measurements (no
  /// sin/cos per conversion and iteration). Cold starts and frames whose newest conversions
  /// disagree with the prediction (more than kRelinRad) take the full Gauss–Newton path.
  bool incremental = false;
};

template <class T>
class ConversionTracker {
 public:
  static constexpr int kBack = 3;    ///< frames before the target in the window
  static constexpr int kAhead = 2;   ///< frames after it: the latency, frames
  static constexpr int kDegree = 5;  ///< polynomial degree of φ(t) (lower for short windows)
  static constexpr int kIterations = 2;  ///< warm start; one more if the last step > kStepTol
  static constexpr double kStepTol = 1e-5;  ///< rad
  /// Incremental mode: a well-conditioned new conversion this far (rad) from the prediction
  /// sends the frame through the full Gauss–Newton fit (the linearisation is second order, so its
  /// error at this distance is ~δ³/6 ≈ 2e-5 rad; docs/dynamic-correction.md).
  static constexpr double kRelinRad = 0.05;
  /// Incremental mode, a lean window: a primary conversion whose sensitivity² hφ² is below this
  /// fraction of |a|² (|sin| or |cos| of its phase below ½) is left out of the fit (it carries
  /// ~10 % of the information, and its step d/hφ with the second-order term is the noisiest);
  /// in every window, a conversion above it that lies more than kRelinRad off the prediction
  /// sends the frame to Gauss–Newton.
  static constexpr double kLeanSens2 = 0.25;
  /// Incremental mode: the secondary triad's conversions enter the fit only where their share of
  /// the phase information, (σp/σs)²·|S|² against |a|², is above this.
  static constexpr double kSecondaryShare = 0.1;
  static constexpr int kColdIterations = 6;
  static constexpr int kColdMinIterations = 2;  ///< a cold start's iterations before it may stop early
  /// Incremental mode, a frame sent to Gauss–Newton by a misprediction: the iterations (one more
  /// if the last step > kStepTol, as for kIterations). Measured (mwd-bench dynamic): against
  /// kIterations, every figure for slots ≤ 2 ms within 4e-5 relative, at 5 ms within 0.8 %.
  static constexpr int kMissIterations = 1;
  static constexpr int kAmpFrames = 16;  ///< memory of the amplitude prior, frames
  static constexpr int kColdPrior = 4;   ///< weight (frames) of the axial-channel prior on a at a start
  // The same in T, computed at compile time (scalar.hpp kPi).
  static constexpr T kStepTolT = k<T>(kStepTol);
  static constexpr T kRidgeRel = k<T>(1e-9);   ///< the ridge: trace-relative part
  static constexpr T kRidgeAbs = k<T>(1e-12);  ///< and absolute part

  ConversionTracker() = default;
  explicit ConversionTracker(const TrackConfig<T>& cfg) : cfg_(cfg) {}  // ws_g_, ws_m_ from cfg_ below

  /// Feeds a frame. Ready frames (in order) are taken with pop().
  void push(const TimedFrame<T>& f) {
    if (!f.usable) {
      flush();
      queue(uncorrected(f));
      return;
    }
    const bool use_m = primary_is_m(f);
    if (count_ > 0 && use_m != use_m_) flush();
    if (count_ == 0 && use_m != use_m_) amp_n_ = 0;  // a new phase origin: the prior is void
    use_m_ = use_m;
    add(f);
    if (pending_ > kAhead) emit_next();
  }

  /// End of data: the held frames come out (their windows end at the last frame).
  void finish() { flush(); }

  bool pop(CorrectedFrame<T>& out) { return out_.pop(out); }

 private:
  static constexpr int kMaxFrames = kBack + 1 + kAhead;
  static constexpr int kMaxConv = 4 * kMaxFrames;
  static constexpr int kMaxParams = kDegree + 4;  // c0..cd, a, Sr, Si
  static constexpr unsigned kQueue = 2 * kMaxFrames + 2;

  struct Slot {
    TimedFrame<T> f;
    T rho = T(0);  ///< raw phase of the primary pair, unwrapped along the track (if rho_raw)
    T raw = T(0);  ///< the same, wrapped (atan2; if rho_raw)
    // Incremental mode: each conversion as a phase measurement (px py sx sy).
    T pm_phi[4] = {};  ///< the measured phase (linearised once), same origin as rho
    T pm_w[4] = {};    ///< its weight: (channel weight)·hφ²
    bool pm_valid = false;
    bool pm_full = false;  ///< linearised in full (all four channels), not lean (fit_incremental)
    /// rho and raw are the frame's raw phase. A frame added while the previous fit is valid holds
    /// that fit's prediction in rho instead (the lean path reads no raw phase) until a fit that
    /// starts from raw phases needs it: ensure_raw (one atan2). (Beside the flags above: padding.)
    bool rho_raw = false;
    // The primary pair as one node (fit_nodes): its weighted mean phase (same origin as rho), the
    // pair's weighted variance of instants (ms²),
    // the spread's term var·φ''/2 (rad, kept once a fit covered the node: nd_corr_in), and
    // 1/(node − the node j + 1 slots older) (1/s) for the nd_nr older ones it has been paired with.
    T nd_p = T(0), nd_var = T(0), nd_corr = T(0);
    T nd_rinv[kMaxFrames - 1] = {};
    std::int64_t nd_o_ns = 0;  ///< the node's instant less the px conversion's, rounded to 1 ns
    int nd_nr = 0;
    bool nd_ok = false, nd_corr_in = false;
    std::int64_t off_ns[4] = {};  ///< conversion instants of px py sx sy less f.t_ref_ns
    std::int32_t off32[4] = {};   ///< the same in int32, if off_narrow
    bool off_narrow = false;      ///< every |off_ns| < kNarrowNs
  };
  static constexpr std::int64_t kNarrowNs = std::int64_t{1} << 29;  ///< ≈ 0.54 s

  /// Q31.32: s = x/span from the integers, (|x|·R) >> k with R = ⌊2^(31+L)/span⌋ (or 1 below it:
  /// reciprocal32_near) ∈ [2³¹, 2³²] (L the span's bit length, k = L − 1): one 32×32 product per
  /// conversion instead of a seconds_of_ns and a Q32 product; within 4 LSB of the exact quotient
  /// for |x| ≤ span (and 4 LSB·|x|/span beyond it). For spans below 2³¹ ns and |x| below kMaxX.
  struct IntNorm {
    static constexpr std::int64_t kMaxX = std::int64_t{1} << 31;
    std::uint32_t r32 = 0;
    int sh = -1;  ///< −1: unusable (a span of 2³¹ ns or more, or not computed)
    std::uint64_t half = 0;
    bool usable() const { return sh >= 0; }
    static IntNorm of_span(std::int64_t span_ns) {
      IntNorm n;
      if (span_ns <= 0 || span_ns >= kMaxX) return n;
      const int len = 64 - fixed::detail::clz64_fast(static_cast<std::uint64_t>(span_ns));  // 1..31
      // R = 2^(31+L)/span = 2⁶³/d, d = span·2^(32−L) ∈ [2³¹, 2³²): from the reciprocal of d,
      // ⌊(2⁶⁴ − 1)/d⌋ = 2³² + v, halved (the quotient's floor; not a 64-bit division, which is a
      // ~500-instruction library call on the M0). Only d = 2³¹ divides 2⁶⁴: there R = 2³², capped.
      const auto d = static_cast<std::uint32_t>(span_ns) << (32 - len);
      const std::uint64_t r = ((1ull << 32) + fixed::detail::reciprocal32_near(d)) >> 1;  // ≤ 2 below
      n.r32 = static_cast<std::uint32_t>(r > 0xFFFFFFFFu ? 0xFFFFFFFFu : r);
      n.sh = len - 1;
      n.half = n.sh > 0 ? 1u << (n.sh - 1) : 0;  // sh ≤ 30
      return n;
    }
    /// x/span in Q31.32 raw units, for |x| < kMaxX (below 2⁶³: |x|·R < 2⁶³).
    MWD_FIXED_INLINE std::int64_t raw(std::int64_t x) const {
      const auto ux = static_cast<std::uint32_t>(x < 0 ? -x : x);
      const auto m = static_cast<std::int64_t>(mag_raw(ux));
      return x < 0 ? -m : m;
    }
    /// The same for an int32 x (a narrow frame's offsets: 32-bit sign handling).
    MWD_FIXED_INLINE std::int64_t raw32(std::int32_t x) const {
      const std::uint32_t ux = x < 0 ? 0u - static_cast<std::uint32_t>(x) : static_cast<std::uint32_t>(x);
      const auto m = static_cast<std::int64_t>(mag_raw(ux));
      return x < 0 ? -m : m;
    }
    MWD_FIXED_INLINE std::uint64_t mag_raw(std::uint32_t ux) const {
      const std::uint64_t p = fixed::detail::mul32x32(ux, r32) + half;
      // p >> sh by words (a 64-bit shift by a variable count is a library call on the M0).
      const auto lo = static_cast<std::uint32_t>(p), hi = static_cast<std::uint32_t>(p >> 32);
      return sh == 0 ? p : (static_cast<std::uint64_t>(hi >> sh) << 32) | ((lo >> sh) | (hi << (32 - sh)));
    }
  };

  /// One conversion in the window: channel 0 px, 1 py, 2 sx, 3 sy.
  struct Conv {
    T s = T(0);    ///< normalised time
    T y = T(0);    ///< measured value
    T phi = T(0);  ///< current phase estimate
    int ch = 0;
  };

  /// The magnetometer is the primary triad below ~2.9° inclination (|Zg|² < 0.0025 g², as in
  /// PhaseResampler), with hysteresis (2.6°..3.2°): noise at the threshold must not flip the
  /// choice, and restart the track, frame after frame.
  bool primary_is_m(const TimedFrame<T>& f) const {
    const T gxy2 = f.g.x() * f.g.x() + f.g.y() * f.g.y();
    constexpr T kUp = k<T>(0.0031), kDown = k<T>(0.0020);  // compile-time constants (scalar.hpp kPi)
    return use_m_ ? !(gxy2 > kUp) : gxy2 < kDown;
  }

  T px(const TimedFrame<T>& f) const { return use_m_ ? f.m.x() : f.g.x(); }
  T py(const TimedFrame<T>& f) const { return use_m_ ? f.m.y() : f.g.y(); }
  T sx(const TimedFrame<T>& f) const { return use_m_ ? f.g.x() : f.m.x(); }
  T sy(const TimedFrame<T>& f) const { return use_m_ ? f.g.y() : f.m.y(); }
  std::int64_t tc(const TimedFrame<T>& f, int ch) const {
    static constexpr std::size_t kG[4] = {0, 1, 3, 4}, kM[4] = {3, 4, 0, 1};
    return f.t_ns[use_m_ ? kM[ch] : kG[ch]];
  }
  T value(const TimedFrame<T>& f, int ch) const {
    return ch == 0 ? px(f) : ch == 1 ? py(f) : ch == 2 ? sx(f) : sy(f);
  }
  T raw_phase(const TimedFrame<T>& f) const { return atan2_(py(f), -px(f)); }
  /// A lazy slot's raw phase, unwrapped about the prediction its rho holds.
  MWD_TRACK_NOINLINE void ensure_raw(Slot& sl) const {
    if (sl.rho_raw) return;
    sl.raw = raw_phase(sl.f);
    sl.rho += wrap_pi(sl.raw - sl.rho);
    sl.rho_raw = true;
  }

  void queue(const CorrectedFrame<T>& c) { out_.push(c); }

  Slot& slot(int i) { return store_[ring_[i]]; }
  const Slot& slot(int i) const { return store_[ring_[i]]; }

  void flush() {
    while (pending_ > 0) emit_next();
    count_ = 0;
    pending_ = 0;
    prev_valid_ = false;
  }

  void add(const TimedFrame<T>& f) {
    if (count_ == kMaxFrames) {
      // The oldest frame leaves: the ring of slot indices turns (no slot is copied).
      const std::uint8_t oldest = ring_[0];
      for (int i = 1; i < count_; ++i) ring_[i - 1] = ring_[i];
      ring_[count_ - 1] = oldest;
      --count_;
      // Re-base the unwrapped phases (keeps them small for float and fixed point).
      // Only past ±π: (x + π) − π is not x in floating point, and a no-op shift is not free.
      const T r0 = slot(0).rho;
      const T base = abs_(r0) > pi<T>() ? r0 - wrap_pi(r0) : T(0);
      if (base != T(0)) {
        for (int i = 0; i < count_; ++i) rebase(slot(i), base);
        prev_c_[0] -= base;  // the previous fit shares the phase origin
      }
    }
    constexpr T kMaxPred = k<T>(100.0);
    Slot& s = slot(count_);  // written in place (pm_phi and pm_w are set before they are read)
    s.f = f;
    s.rho_raw = true;
    bool lazy = false;
    if (count_ > 0 && prev_valid_) {
      // Warm: the previous fit's phase at this frame's instant (extrapolated); the raw phase is
      // unwrapped about it when a fit needs it (ensure_raw): the value the chain below would give
      // (in Q31.32 exactly, both differ from the raw phase by multiples of the same 2π; in floating
      // point to rounding).
      const T pr = eval_prev(f.t_ref_ns), pred = pr - slot(count_ - 1).rho;
      if (isfinite_(pred) && !(abs_(pred) > kMaxPred)) {
        s.rho = pr;
        s.rho_raw = false;
        lazy = true;
      }
    }
    if (!lazy) {
      const T raw = raw_phase(f);
      T rho = raw;
      if (count_ > 0) {
        Slot& p = slot(count_ - 1);
        ensure_raw(p);
        T pred = T(0);
        if (prev_valid_) {
          pred = eval_prev(f.t_ref_ns) - p.rho;
        } else if (count_ >= 2) {
          Slot& pp = slot(count_ - 2);
          ensure_raw(pp);
          const T dt_prev = seconds<T>(p.f.t_ref_ns, pp.f.t_ref_ns);
          if (dt_prev > T(0)) pred = (p.rho - pp.rho) * (seconds<T>(f.t_ref_ns, p.f.t_ref_ns) / dt_prev);
        }
        if (!isfinite_(pred) || abs_(pred) > kMaxPred) pred = T(0);
        rho = p.rho + pred + wrap_pi(raw - p.raw - pred);
      }
      s.raw = raw;
      s.rho = rho;
    }
    ++count_;
    s.pm_valid = false;
    s.off_narrow = true;
    for (int ch = 0; ch < 4; ++ch) {
      const std::int64_t o = tc(f, ch) - f.t_ref_ns;
      s.off_ns[ch] = o;
      s.off_narrow = s.off_narrow && o < kNarrowNs && o > -kNarrowNs;
      s.off32[ch] = s.off_narrow ? static_cast<std::int32_t>(o) : 0;
    }
    ++pending_;
  }

  /// Incremental mode: the polynomial fitted linearly to the window's stored phase measurements
  /// (frames not measured yet are linearised now, about the previous fit). False if a new
  /// conversion disagrees with the prediction by more than kRelinRad, or the solve fails: the
  /// caller then runs the full Gauss–Newton fit.
  template <class FillRest>
  bool fit_incremental(int lo, int hi, int deg, std::int64_t t0, T span, T inv_span, const IntNorm& norm,
                       const T (&sw)[kMaxConv], const FillRest& fill_rest, T (&x)[kMaxParams], T& node_end,
                       bool& nodes) {
    const T ws = use_m_ ? ws_m_ : ws_g_;  // the secondary's weight, (σp/σs)²
    // Compile-time constants (a k<T>() inside an expression may run at run time: scalar.hpp kPi).
    constexpr T relin = k<T>(kRelinRad), kWeak = k<T>(1e-4), kHalf = k<T>(0.5), kFar = k<T>(kLeanSens2);
    // The amplitudes' squares, once (primary, secondary).
    const T amp2_p = amp_a_ * amp_a_, amp2_s = amp_r_ * amp_r_ + amp_i_ * amp_i_;
    // Lean (a full window of kept measurements, the secondary's share of the information below
    // kSecondaryShare): the primary pair's conversions above kLeanSens2 only. Full (the window is
    // short, a track's ends; or linearised anew, after a Gauss–Newton fit; or the secondary
    // carries more): every conversion above 1e-4, and slots kept lean are linearised again.
    constexpr T kShare = k<T>(kSecondaryShare);
    int fresh = 0;
    for (int i = lo; i <= hi; ++i) fresh += slot(i).pm_valid ? 0 : 1;
    const bool short_window = hi - lo + 1 < kMaxFrames;
    const bool full = fresh > 1 || short_window || ws * amp2_s > kShare * amp2_p;
    const int nch = full ? 4 : 2;
    const T weak_p = (full ? kWeak : kFar) * amp2_p, weak_s = kWeak * amp2_s;
    constexpr T kMsPerS = k<T>(1e3);
    int dirty = hi + 1;  // the oldest slot (re)linearised below
    for (int i = lo; i <= hi; ++i) {
      Slot& sl = slot(i);
      if (sl.pm_valid && (sl.pm_full || !full)) continue;
      for (int ch = nch; ch < 4; ++ch) sl.pm_w[ch] = T(0);
      if (i < dirty) dirty = i;
      for (int ch = 0; ch < nch; ++ch) {
        // The newest frame's reference conversion: the prediction add() kept (the same fit, the
        // same instant) while the slot is lazy; else the previous fit at the conversion.
        const std::int64_t t_ch = tc(sl.f, ch);
        const T ph = i == hi && !sl.rho_raw && t_ch == sl.f.t_ref_ns ? sl.rho : eval_prev(t_ch);
        T cp, sn;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_fast_ writes them
        sincos_fast_(ph, sn, cp);  // to ~1e-9 (fixed point), far below a conversion's noise
        T model, hphi, w;  // NOLINT(cppcoreguidelines-pro-type-member-init): every case writes them
        switch (ch) {
          case 0: model = -amp_a_ * cp; hphi = amp_a_ * sn; w = T(1); break;
          case 1: model = amp_a_ * sn; hphi = amp_a_ * cp; w = T(1); break;
          case 2:
            model = amp_i_ * sn - amp_r_ * cp;
            hphi = amp_r_ * sn + amp_i_ * cp;
            w = ws;
            break;
          default:
            model = amp_r_ * sn + amp_i_ * cp;
            hphi = amp_r_ * cp - amp_i_ * sn;
            w = ws;
            break;
        }
        const bool prim = ch < 2;
        const T h2 = hphi * hphi;
        T d = T(0), wt = T(0);
        if (h2 > (prim ? weak_p : weak_s)) {
          // A sinusoid's second derivative is minus itself: y(φ̂ + δ) ≈ model + hφ·δ − model·δ²/2,
          // so δ = d + (model / 2hφ)·d² with d the first-order step (error O(d³), not O(d²)).
          const T inv_h = recip_(hphi);
          d = (value(sl.f, ch) - model) * inv_h;
          d += kHalf * model * inv_h * d * d;
          if (abs_(d) > relin) {
            if (h2 > kFar * (prim ? amp2_p : amp2_s)) return false;  // the prediction is off: relinearise all
            d = T(0);  // ill-conditioned and far: no information
          } else {
            wt = w * h2;
          }
        }
        sl.pm_phi[ch] = ph + d;
        sl.pm_w[ch] = wt;
      }
      sl.pm_valid = true;
      sl.pm_full = full;
      // The pair's node (fit_nodes): at the weighted mean instant of its two conversions.
      const T w0 = sl.pm_w[0], w1 = sl.pm_w[1], wsum = w0 + w1;
      sl.nd_ok = wsum > T(0);
      sl.nd_corr_in = false;
      if (sl.nd_ok) {
        const T iw = recip_(wsum);
        const T f1 = w1 * iw;                                                 // the second's share
        const T gap_ms = seconds_of_ns<T>(tc(sl.f, 1) - tc(sl.f, 0)) * kMsPerS;  // second − first
        sl.nd_o_ns = share_of_ns(f1, tc(sl.f, 1) - tc(sl.f, 0));
        sl.nd_var = f1 * (T(1) - f1) * gap_ms * gap_ms;
        sl.nd_p = sl.pm_phi[0] + f1 * (sl.pm_phi[1] - sl.pm_phi[0]);
      }
    }
    // The nodes' pairings with a slot (re)linearised here are stale, and so are the newer ones'.
    for (int i = dirty; i <= hi; ++i) slot(i).nd_nr = 0;
    if (!full && deg == kDegree && hi - lo + 1 == kMaxFrames && fit_nodes(lo, hi, t0, span, inv_span, norm, x, node_end)) {
      nodes = true;
      return true;
    }
    fill_rest();  // the least-squares fit reads every conversion's normalised time
    // The fit is of the measurements minus the predicted phase at the target instant: the ridge
    // below then pulls towards the prediction, not towards phase 0 (a static tool stays exact).
    const T ref = eval_prev(t0);
    T mom[2 * kDegree + 1], bp[kDegree + 1];
    if (deg == kDegree) {
      accumulate_moments<kDegree>(lo, hi, sw, ref, mom, bp);  // unrolled: the usual case
    } else {
      for (T& v : mom) v = T(0);
      for (T& v : bp) v = T(0);
      for (int i = lo; i <= hi; ++i) {
        const Slot& sl = slot(i);
        for (int ch = 0; ch < 4; ++ch) {
          const T w = sl.pm_w[ch];
          if (!(w > T(0))) continue;
          const T sc = sw[4 * (i - lo) + ch];
          const T dphi = sl.pm_phi[ch] - ref;
          T q = w;  // w·s^k
          for (int kk = 0; kk <= deg; ++kk) {
            mom[kk] += q;
            bp[kk] += dphi * q;
            q *= sc;
          }
          for (int kk = deg + 1; kk <= 2 * deg; ++kk) {
            mom[kk] += q;
            q *= sc;
          }
        }
      }
    }
    T h[kMaxParams][kMaxParams];  // rows/columns 0..np−1 are all written below
    T b[kMaxParams];
    const int np = deg + 1;
    T tr = T(0);
    for (int r = 0; r < np; ++r) tr += mom[2 * r];
    const T ridge = tr * kRidgeRel + kRidgeAbs;
    for (int r = 0; r < np; ++r) {
      b[r] = bp[r];
      for (int q = 0; q < np; ++q) h[r][q] = mom[r + q];
      h[r][r] += ridge;
    }
    if (!solve_spd(h, b, np, x)) return false;
    x[0] += ref;
    return true;
  }

  /// A lean full window: each frame's primary pair as one node, its weighted mean phase at its
  /// weighted mean instant less the pair's spread times half the curvature (the second-order term
  /// of the pair's mean), and the degree-5 polynomial through the six nodes (Newton's divided
  /// differences) in place of the least-squares fit to the pairs' conversions: the same to first
  /// order in the slot between a pair's two conversions (the pair carries its phase, the spread
  /// only O(slot²) more). span and inv_span: the window's half span (s) and its reciprocal. The
  /// fit's extrapolation beyond its newest node, the quadratic through the three newest nodes (from
  /// the same divided differences: one product instead of the quintic's Taylor terms, eighteen),
  /// as x[6..8] = φ(s_end) − φ(0), φ'(s_end), φ''(s_end)/2 with s_end = the newest node's s. False
  /// if a frame has no pair weight or the nodes are not apart.
  bool fit_nodes(int lo, int hi, std::int64_t t0, T span, T inv_span, const IntNorm& norm, T (&x)[kMaxParams],
                 T& s_end) {
    constexpr int n = kMaxFrames;
    constexpr T kHalfS2PerMs2 = k<T>(0.5e-6);  // ½ and ms² → s²
    if (hi - lo + 1 != n) return false;
    T sn[n], c[n];  // every element written in the loop below (or the function returns)
    for (int p = 0; p < n; ++p) {
      const int i = lo + p;
      Slot& sl = slot(i);
      if (!sl.nd_ok) return false;
      const std::int64_t t_node = tc(sl.f, 0) + sl.nd_o_ns;
      const std::int64_t dn = t_node - t0;
      bool narrow = false;
      if constexpr (std::is_same_v<T, fixed::Q32>) {
        narrow = norm.usable() && dn < kNarrowNs && dn > -kNarrowNs;
        if (narrow) sn[p] = T::from_raw(norm.raw32(static_cast<std::int32_t>(dn)));  // |dn| < 2³⁰: int32
      }
      if (!narrow) sn[p] = norm_time(dn, norm, inv_span);
      // 1/(node − older node), once per pairing: a pair stays in every later window with both.
      for (int j = sl.nd_nr + 1; j <= p; ++j) {
        const Slot& old = slot(i - j);
        const std::int64_t d_ns = t_node - (tc(old.f, 0) + old.nd_o_ns);
        if (d_ns <= 0) return false;
        sl.nd_rinv[j - 1] = inv_seconds(d_ns);
      }
      if (p > sl.nd_nr) sl.nd_nr = p;
      // The spread's term with φ'' from the previous fit where it covers the node (then kept),
      // else from its Taylor extrapolation.
      T corr = sl.nd_corr;
      if (!sl.nd_corr_in) {
        // Covered: the frame was in the previous window (by its instant, not by s: the newest
        // node of that window is where its extrapolation starts, and s there may round either way).
        const bool covered = sl.f.t_ref_ns <= prev_last_ns_;
        T sp = prev_s(t_node);
        if (covered && sp > prev_s_end_) sp = prev_s_end_;
        corr = sl.nd_var * (eval_prev_accel_s(sp) * kHalfS2PerMs2);
        if (covered) {
          sl.nd_corr = corr;
          sl.nd_corr_in = true;
        }
      }
      c[p] = sl.nd_p - corr;  // absolute (rebased) phases: the differences below cancel any offset
    }
    // cppcheck-suppress uninitvar ; false positive: the loop above wrote c[0..n-1] or returned
    const T c_newest = c[n - 1];
    T d1 = T(0), d2 = T(0);  // the newest node's first and second divided differences
    for (int j = 1; j < n; ++j) {
      for (int i = n - 1; i >= j; --i) c[i] = (c[i] - c[i - 1]) * (slot(lo + i).nd_rinv[j - 1] * span);
      if (j == 1) d1 = c[n - 1];
      if (j == 2) d2 = c[n - 1];
    }
    // Newton's form to the coefficients of s^k: a(s) ← a(s)·(s − sn[kk]) + c[kk].
    T a[n] = {};
    // cppcheck-suppress uninitvar ; false positive, as above
    a[0] = c[n - 1];
    for (int kk = n - 2, m = 1; kk >= 0; --kk, ++m) {
      for (int q = m; q >= 1; --q) a[q] = a[q - 1] - sn[kk] * a[q];
      a[0] = c[kk] - sn[kk] * a[0];
    }
    for (int kk = 0; kk < n; ++kk) x[kk] = a[kk];
    x[n] = c_newest - a[0];
    // cppcheck-suppress uninitvar ; false positive: the nodes' loop wrote sn[0..n-1] or returned
    x[n + 1] = d1 + (sn[n - 1] - sn[n - 2]) * d2;
    x[n + 2] = d2;
    s_end = sn[n - 1];
    return true;
  }
  /// The previous fit's d²φ/dt² (rad/s²) at its normalised time s.
  T eval_prev_accel_s(T s) const {
    const T k2 = prev_inv_scale_ * prev_inv_scale_;
    if (s > prev_s_end_) return (prev_e_[2] + prev_e_[2]) * k2;
    T v = T(0);
    for (int j = prev_deg_; j >= 2; --j) v = v * s + times_small(prev_c_[j], j * (j - 1));
    return v * k2;
  }
  /// x·m for the second derivative's factors m = j(j − 1): Q31.32 by shifts and sums where
  /// |x| < 2⁵⁸ (the product's bits; a word product is ~50 Cortex-M0 instructions), else a product.
  static T times_small(T x, int m) {
    if constexpr (std::is_same_v<T, fixed::Q32>) {
      const std::int64_t r = x.raw();
      constexpr std::int64_t kLim = std::int64_t{1} << 58;
      if (r < kLim && r > -kLim) {
        const auto u = static_cast<std::uint64_t>(r);
        switch (m) {  // j(j − 1), j = 2..5; constant shifts (a variable one is a call on the M0)
          case 2: return T::from_raw(static_cast<std::int64_t>(u << 1));
          case 6: return T::from_raw(static_cast<std::int64_t>((u << 2) + (u << 1)));
          case 12: return T::from_raw(static_cast<std::int64_t>((u << 3) + (u << 2)));
          case 20: return T::from_raw(static_cast<std::int64_t>((u << 4) + (u << 2)));
          default: break;
        }
      }
    }
    return static_cast<T>(m) * x;
  }

  /// Σ w·s^m (m = 0..2D) and Σ w·(φ − ref)·s^k (k = 0..D) over the window's measurements, for a
  /// degree known at compile time (sets mom[0..2D] and bp[0..D]). Each conversion's terms come
  /// from q = w·s^k, one product per power: 2D + D + 1 products and 3D + 2 sums.
  template <int D>
  void accumulate_moments(int lo, int hi, const T (&sw)[kMaxConv], T ref, T (&mom)[2 * kDegree + 1],
                          T (&bp)[kDegree + 1]) const {
    T m[static_cast<std::size_t>(2 * D + 1)] = {}, b[static_cast<std::size_t>(D + 1)] = {};  // in registers
    for (int i = lo; i <= hi; ++i) {
      const Slot& sl = slot(i);
      for (int ch = 0; ch < 4; ++ch) {
        const T w = sl.pm_w[ch];
        if (!(w > T(0))) continue;
        const T sc = sw[4 * (i - lo) + ch];
        const T dphi = sl.pm_phi[ch] - ref;
        T q = w;
        MWD_TRACK_UNROLL for (int kk = 0; kk <= D; ++kk) {
          m[kk] += q;
          b[kk] += dphi * q;
          q *= sc;
        }
        MWD_TRACK_UNROLL for (int kk = D + 1; kk <= 2 * D; ++kk) {
          m[kk] += q;
          q *= sc;
        }
      }
    }
    for (int kk = 0; kk <= 2 * D; ++kk) mom[kk] = m[kk];
    for (int kk = 0; kk <= D; ++kk) bp[kk] = b[kk];
  }

  static void rebase(Slot& sl, T by) {
    sl.rho -= by;
    for (T& p : sl.pm_phi) p -= by;
    sl.nd_p -= by;
  }

  /// The previous window's normalised time of an instant, (t − t0)/T.
  T prev_s(std::int64_t t_ns) const {
    if constexpr (std::is_same_v<T, fixed::Q32>) {
      if (prev_norm_.usable()) {
        const std::int64_t x = t_ns - prev_t0_ns_;
        if (x < IntNorm::kMaxX && x > -IntNorm::kMaxX) return T::from_raw(prev_norm_.raw(x));
      }
    }
    return seconds<T>(t_ns, prev_t0_ns_) * prev_inv_scale_;
  }

  /// The previous fit's φ at an instant.
  T eval_prev(std::int64_t t_ns) const {
    const T s = prev_s(t_ns);
    if (s > prev_s_end_) {
      const T u = s - prev_s_end_;
      return prev_c_[0] + (prev_e_[0] + u * (prev_e_[1] + u * prev_e_[2]));
    }
    return prev_deg_ == kDegree ? horner<kDegree>(prev_c_, s) : horner<0>(prev_c_, s, prev_deg_);
  }
  /// Σ c_k s^k, k = 0..D (D > 0 known at compile time, so the loop unrolls; D == 0: degree `deg`).
  template <int D>
  static T horner(const T* c, T s, int deg = D) {
    const int n = D > 0 ? D : deg;
    T v = T(0);
    MWD_TRACK_UNROLL for (int j = n; j >= 0; --j) v = v * s + c[j];
    return v;
  }
  T eval_prev_rate(std::int64_t t_ns) const {  // dφ/dt, rad/s
    const T s = prev_s(t_ns);
    if (s > prev_s_end_) return (prev_e_[1] + T(2) * (s - prev_s_end_) * prev_e_[2]) * prev_inv_scale_;
    T v = T(0);
    for (int j = prev_deg_; j >= 1; --j) v = v * s + static_cast<T>(j) * prev_c_[j];
    return v * prev_inv_scale_;
  }

  void emit_next() {
    const int target = count_ - pending_;
    --pending_;
    queue(correct(target));
  }

  /// Solves H x = b (H symmetric positive definite, n×n) by Cholesky (fixed point: LDLᵀ); false if
  /// not. Sizes known at compile time, so that the loops unroll (MWD_TRACK_UNROLL).
  static bool solve_spd(T (&h)[kMaxParams][kMaxParams], T (&b)[kMaxParams], int n, T (&x)[kMaxParams]) {
    if (n == kDegree + 1) return solve_spd_n<kDegree + 1>(h, b, x);  // the incremental fit
    if (n < 1 || n > kMaxParams) return false;
    // Other sizes (short windows, Gauss–Newton): padded to kMaxParams with a unit block, which
    // leaves the first n unknowns as they were (the padding only adds exact zeros to them).
    for (int i = n; i < kMaxParams; ++i) {
      for (int q = 0; q < kMaxParams; ++q) h[i][q] = h[q][i] = T(0);
      h[i][i] = T(1);
      b[i] = T(0);
    }
    return solve_spd_n<kMaxParams>(h, b, x);
  }
  /// v·2^s rounded (s < 0) or exact (s > 0, the caller checks the range).
  static std::int64_t shift_raw(std::int64_t v, int s) {
    if (s >= 0) return static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << s);
    if (s <= -63) return 0;
    const std::uint64_t m = v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
    const auto r = static_cast<std::int64_t>((m + (1ull << (-s - 1))) >> -s);
    return v < 0 ? -r : r;
  }
  /// Q31.32: H' = S·H·S, b' = S·b with S = diag(2^e_i) so that each H'_ii ∈ [1/4, 1): the LDLᵀ's
  /// absolute rounding (2⁻³²) then is relative to each unknown's own scale. False (nothing
  /// changed: the unscaled solve then runs, and refuses what it refused before) if a diagonal is not
  /// positive, an entry is saturated (a rail must stay a rail) or a scaled entry would leave the
  /// range (an SPD matrix's never does: |H'_ij| ≤ √(H'_ii·H'_jj) < 1).
  template <int N>
  static bool equilibrate(T (&h)[kMaxParams][kMaxParams], T (&b)[kMaxParams], int (&e)[kMaxParams]) {
    if constexpr (!std::is_same_v<T, fixed::Q32>) {
      return false;
    } else {
      for (int i = 0; i < N; ++i) {
        const std::int64_t d = h[i][i].raw();
        if (d <= 0 || h[i][i].saturated()) return false;
        const int len = 64 - fixed::detail::clz64_fast(static_cast<std::uint64_t>(d));
        e[i] = (32 - len) >= 0 ? (32 - len) / 2 : -((len - 31) / 2);  // 2e + len ∈ {31, 32}
      }
      auto fits = [](T v, int s) {  // v·2^s in range, v not a rail
        return !v.saturated() && (s <= 0 || (T::mag(v.raw()) >> (62 - s)) == 0);
      };
      for (int i = 0; i < N; ++i) {
        if (!fits(b[i], e[i])) return false;
        for (int j = 0; j < i; ++j)
          if (!fits(h[i][j], e[i] + e[j])) return false;
      }
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j <= i; ++j) h[i][j] = T::from_raw(shift_raw(h[i][j].raw(), e[i] + e[j]));
        b[i] = T::from_raw(shift_raw(b[i].raw(), e[i]));
      }
      return true;
    }
  }
  template <int N>
  MWD_TRACK_NOINLINE static bool solve_spd_n(T (&h)[kMaxParams][kMaxParams], T (&b)[kMaxParams], T (&x)[kMaxParams]) {
    constexpr int n = N;
    if constexpr (std::numeric_limits<T>::is_exact) {
      // Fixed point: LDLᵀ, L unit lower triangular (below the diagonal of h), E = L·D (above it:
      // the solve reads only the lower triangle of h). Each pivot's reciprocal once (recip_) and
      // no square root (on a Cortex-M0 a recip_ costs ~320 instructions, a square root ~450, a
      // product ~50): n reciprocals, 0 roots, and n products fewer than the Cholesky's.
      // The Gauss–Newton solve (N = kMaxParams: cold starts and misses) is equilibrated first: it
      // lowered the largest fixed-against-double difference (mwd_fixed_scalar_tests, always a
      // track's cold first frame) from 4.8e-3° to 4.1e-3°. The incremental 6×6 is not: its frames
      // differ by ≤ 1.4e-4° already, and the scaling (33 variable shifts) would cost every frame.
      int eq[kMaxParams] = {};
      const bool scaled = N == kMaxParams && equilibrate<N>(h, b, eq);
      T dinv[kMaxParams];
      MWD_TRACK_UNROLL for (int j = 0; j < n; ++j) {
        T d = h[j][j];
        MWD_TRACK_UNROLL for (int kk = 0; kk < j; ++kk) d -= h[j][kk] * h[kk][j];  // L_jk·E_jk
        if (!(d > T(0)) || !isfinite_(d)) return false;
        dinv[j] = recip_(d);  // within 2⁻³⁰ relative: a pivot needs no rounded quotient
        MWD_TRACK_UNROLL for (int i = j + 1; i < n; ++i) {
          T e = h[i][j];
          MWD_TRACK_UNROLL for (int kk = 0; kk < j; ++kk) e -= h[i][kk] * h[kk][j];  // L_ik·E_jk
          h[j][i] = e;             // E_ij
          h[i][j] = e * dinv[j];   // L_ij
        }
      }
      MWD_TRACK_UNROLL for (int i = 0; i < n; ++i) {  // L z = b
        T v = b[i];
        MWD_TRACK_UNROLL for (int kk = 0; kk < i; ++kk) v -= h[i][kk] * x[kk];
        x[i] = v;
      }
      MWD_TRACK_UNROLL for (int i = 0; i < n; ++i) x[i] = x[i] * dinv[i];  // D y = z
      MWD_TRACK_UNROLL for (int i = n - 1; i >= 0; --i) {                 // Lᵀ x = y
        T v = x[i];
        MWD_TRACK_UNROLL for (int kk = i + 1; kk < n; ++kk) v -= h[kk][i] * x[kk];
        x[i] = v;
      }
      if (scaled) {
        for (int i = 0; i < n; ++i) {
          // x = S·y; a rail or a value that would leave the range fails the solve (as a rail would).
          if (x[i].saturated() || (eq[i] > 0 && (T::mag(x[i].raw()) >> (62 - eq[i])) != 0)) return false;
          x[i] = T::from_raw(shift_raw(x[i].raw(), eq[i]));
        }
      }
    } else {
      // Floating point: Cholesky with divisions (one instruction each on an FPU).
      MWD_TRACK_UNROLL for (int j = 0; j < n; ++j) {
        T d = h[j][j];
        MWD_TRACK_UNROLL for (int kk = 0; kk < j; ++kk) d -= h[j][kk] * h[j][kk];
        if (!(d > T(0)) || !isfinite_(d)) return false;
        const T l = sqrt_(d);
        h[j][j] = l;
        MWD_TRACK_UNROLL for (int i = j + 1; i < n; ++i) {
          T v = h[i][j];
          MWD_TRACK_UNROLL for (int kk = 0; kk < j; ++kk) v -= h[i][kk] * h[j][kk];
          h[i][j] = v / l;
        }
      }
      MWD_TRACK_UNROLL for (int i = 0; i < n; ++i) {
        T v = b[i];
        MWD_TRACK_UNROLL for (int kk = 0; kk < i; ++kk) v -= h[i][kk] * x[kk];
        x[i] = v / h[i][i];
      }
      MWD_TRACK_UNROLL for (int i = n - 1; i >= 0; --i) {
        T v = x[i];
        MWD_TRACK_UNROLL for (int kk = i + 1; kk < n; ++kk) v -= h[kk][i] * x[kk];
        x[i] = v / h[i][i];
      }
    }
    MWD_TRACK_UNROLL for (int i = 0; i < n; ++i)
      if (!isfinite_(x[i])) return false;
    return true;
  }

  /// 1/d (1/s) for an instant difference d > 0 (ns), for the nodes' divided differences. Q31.32,
  /// d < 2³¹ ns: 10⁹/d from the integers, 10⁹·(2³² + v)/2^L with d = dn/2^(32−L), dn normalised
  /// and (2³² + v)/2⁶⁴ ≈ 1/dn (reciprocal32_coarse: within 2⁻¹⁹ relative, as if a node's instant
  /// were off by 2⁻¹⁹ of its distance to the other, below 0.1 µs across a 40 ms window: 2e-6 rad at
  /// 25 rad/s, far below a conversion's noise; a third of recip_'s instructions).
  static T inv_seconds(std::int64_t d) {
    if constexpr (std::is_same_v<T, fixed::Q32>) {
      if (d < IntNorm::kMaxX) {
        const auto d32 = static_cast<std::uint32_t>(d);
        const int len = 32 - fixed::detail::clz32_soft(d32);  // 1..31
        const std::uint32_t v = fixed::detail::reciprocal32_coarse(d32 << (32 - len));
        constexpr std::uint32_t kNsPerS = 1000000000u;
        // ≤ 10⁹·2³³ < 2⁶³; the shift by words (by a variable count, a library call on the M0).
        const std::uint64_t p = (static_cast<std::uint64_t>(kNsPerS) << 32) + fixed::detail::mul32x32(kNsPerS, v) +
                                (1u << (len - 1));
        const auto lo = static_cast<std::uint32_t>(p), hi = static_cast<std::uint32_t>(p >> 32);
        return T::from_raw(static_cast<std::int64_t>((static_cast<std::uint64_t>(hi >> len) << 32) |
                                                     ((lo >> len) | (hi << (32 - len)))));
      }
    }
    return recip_(seconds_of_ns<T>(d));
  }

  /// (t − t0)/span for d = t − t0 (ns), |d| within the span or near it.
  static T norm_time(std::int64_t d, const IntNorm& norm, T inv_span) {
    if constexpr (std::is_same_v<T, fixed::Q32>) {
      if (norm.usable() && d < IntNorm::kMaxX && d > -IntNorm::kMaxX) return T::from_raw(norm.raw(d));
    } else {
      constexpr T kSecPerNs = k<T>(1e-9);
      if (d < kNarrowNs && d > -kNarrowNs) return static_cast<T>(static_cast<std::int32_t>(d)) * (inv_span * kSecPerNs);
    }
    return seconds_of_ns<T>(d) * inv_span;
  }

  /// round(f·n) (ties away from 0) for a share f ∈ [0, 1] of an instant difference n (ns).
  static std::int64_t share_of_ns(T f, std::int64_t n) {
    if constexpr (std::is_same_v<T, fixed::Q32>) {
      const std::int64_t r = f.raw();  // f·2³²
      const std::uint64_t un = n < 0 ? 0 - static_cast<std::uint64_t>(n) : static_cast<std::uint64_t>(n);
      std::uint64_t v = 0;
      if (r >= (std::int64_t{1} << 32)) {
        v = un;
      } else if (r > 0) {
        // (un·r + 2³¹) >> 32 by words: un = hi·2³² + lo, the result ≤ un.
        const auto r32 = static_cast<std::uint32_t>(r);
        v = fixed::detail::mul32x32(static_cast<std::uint32_t>(un >> 32), r32) +
            ((fixed::detail::mul32x32(static_cast<std::uint32_t>(un), r32) + 0x80000000u) >> 32);
      }
      return n < 0 ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
    } else {
      const T fc = f > T(1) ? T(1) : (f > T(0) ? f : T(0));  // NaN: 0
      if (n < (1 << 24) && n > -(1 << 24)) {  // int32 ↔ T (an FPU instruction; int64's are calls)
        const T v = fc * static_cast<T>(static_cast<std::int32_t>(n));
        return static_cast<std::int32_t>(v < T(0) ? v - T(0.5) : v + T(0.5));
      }
      const T v = fc * static_cast<T>(n);
      constexpr T kMax = k<T>(4.0e18);
      if (!(v < kMax && v > -kMax)) return n / 2;  // an instant difference beyond ±4e18 ns
      return static_cast<std::int64_t>(v < T(0) ? v - T(0.5) : v + T(0.5));
    }
  }

  /// The normalised times (t − t0)/span of the window's conversions, sw[4·(i − lo) + ch], with
  /// span the largest |t − t0|: rest = false the ones every fit reads (the target's, for the
  /// correction; the newest frame's, for the fit's end), rest = true the others (the
  /// least-squares fits'; ~80 Cortex-M0 instructions each; the lean fit takes its nodes'
  /// instants instead).
  MWD_TRACK_NOINLINE void fill_times(int lo, int hi, int target, std::int64_t t0, const IntNorm& norm, T inv_span, bool rest,
                  T (&sw)[kMaxConv]) const {
    for (int i = lo; i <= hi; ++i) {
      if ((i == target || i == hi) == rest) continue;
      const Slot& sl = slot(i);
      const std::int64_t base = sl.f.t_ref_ns - t0;
      if constexpr (std::is_same_v<T, fixed::Q32>) {
        if (norm.usable() && sl.off_narrow && base < kNarrowNs && base > -kNarrowNs) {  // |d| < 2³⁰
          const auto b32 = static_cast<std::int32_t>(base);
          for (int ch = 0; ch < 4; ++ch) sw[4 * (i - lo) + ch] = T::from_raw(norm.raw32(b32 + sl.off32[ch]));
          continue;
        }
      }
      for (int ch = 0; ch < 4; ++ch) sw[4 * (i - lo) + ch] = norm_time(base + sl.off_ns[ch], norm, inv_span);
    }
  }

  CorrectedFrame<T> correct(int target) {
    const TimedFrame<T>& f = slot(target).f;
    CorrectedFrame<T> out = uncorrected(f);
    const int lo = target - kBack < 0 ? 0 : target - kBack;
    const int hi = count_ - 1;
    const int nf = hi - lo + 1;
    if (nf < 2) {  // a lone frame: no rotation rate to correct with
      out.flags |= kFlagCorrection;
      prev_valid_ = false;
      return out;
    }
    // Short windows (a track's first and last frames): at most degree nf (measured: nf + 1
    // follows the noise, nf − 1 leaves 0.4° of model error on a track's first frame at 5 Hz).
    const int dmax = nf;
    const int deg = kDegree < dmax ? kDegree : dmax;
    const int np = deg + 4;
    const std::int64_t t0 = f.t_ref_ns;

    // Conversions of the window, normalised times (computed once: sw[4·(i − lo) + ch]), and the
    // half span (the largest |t − t0|).
    T sw[kMaxConv];
    T span_s = T(0), inv_span = T(0);  // the half span, s; 1/s
    IntNorm norm;       // Q31.32: s from the integers (unusable elsewhere)
    bool timed = false;
    if constexpr (!std::numeric_limits<T>::is_exact) {
      // Floating point, offsets within ±2²⁹ ns (the usual case): in int32 ns, one conversion and
      // one product each. The half span from the window's first and last frames, where the
      // earliest and the latest conversion are when the conversion instants are in time order. Out
      // of order (a raw log's timestamps are taken as they come) an |s| can exceed 1: with every
      // offset below 2²⁹ ns that only conditions the fit less well, and a fit that is not finite
      // leaves its frame uncorrected and flagged (not checked here: the M4F's budget has no room).
      auto narrow_base = [&](const Slot& sl, std::int32_t& b32) {
        const std::int64_t base = sl.f.t_ref_ns - t0;
        b32 = static_cast<std::int32_t>(base);
        return sl.off_narrow && base < kNarrowNs && base > -kNarrowNs;
      };
      T span = T(0);  // ns
      std::int32_t b32 = 0;
      timed = true;
      for (const int i : {lo, hi}) {
        const Slot& sl = slot(i);
        if (!narrow_base(sl, b32)) {
          timed = false;
          break;
        }
        for (int ch = 0; ch < 4; ++ch) {
          const T v = abs_(static_cast<T>(b32 + sl.off32[ch]));
          if (v > span) span = v;
        }
      }
      if (timed && !(span > T(0))) {  // every conversion at one instant: nothing to correct
        prev_valid_ = false;
        return out;
      }
      const T per_ns = timed ? T(1) / span : T(0);
      for (int i = lo; i <= hi && timed; ++i) {
        const Slot& sl = slot(i);
        timed = narrow_base(sl, b32);
        for (int ch = 0; ch < 4 && timed; ++ch) sw[4 * (i - lo) + ch] = static_cast<T>(b32 + sl.off32[ch]) * per_ns;
      }
      constexpr T kSecPerNs = k<T>(1e-9);
      if (timed) {
        span_s = span * kSecPerNs;
        inv_span = T(1) / span_s;
      }
    }
    bool sw_all = timed;  // every sw element written (floating point's int32 path above)
    // cppcheck-suppress knownConditionTrueFalse ; always true only where the block above is discarded (fixed point)
    if (!timed) {
      // Fixed point (1 ns is ~4 LSB of Q31.32: seconds first, then the scale) or wide offsets:
      // the half span in int64 ns, the largest |offset| of them all (out of order instants, a raw
      // log's timestamps as they come, can lie beyond the first and last frames'), then the
      // normalised times the lean fit reads (fill_times; the others when a fit needs them).
      std::int64_t span_ns = 0;
      std::uint32_t span32 = 0;  // the narrow frames' largest |offset| (int32: a third of the work)
      for (int i = lo; i <= hi; ++i) {
        const Slot& sl = slot(i);
        const std::int64_t base = sl.f.t_ref_ns - t0;
        if (sl.off_narrow && base < kNarrowNs && base > -kNarrowNs) {  // |base + off| < 2³⁰
          const auto b32 = static_cast<std::int32_t>(base);
          for (const std::int32_t o : sl.off32) {
            const std::int32_t d = b32 + o;
            const auto ad = static_cast<std::uint32_t>(d < 0 ? -d : d);
            if (ad > span32) span32 = ad;
          }
          continue;
        }
        for (int ch = 0; ch < 4; ++ch) {
          const std::int64_t d = base + sl.off_ns[ch];
          const std::int64_t ad = d < 0 ? -d : d;
          if (ad > span_ns) span_ns = ad;
        }
      }
      if (static_cast<std::int64_t>(span32) > span_ns) span_ns = span32;
      if (span_ns == 0) {  // every conversion at one instant: nothing to correct
        prev_valid_ = false;
        return out;
      }
      span_s = seconds_of_ns<T>(span_ns);
      // 1/span (1/s) = 10⁹ ns/span: Q31.32 from the window's normaliser (within 2⁻³¹ relative),
      // else a reciprocal (~300 Cortex-M0 instructions).
      if constexpr (std::is_same_v<T, fixed::Q32>) {
        norm = IntNorm::of_span(span_ns);
        inv_span = norm.usable() ? T::from_raw(norm.raw(1000000000)) : recip_(span_s);
      } else {
        inv_span = recip_(span_s);
      }
      fill_times(lo, hi, target, t0, norm, inv_span, false, sw);
    }
    // The rest of sw, for the fits that read every conversion.
    auto fill_rest = [&]() {
      if (sw_all) return;
      fill_times(lo, hi, target, t0, norm, inv_span, true, sw);
      sw_all = true;
    };

    // Incremental mode, warm: the linear fit to the stored phase measurements.
    T x[kMaxParams];  // the incremental fit writes x[0..deg]; Gauss–Newton starts from zeros
    bool have_fit = false, nodes = false;  // nodes: fit_nodes' fit, with its extrapolation in x[6..8]
    T node_end = T(0);
    if (cfg_.incremental && prev_valid_ && amp_n_ > 0) have_fit = fit_incremental(lo, hi, deg, t0, span_s, inv_span, norm, sw, fill_rest, x, node_end, nodes);
    if (!have_fit)
      for (T& v : x) v = T(0);

    // Initial phases: the previous fit (warm) or the raw frame phases and their rates (cold).
    const bool warm = prev_valid_;
    if (!have_fit) {
      fill_rest();
      // Cold, the fit starts from every frame's raw phase (and their rates); warm, from those the
      // previous fit did not cover.
      for (int i = lo; i <= hi; ++i)
        if (!warm || slot(i).f.t_ref_ns > prev_last_ns_) ensure_raw(slot(i));
      Conv cv[kMaxConv];
      int nc = 0;
      for (int i = lo; i <= hi; ++i) {
        const Slot& sl = slot(i);
        T base = sl.rho, rate = T(0);
        bool from_prev = false;
        if (warm) {
          // Frames the previous fit covered are taken from it; the newest from its raw phase.
          if (sl.f.t_ref_ns <= prev_last_ns_) from_prev = true;
          else rate = eval_prev_rate(sl.f.t_ref_ns);
        } else {
          const int a = i > lo ? i - 1 : i, b = i < hi ? i + 1 : i;
          const T dtab = seconds<T>(slot(b).f.t_ref_ns, slot(a).f.t_ref_ns);
          if (dtab > T(0)) rate = (slot(b).rho - slot(a).rho) / dtab;
        }
        for (int ch = 0; ch < 4; ++ch) {
          Conv& c = cv[nc++];
          const std::int64_t t = tc(sl.f, ch);
          c.s = sw[4 * (i - lo) + ch];
          c.y = value(sl.f, ch);
          c.ch = ch;
          c.phi = from_prev ? eval_prev(t) : base + rate * seconds<T>(t, sl.f.t_ref_ns);
          if (!isfinite_(c.phi)) c.phi = base;
        }
      }

      // Weights (relative): primary 1, secondary (σp/σs)².
      const T ws = use_m_ ? ws_m_ : ws_g_;
      // The amplitude prior: information of amp_n_ frames (one frame gives about 1/σ² per amplitude
      // component: two conversions with unit sensitivity² summed).
      T prior_p = static_cast<T>(amp_n_), prior_s = static_cast<T>(amp_n_) * ws;
      T mean_a = amp_a_, mean_r = amp_r_, mean_i = amp_i_;

      T amp_a = amp_a_, amp_r = amp_r_, amp_i = amp_i_;
      if (amp_n_ == 0) {
        // No prior: start from the raw transverse magnitudes of the window.
        T sa = T(0), sr = T(0), si = T(0);
        for (int i = lo; i <= hi; ++i) {
          const TimedFrame<T>& g = slot(i).f;
          const T zx = -px(g), zy = py(g);
          const T mag = sqrt_(zx * zx + zy * zy);
          sa += mag;
          if (mag > T(0)) {
            // S ≈ Zs · conj(Zp) / |Zp|
            const T wx = -sx(g), wy = sy(g);
            sr += (wx * zx + wy * zy) / mag;
            si += (wy * zx - wx * zy) / mag;
          }
        }
        const T inv = T(1) / static_cast<T>(nf);
        amp_a = sa * inv;
        amp_r = sr * inv;
        amp_i = si * inv;
        // The transverse magnitude also follows from the axial channel, which the rotation does not
        // touch: a = √(ref² − pz²) (ref = G-total, or 1 for the magnetometer in units of B-total).
        // A weak prior; it keeps the short first windows from trading a against the phase.
        T az = T(0);
        const T ref = use_m_ ? T(1) : cfg_.gtotal_ref;
        for (int i = lo; i <= hi; ++i) {
          const T pz = use_m_ ? slot(i).f.m.z() : slot(i).f.g.z();
          const T r2 = ref * ref - pz * pz;
          az += r2 > T(0) ? sqrt_(r2) : T(0);
        }
        mean_a = az * inv;
        if (mean_a > T(0)) amp_a = mean_a;
        prior_p = static_cast<T>(kColdPrior);
      }

      // After an incremental miss the previous fit is close: kMissIterations (+1 if still moving).
      const bool miss = cfg_.incremental && warm && amp_n_ > 0;
      const int iters = miss ? kMissIterations : warm ? kIterations : kColdIterations;
      bool ok = true;
      T last_step = T(0);
      for (int it = 0; it < iters + 1 && ok; ++it) {
        // One more iteration than kIterations only if the last one still moved a phase by more
        // than kStepTol: Gauss–Newton converges quadratically, so after a step that small the
        // next would change nothing that matters.
        if (it == iters && !(last_step > kStepTolT)) break;
        // A cold start stops as soon as it has converged (from kColdMinIterations on): its
        // kColdIterations are for the starts that need them (measured, M0 image: the cold frame
        // 487 k -> ~270 k instructions; mwd-bench dynamic: only the noise-free static row moves,
        // 106.14 -> 106.12 % of none, at 1e-6 deg).
        if (!warm && it >= kColdMinIterations && !(last_step > kStepTolT)) break;
        // Normal equations. A row of the Jacobian is (hφ·s^0..hφ·s^deg, ga, gr, gi) and each
        // conversion has either ga (primary) or gr, gi (secondary), so the polynomial block is a
        // Hankel matrix of the moments Σ w hφ² s^m (m = 0..2·deg), and its coupling to the
        // amplitudes is Σ w hφ g s^k: O(deg) work per conversion instead of O(np²).
        T mom[2 * kDegree + 1] = {}, bp[kDegree + 1] = {}, ca[kDegree + 1] = {}, cr[kDegree + 1] = {},
          ci[kDegree + 1] = {};
        T aa = T(0), rr = T(0), ii = T(0), ri = T(0), ba = T(0), br = T(0), bi = T(0);
        for (int n = 0; n < nc; ++n) {
          const Conv& c = cv[n];
          T cp, sn;  // NOLINT(cppcoreguidelines-pro-type-member-init): sincos_ writes them
          sincos_(c.phi, sn, cp);
          // Linearised: y ≈ hφ·(P(s) − φ) + g·amp  ⇒  z = y + hφ·φ = hφ·Σ c_k s^k + g·amp.
          if (c.ch < 2) {
            const T hphi = c.ch == 0 ? amp_a * sn : amp_a * cp;
            const T ga = c.ch == 0 ? -cp : sn;
            const T z = c.y + hphi * c.phi;
            const T whh = hphi * hphi, whz = hphi * z, wha = hphi * ga;  // w = 1
            T sk = T(1);
            for (int kk = 0; kk <= deg; ++kk) {
              mom[kk] += whh * sk;
              bp[kk] += whz * sk;
              ca[kk] += wha * sk;
              sk *= c.s;
            }
            for (int kk = deg + 1; kk <= 2 * deg; ++kk) {
              mom[kk] += whh * sk;
              sk *= c.s;
            }
            aa += ga * ga;
            ba += ga * z;
          } else {
            T hphi, gr, gi;  // NOLINT(cppcoreguidelines-pro-type-member-init): both branches write them
            if (c.ch == 2) {
              hphi = amp_r * sn + amp_i * cp;
              gr = -cp;
              gi = sn;
            } else {
              hphi = amp_r * cp - amp_i * sn;
              gr = sn;
              gi = cp;
            }
            const T z = c.y + hphi * c.phi;
            const T wh = ws * hphi;
            const T whh = wh * hphi, whz = wh * z, whr = wh * gr, whi = wh * gi;
            T sk = T(1);
            for (int kk = 0; kk <= deg; ++kk) {
              mom[kk] += whh * sk;
              bp[kk] += whz * sk;
              cr[kk] += whr * sk;
              ci[kk] += whi * sk;
              sk *= c.s;
            }
            for (int kk = deg + 1; kk <= 2 * deg; ++kk) {
              mom[kk] += whh * sk;
              sk *= c.s;
            }
            const T wgr = ws * gr, wgi = ws * gi;
            rr += wgr * gr;
            ii += wgi * gi;
            ri += wgr * gi;
            br += wgr * z;
            bi += wgi * z;
          }
        }
        T h[kMaxParams][kMaxParams] = {};
        T b[kMaxParams] = {};
        for (int r = 0; r <= deg; ++r) {
          b[r] = bp[r];
          for (int q = 0; q <= r; ++q) h[r][q] = mom[r + q];
          h[deg + 1][r] = ca[r];
          h[deg + 2][r] = cr[r];
          h[deg + 3][r] = ci[r];
        }
        h[deg + 1][deg + 1] = aa;
        h[deg + 2][deg + 2] = rr;
        h[deg + 3][deg + 2] = ri;
        h[deg + 3][deg + 3] = ii;
        b[deg + 1] = ba;
        b[deg + 2] = br;
        b[deg + 3] = bi;
        h[deg + 1][deg + 1] += prior_p;
        b[deg + 1] += prior_p * mean_a;
        h[deg + 2][deg + 2] += prior_s;
        b[deg + 2] += prior_s * mean_r;
        h[deg + 3][deg + 3] += prior_s;
        b[deg + 3] += prior_s * mean_i;
        // A trace-relative ridge towards the previous iterate (Levenberg) keeps the solve defined
        // when a source carries no information; at convergence it vanishes, so the fixed point is
        // the least-squares solution itself.
        T tr = T(0);
        for (int r = 0; r < np; ++r) tr += h[r][r];
        const T ridge = tr * kRidgeRel + kRidgeAbs;
        x[deg + 1] = amp_a;
        x[deg + 2] = amp_r;
        x[deg + 3] = amp_i;
        for (int r = 0; r < np; ++r) {
          h[r][r] += ridge;
          b[r] += ridge * x[r];
          for (int q = r + 1; q < np; ++q) h[r][q] = h[q][r];
        }
        ok = solve_spd(h, b, np, x);
        if (!ok) break;
        amp_a = x[deg + 1];
        amp_r = x[deg + 2];
        amp_i = x[deg + 3];
        last_step = T(0);
        for (int n = 0; n < nc; ++n) {
          const T v = deg == kDegree ? horner<kDegree>(x, cv[n].s) : horner<0>(x, cv[n].s, deg);
          const T step = abs_(v - cv[n].phi);
          if (step > last_step) last_step = step;
          cv[n].phi = v;
        }
      }
      if (ok && !(amp_a > T(0))) ok = false;

      if (!ok) {
        out.flags |= kFlagCorrection;
        prev_valid_ = false;
        return out;
      }

      // The window's conversions as phase measurements about this fit, for the incremental
      // frames that follow.
      if (cfg_.incremental) {
        for (int i = lo; i <= hi; ++i) slot(i).pm_valid = false;
      }
    }

    // δ for the target's conversions: P(s_c) − P(0) (channels px py sx sy: g first unless use_m_).
    auto delta = [&](int ch) {
      const T s = sw[4 * (target - lo) + ch];
      // The reference conversion (gx): P(0) − P(0), without the Horner (fixed point: five products).
      if (std::numeric_limits<T>::is_exact && s == T(0)) return T(0);
      T v = T(0);
      if (deg == kDegree) {
        MWD_TRACK_UNROLL for (int kk = kDegree; kk >= 1; --kk) v = v * s + x[kk];  // the usual case
      } else {
        for (int kk = deg; kk >= 1; --kk) v = v * s + x[kk];
      }
      return v * s;
    };
    const int cg = use_m_ ? 2 : 0, cm = use_m_ ? 0 : 2;
    const T dgx = delta(cg), dgy = delta(cg + 1), dmx = delta(cm), dmy = delta(cm + 1);
    T gx = f.g.x(), gy = f.g.y(), mx = f.m.x(), my = f.m.y();
    bool dok = isfinite_(dgx) && isfinite_(dgy) && isfinite_(dmx) && isfinite_(dmy);
    if (dok) {
      dok = derotate_pair<T>(f.g.x(), f.g.y(), dgx, dgy, gx, gy);
      dok = derotate_pair<T>(f.m.x(), f.m.y(), dmx, dmy, mx, my) && dok;
    }
    if (!(dok && isfinite_(gx) && isfinite_(gy) && isfinite_(mx) && isfinite_(my))) {
      out.flags |= kFlagCorrection;
      prev_valid_ = false;
      return out;
    }
    out.g.x() = gx;
    out.g.y() = gy;
    out.m.x() = mx;
    out.m.y() = my;

    // Keep the fit for the next window's warm start (c0 wrapped: only increments matter).
    for (int kk = 0; kk <= deg; ++kk) prev_c_[kk] = x[kk];
    const T shift = abs_(prev_c_[0]) > pi<T>() ? prev_c_[0] - wrap_pi(prev_c_[0]) : T(0);
    if (shift != T(0)) {
      prev_c_[0] -= shift;
      for (int i = 0; i < count_; ++i) rebase(slot(i), shift);
    }
    prev_deg_ = deg;
    static_assert(kMaxParams == kDegree + 4, "fit_nodes' extrapolation in x[kDegree + 1 .. kDegree + 3]");
    if (nodes) {
      prev_s_end_ = node_end;
      for (int kk = 0; kk < 3; ++kk) prev_e_[kk] = x[kDegree + 1 + kk];
    } else {
      // Beyond the window's last conversion the fit is extrapolated by its second-order Taylor
      // polynomial there, not by the whole polynomial (whose high terms grow fast outside).
      T se = T(0);  // the latest instant is one of the newest frame's conversions
      for (int c = 4 * (nf - 1); c < 4 * nf; ++c)
        if (sw[c] > se) se = sw[c];
      T p0 = T(0), p1 = T(0), p2 = T(0);
      for (int kk = deg; kk >= 0; --kk) {
        p2 = p2 * se + p1;
        p1 = p1 * se + p0;
        p0 = p0 * se + prev_c_[kk];
      }
      prev_s_end_ = se;
      prev_e_[0] = p0 - prev_c_[0];
      prev_e_[1] = p1;
      prev_e_[2] = p2;
    }
    prev_t0_ns_ = t0;
    prev_inv_scale_ = inv_span;
    prev_norm_ = norm;
    prev_last_ns_ = slot(hi).f.t_ref_ns;
    prev_valid_ = true;

    // The amplitude prior from the corrected frame: a = |Zp*|, S = Zs*·conj(Zp*)/|Zp*|.
    {
      const T zx = -px_of(out), zy = py_of(out);
      const T n2 = zx * zx + zy * zy, wx = -sx_of(out), wy = sy_of(out);
      T mag, fr, fi;  // NOLINT(cppcoreguidelines-pro-type-member-init): both branches write them
      if constexpr (std::is_same_v<T, fixed::Q32>) {
        // One inverse root for the norm and the division (fixed::rsqrt_fast): not finite for 0.
        const T inv = fixed::rsqrt_fast(n2);
        mag = n2 * inv;
        fr = (wx * zx + wy * zy) * inv;
        fi = (wy * zx - wx * zy) * inv;
      } else {
        mag = sqrt_fast_(n2);
        divide_both(wx * zx + wy * zy, wy * zx - wx * zy, mag, fr, fi);
      }
      if (mag > T(0) && isfinite_(mag) && isfinite_(fr) && isfinite_(fi)) {
        const T fa = mag;
        if (amp_n_ < kAmpFrames) ++amp_n_;
        // 1/kAmpFrames is exact in every scalar (a power of two): no division once it is reached.
        static_assert((kAmpFrames & (kAmpFrames - 1)) == 0, "kAmpFrames is a power of two");
        constexpr T kAmpRate = k<T>(1.0 / kAmpFrames);
        const T al = amp_n_ == kAmpFrames ? kAmpRate : T(1) / static_cast<T>(amp_n_);
        amp_a_ += al * (fa - amp_a_);
        amp_r_ += al * (fr - amp_r_);
        amp_i_ += al * (fi - amp_i_);
        if (amp_n_ == 1) {
          amp_a_ = fa;
          amp_r_ = fr;
          amp_i_ = fi;
        }
      }
    }
    return out;
  }

  T px_of(const CorrectedFrame<T>& c) const { return use_m_ ? c.m.x() : c.g.x(); }
  T py_of(const CorrectedFrame<T>& c) const { return use_m_ ? c.m.y() : c.g.y(); }
  T sx_of(const CorrectedFrame<T>& c) const { return use_m_ ? c.g.x() : c.m.x(); }
  T sy_of(const CorrectedFrame<T>& c) const { return use_m_ ? c.g.y() : c.m.y(); }

  TrackConfig<T> cfg_{};
  /// The secondary triad's relative weight (σp/σs)², primary g (ws_g_) or m (ws_m_), once per
  /// tracker (their initialisers follow cfg_'s, which is declared first).
  T ws_g_ = (cfg_.sigma_g * cfg_.sigma_g) / (cfg_.sigma_m * cfg_.sigma_m);
  T ws_m_ = (cfg_.sigma_m * cfg_.sigma_m) / (cfg_.sigma_g * cfg_.sigma_g);
  Slot store_[kMaxFrames]{};
  /// The window as a ring of indices into store_: window frame i is store_[ring_[i]].
  std::uint8_t ring_[kMaxFrames] = {0, 1, 2, 3, 4, 5};
  static_assert(kMaxFrames == 6, "ring_ lists every slot once");
  int count_ = 0;
  int pending_ = 0;  ///< frames at the end of the buffer not yet emitted
  bool use_m_ = false;
  // The previous fit.
  bool prev_valid_ = false;
  T prev_c_[kDegree + 1] = {};
  int prev_deg_ = 0;
  std::int64_t prev_t0_ns_ = 0, prev_last_ns_ = 0;
  T prev_inv_scale_ = T(1);
  IntNorm prev_norm_{};  ///< Q31.32: the previous window's s from the integers (prev_s)
  T prev_s_end_ = T(1);  ///< s of the previous window's last conversion
  T prev_e_[3] = {};     ///< its Taylor coefficients there (the constant one less prev_c_[0])
  // The amplitude prior.
  int amp_n_ = 0;
  T amp_a_ = T(0), amp_r_ = T(0), amp_i_ = T(0);
  FrameQueue<T, kQueue> out_{};
};

}  // namespace mwd::algo
