// The frame pipeline after calibration: physical samples → dynamic correction → solution → QC →
// one FrameResult in engineering units for telemetry and logs.
//
// The same object runs in the probe's sampling loop (fed by calibration) and in `mwd-sim replay`
// (fed by a sample log), so both produce identical frames from identical samples.
#pragma once

#include <cstdint>
#include <string_view>

#include "mwd/algo/channels.hpp"
#include "mwd/algo/conversion_track.hpp"
#if !defined(MWD_PIPELINE_NO_SMOOTH)
#include "mwd/algo/phase_smoother.hpp"
#endif
#include "mwd/algo/dynamic.hpp"
#include "mwd/algo/static_solution.hpp"

namespace mwd::fw {

using algo::Channel;

/// Dynamic-error correction methods (algo/dynamic.hpp). All refer the angles to the frame's gx
/// conversion instant.
///   none:     the static solution on the raw, skewed samples.
///   seed:     the thesis' norm-based correction (DOMAIN.md §4), for any poll sequence.
///   resample: phase-track resampler: every channel de-rotated to the gx instant with a cubic fit
///             of the toolface over four neighbouring frames. Latency one frame.
///   track:    conversion tracker: the toolface fitted (weighted Gauss–Newton, quintic over frames
///             n−3..n+2) to every transverse conversion at its own instant, then the same
///             de-rotation (algo/conversion_track.hpp). Latency two frames.
///   auto:     the best of ours (the firmware default): `track` in incremental mode (each
///             conversion linearised once; same accuracy in mwd-bench dynamic, a quarter of the
///             cost on an MCU; TrackConfig::incremental). Latency two frames.
/// A build with MWD_PIPELINE_NO_RESAMPLE (the Cortex-M0 image: 3 KiB of flash and 856 B of RAM it
/// has not got; docs/directional-mcu.md) has no `resample`: validate() refuses it (method_built).
enum class Method : std::uint8_t { kNone = 0, kSeed = 1, kResample = 2, kAuto = 3, kTrack = 4, kSmooth = 5 };

inline constexpr struct {
  Method m;
  std::string_view name;
} kMethodNames[] = {{Method::kNone, "none"}, {Method::kSeed, "seed"}, {Method::kResample, "resample"},
                    {Method::kTrack, "track"},  {Method::kSmooth, "smooth"},
                    {Method::kAuto, "auto"}};

#if defined(MWD_PIPELINE_NO_SMOOTH)
inline constexpr bool kSmoothBuilt = false;
#else
inline constexpr bool kSmoothBuilt = true;
#endif

#if defined(MWD_PIPELINE_NO_RESAMPLE)
inline constexpr bool kResampleBuilt = false;
#else
inline constexpr bool kResampleBuilt = true;
#endif

/// Whether this build has method m (validate() refuses one it has not).
constexpr bool method_built(Method m) {
  return (m != Method::kResample || kResampleBuilt) && (m != Method::kSmooth || kSmoothBuilt);
}

/// Frames a method holds back before its result comes out.
constexpr int latency_frames(Method m) {
  return m == Method::kResample                     ? 1
         : (m == Method::kTrack || m == Method::kAuto) ? algo::ConversionTracker<double>::kAhead
         : m == Method::kSmooth                        ? 2  // algo::PhaseSmoother::kAhead
                                                       : 0;
}

constexpr bool method_from_name(std::string_view s, Method& out) {
  for (const auto& e : kMethodNames) {
    if (e.name == s) {
      out = e.m;
      return true;
    }
  }
  return false;
}

constexpr std::string_view to_string(Method m) {
  for (const auto& e : kMethodNames) {
    if (e.m == m) return e.name;
  }
  return "?";
}

/// The survey reference: what the local field should be (from a geomagnetic model at the well).
struct ReferenceField {
  double gtotal_g = 1.0;
  double btotal_nT = 50000.0;
  double dip_deg = 60.0;
};

struct PipelineConfig {
  Method method = Method::kAuto;
  ReferenceField ref{};
  double gtotal_tol_g = 0.003;
  double btotal_tol_nT = 300.0;
  double dip_tol_deg = 0.25;
  double mtf_threshold_deg = 5.0;
  double vsup_min_v = 18.0;         ///< supply below this: BROWNOUT
  std::uint8_t expected_mask = 0xFF;  ///< channels of the poll sequence; one absent: MISSING
};

/// One output frame, in engineering units (what the frames CSV and the CAN survey carry).
struct FrameResult {
  /// The instant the angles refer to (the frame's reference conversion), ns on the probe's clock.
  /// Kept in integers: seconds in double are made where they are printed (on the M0 the
  /// conversion is ~400 instructions of soft double, outside the frame's work).
  std::int64_t t_ref_ns = 0;
  /// The same instant in seconds.
  double t_s() const { return 1e-9 * static_cast<double>(t_ref_ns); }
  /// t_ref_ns where it lies within ±9e18 ns, else 0 (a raw log can carry any instant): what the CAN
  /// timing adds a frame period to without overflowing.
  std::int64_t t_ref_ns_bounded() const {
    constexpr std::uint64_t kMaxNs = 9000000000000000000u;
    const auto u = static_cast<std::uint64_t>(t_ref_ns);
    return (t_ref_ns < 0 ? 0 - u : u) < kMaxNs ? t_ref_ns : 0;
  }
  double inc_deg = 0, azi_deg = 0, tf_deg = 0;
  double gtotal_g = 0, btotal_nT = 0, dip_deg = 0;
  algo::ToolfaceType tf_type = algo::ToolfaceType::kGravity;
  std::uint32_t flags = 0;
  std::uint32_t seq = 0;
};

/// A FrameResult's values in the pipeline's scalar, before their conversion to double: what the
/// probe's CAN packers read (fw/can/telemetry.hpp), so that no double arithmetic packs them.
template <class T>
struct ResultValues {
  T inc_deg = T(0), azi_deg = T(0), tf_deg = T(0);
  T gtotal_g = T(0), btotal_nT = T(0), dip_deg = T(0);
};

template <class T>
algo::SolverConfig<T> make_solver_config(const PipelineConfig& c) {
  algo::SolverConfig<T> s;
  s.mtf_threshold_rad = static_cast<T>(c.mtf_threshold_deg * 0.017453292519943295769);
  s.gtotal_ref_g = static_cast<T>(c.ref.gtotal_g);
  s.dip_ref_rad = static_cast<T>(c.ref.dip_deg * 0.017453292519943295769);
  s.gtotal_tol_g = static_cast<T>(c.gtotal_tol_g);
  s.btotal_tol_rel = static_cast<T>(c.btotal_tol_nT / c.ref.btotal_nT);
  s.dip_tol_rad = static_cast<T>(c.dip_tol_deg * 0.017453292519943295769);
  s.both_toolfaces = false;  // a frame reports one toolface (FrameResult::tf_deg)
  return s;
}

/// Checks a configuration; returns nullptr if it is usable, else what is wrong.
inline const char* validate(const PipelineConfig& c) {
  auto finite = [](double v) { return v == v && v - v == 0.0; };
  if (!finite(c.ref.gtotal_g) || c.ref.gtotal_g < 0.5 || c.ref.gtotal_g > 1.5)
    return "reference G-total must be within 0.5..1.5 g";
  if (!finite(c.ref.btotal_nT) || c.ref.btotal_nT < 1000.0 || c.ref.btotal_nT > 100000.0)
    return "reference B-total must be within 1000..100000 nT";
  if (!finite(c.ref.dip_deg) || c.ref.dip_deg < -90.0 || c.ref.dip_deg > 90.0)
    return "reference dip must be within -90..90 deg";
  if (!finite(c.gtotal_tol_g) || c.gtotal_tol_g <= 0) return "G-total tolerance must be > 0";
  if (!finite(c.btotal_tol_nT) || c.btotal_tol_nT <= 0) return "B-total tolerance must be > 0";
  if (!finite(c.dip_tol_deg) || c.dip_tol_deg <= 0) return "dip tolerance must be > 0";
  if (!finite(c.vsup_min_v) || c.vsup_min_v < 0) return "minimum supply must be >= 0 V";
  if ((c.expected_mask & algo::kSensorMask) != algo::kSensorMask) return "the poll sequence lacks a sensor channel";
  if (!finite(c.mtf_threshold_deg) || c.mtf_threshold_deg < 0 || c.mtf_threshold_deg > 90)
    return "MTF threshold must be within 0..90 deg";
  if (!method_built(c.method)) return "this method is not built into this image (resample, smooth: docs/directional-mcu.md)";
  return nullptr;
}

template <class T>
class Pipeline {
 public:
  explicit Pipeline(const PipelineConfig& cfg)
      : cfg_(cfg),
        solver_(make_solver_config<T>(cfg)),
        inv_b_ref_(static_cast<T>(1.0 / cfg.ref.btotal_nT)),
        btotal_ref_(static_cast<T>(cfg.ref.btotal_nT)),
        vsup_min_(static_cast<T>(cfg.vsup_min_v)),
        tracker_(track_config(cfg.method)) {
    seed_.gtotal_ref = static_cast<T>(cfg.ref.gtotal_g);
    seed_.btotal_ref = T(1);
  }

  const PipelineConfig& config() const { return cfg_; }

  /// Feeds one frame; `emit(const FrameResult&)` is called for every frame that is ready (for
  /// methods with a lag, an earlier frame). Frames come out in order, one per frame in.
  template <class Emit>
  void push(const algo::FrameSamples<T>& f, Emit&& emit) {
    algo::TimedFrame<T> tf = timed(f);
    mark_time_break(tf);
    switch (cfg_.method) {
      case Method::kNone: emit(solve(algo::uncorrected(tf))); break;
      case Method::kSeed: emit(solve(algo::correct_seed<T>(tf, seed_))); break;
      case Method::kResample: {
#if defined(MWD_PIPELINE_NO_RESAMPLE)
        // Not built in (validate() refuses it): should one get here, the frame passes through
        // uncorrected and says so, as across a break in time.
        tf.flags |= algo::kFlagCorrection;
        emit(solve(algo::uncorrected(tf)));
#else
        resampler_.push(tf);
        algo::CorrectedFrame<T> c;
        while (resampler_.pop(c)) emit(solve(c));
#endif
        break;
      }
      case Method::kSmooth: {
        smoother_.push(tf);
        algo::CorrectedFrame<T> c;
        while (smoother_.pop(c)) emit(solve(c));
        break;
      }
      case Method::kAuto:
        if (kSmoothBuilt && tf.usable && slow_slots(tf) != slow_) {
          // The converter's pace changed sides: what the other estimator holds goes out first.
          algo::CorrectedFrame<T> c;
          if (slow_) {
            smoother_.finish();
            while (smoother_.pop(c)) emit(solve(c));
          } else {
            tracker_.finish();
            while (tracker_.pop(c)) emit(solve(c));
          }
          slow_ = !slow_;
        }
        if (kSmoothBuilt && slow_) {
          smoother_.push(tf);
          algo::CorrectedFrame<T> c;
          while (smoother_.pop(c)) emit(solve(c));
          break;
        }
        [[fallthrough]];
      case Method::kTrack: {
        tracker_.push(tf);
        algo::CorrectedFrame<T> c;
        while (tracker_.pop(c)) emit(solve(c));
        break;
      }
    }
  }

  /// End of input: emits the frames still held back.
  template <class Emit>
  void finish(Emit&& emit) {
    algo::CorrectedFrame<T> c;
#if !defined(MWD_PIPELINE_NO_RESAMPLE)
    resampler_.finish();
    while (resampler_.pop(c)) emit(solve(c));
#endif
    tracker_.finish();
    while (tracker_.pop(c)) emit(solve(c));
    smoother_.finish();
    while (smoother_.pop(c)) emit(solve(c));
  }

  /// The solution of the frame last emitted (valid inside the emit callback): what the
  /// directional module works on, in T.
  const algo::Solution<T>& last_solution() const { return last_sol_; }
  /// The values of the frame last emitted in T (valid inside the emit callback): the doubles of
  /// its FrameResult before their conversion.
  const ResultValues<T>& last_values() const { return last_val_; }

  /// The static solution of one frame on its raw samples (method `none`), whatever the method.
  FrameResult process(const algo::FrameSamples<T>& f) { return solve(algo::uncorrected(timed(f))); }

 private:
  algo::TimedFrame<T> timed(const algo::FrameSamples<T>& f) const {
    algo::TimedFrame<T> tf;
    tf.flags = f.flags;
    if ((f.present & cfg_.expected_mask) != cfg_.expected_mask) tf.flags |= algo::kFlagMissing;
    if (f.has(Channel::vsup) && f[Channel::vsup] < vsup_min_) tf.flags |= algo::kFlagBrownout;
    tf.g = triad(f, Channel::gx);
    tf.m = triad(f, Channel::mx) * inv_b_ref_;
    for (std::size_t i = 0; i < 6; ++i) tf.t_ns[i] = f.t_ns[i];
    tf.t_ref_ns = f.has(Channel::gx) ? f.t(Channel::gx) : first_instant(f);
    tf.seq = f.seq;
    tf.usable = (f.present & algo::kSensorMask) == algo::kSensorMask && algo::all_finite(tf.g) &&
                algo::all_finite(tf.m) && !(tf.flags & (algo::kFlagSaturated | algo::kFlagSpike | algo::kFlagStuck));
    return tf;
  }

  /// No phase track across a break in time: the frame passes through uncorrected (flagged: under
  /// rotation its error is that of `none`) and the track starts again after it.
  void mark_time_break(algo::TimedFrame<T>& tf) {
    if (time_break(tf.t_ref_ns, tf.flags) && is_dynamic(cfg_.method)) {
      tf.usable = false;
      tf.flags |= algo::kFlagCorrection;
    }
  }

  /// The tracker's configuration, for its construction in place (a temporary tracker and its copy
  /// would be 3.2 KiB of stack on the M0).
  static algo::TrackConfig<T> track_config(Method m) {
    algo::TrackConfig<T> tc;
    tc.incremental = m == Method::kAuto;
    return tc;
  }

  /// Slow slots: the six sensor conversions (five slots apart in every Table 1 variant) span
  /// kSlowSpanNs or more, i.e. slots of 3 ms and up. There `auto` takes the phase smoother, below
  /// it the conversion tracker (mwd-bench dynamic: the tracker holds the simultaneous-sampling
  /// limit up to 2 ms and loses it at 5 ms, the smoother holds it at 5 and 10 ms).
  static constexpr std::int64_t kSlowSpanNs = 15'000'000;
  static bool slow_slots(const algo::TimedFrame<T>& tf) {
    std::int64_t lo = tf.t_ns[0], hi = tf.t_ns[0];
    for (std::int64_t t : tf.t_ns) {
      lo = t < lo ? t : lo;
      hi = t > hi ? t : hi;
    }
    return hi - lo >= kSlowSpanNs;
  }

  static constexpr bool is_dynamic(Method m) {
    return m == Method::kResample || m == Method::kTrack || m == Method::kAuto || m == Method::kSmooth;
  }

  /// A break in time: the clock went backwards (TIME_ORDER, from the sampler or the sample-log
  /// reader), the reference instant did not advance, or the frame came more than 2.5 frame
  /// spacings after the previous one (a stall, a forward clock jump, lost frames). The spacing
  /// is learnt from the frames themselves: slot jitter (±30 % tested) stays far below 2.5×.
  bool time_break(std::int64_t t_ref_ns, std::uint32_t flags) {
    bool brk = (flags & algo::kFlagTimeOrder) != 0;
    if (have_prev_t_) {
      const std::int64_t dt = t_ref_ns - prev_t_ref_ns_;
      if (dt <= 0 || (prev_dt_ns_ > 0 && 2 * dt > 5 * prev_dt_ns_)) brk = true;
      prev_dt_ns_ = brk ? 0 : dt;
    }
    prev_t_ref_ns_ = t_ref_ns;
    have_prev_t_ = true;
    return brk;
  }

  FrameResult solve(const algo::CorrectedFrame<T>& c) const {
    const algo::Solution<T> s = algo::solve_static<T>(c.g, c.m, solver_, c.flags);
    last_sol_ = s;
    FrameResult r = to_result(s);
    r.t_ref_ns = c.t_ref_ns;
    r.seq = c.seq;
    return r;
  }

  /// A triad from three consecutive channels; a missing component makes it the zero vector
  /// (invalid, flagged by the solver).
  static algo::Vec3<T> triad(const algo::FrameSamples<T>& f, Channel first) {
    const int i0 = algo::index(first);
    const std::uint8_t mask = static_cast<std::uint8_t>(0x7u << i0);
    if ((f.present & mask) != mask) return algo::Vec3<T>::Zero();
    const auto i = static_cast<std::size_t>(i0);
    return algo::Vec3<T>(f.value[i], f.value[i + 1], f.value[i + 2]);
  }

  static std::int64_t first_instant(const algo::FrameSamples<T>& f) {
    std::int64_t t = 0;
    bool any = false;
    for (int i = 0; i < algo::kNumChannels; ++i) {
      if ((f.present & (1u << i)) && (!any || f.t_ns[static_cast<std::size_t>(i)] < t)) {
        t = f.t_ns[static_cast<std::size_t>(i)];
        any = true;
      }
    }
    return t;
  }

  /// Degrees and nT in T, then one conversion each to double: float and double give the bits of
  /// their own arithmetic, and neither a float FPU (M4F) nor fixed point (M0) does a double
  /// product in software (~100 and ~300 instructions each). In float the product adds 6e-8
  /// relative (2e-5° at 360°, B-total 0.004 nT at 50 000 nT); in Q31.32 at most 2⁻³³ (1.2e-10°,
  /// nT) against the product in double.
  FrameResult to_result(const algo::Solution<T>& s) const {
    constexpr T r2d = algo::kDegPerRad<T>, full = algo::k<T>(360.0);  // compile-time constants
    FrameResult r;
    T azi = s.azi_rad * r2d, tf = s.tf_rad * r2d;
    // Rounding of a value just below 2π can give 360; keep the documented range.
    if (azi >= full) azi -= full;
    if (tf >= full) tf -= full;
    ResultValues<T>& v = last_val_;
    v.inc_deg = s.inc_rad * r2d;
    v.azi_deg = azi;
    v.tf_deg = tf;
    v.gtotal_g = s.gtotal_g;
    v.btotal_nT = s.btotal_rel * btotal_ref_;
    v.dip_deg = s.dip_rad * r2d;
    r.inc_deg = static_cast<double>(v.inc_deg);
    r.azi_deg = static_cast<double>(v.azi_deg);
    r.tf_deg = static_cast<double>(v.tf_deg);
    r.gtotal_g = static_cast<double>(v.gtotal_g);
    r.btotal_nT = static_cast<double>(v.btotal_nT);
    r.dip_deg = static_cast<double>(v.dip_deg);
    r.tf_type = s.tf_type;
    r.flags = s.flags;
    return r;
  }

  PipelineConfig cfg_;
  algo::SolverConfig<T> solver_;
  T inv_b_ref_;
  T btotal_ref_;  ///< reference B-total, nT
  T vsup_min_;
  algo::SeedConfig<T> seed_{};
#if !defined(MWD_PIPELINE_NO_RESAMPLE)
  algo::PhaseResampler<T> resampler_{};
#endif
  algo::ConversionTracker<T> tracker_{};
#if defined(MWD_PIPELINE_NO_SMOOTH)
  /// Not built in (the MCU images: its bank holds ~16 KiB of float state, and its cost there is
  /// not measured yet; docs/directional-mcu.md): validate() refuses `smooth`, and
  /// `auto` keeps the tracker at every slot.
  struct NoSmoother {
    void push(const algo::TimedFrame<T>&) {}
    void finish() {}
    bool pop(algo::CorrectedFrame<T>&) { return false; }
  } smoother_{};
#else
  algo::PhaseSmoother<T> smoother_{};
#endif
  bool slow_ = false;  ///< `auto`: the smoother has the track (slow slots)
  mutable algo::Solution<T> last_sol_{};
  mutable ResultValues<T> last_val_{};
  std::int64_t prev_t_ref_ns_ = 0;
  std::int64_t prev_dt_ns_ = 0;  ///< spacing of the last two frames; 0 = not known (start, after a break)
  bool have_prev_t_ = false;
};

}  // namespace mwd::fw
