// The directional module's job around the frame pipeline (issue S9): the motion state of every
// frame, a survey when the string comes to rest, and the drilling dynamics while it moves.
//
//   motion state   STATIC   the per-frame rate and the accelerometers' residual both below their
//                           thresholds (and the flow input, where there is one, off);
//                  ROTATING the mean rate over the last dynamics period above its threshold;
//                  SLIDING  everything else (torsion without rotation, a tool that moves).
//                  Both decisions have hysteresis; STATIC ends only after `static_exit_frames`
//                  frames in a row over an exit threshold (or at once when the flow comes on).
//   survey         after `settle_s` of STATIC (from its first frame), the vectors of `average_s`
//                  of frames are averaged and solved (inc, azi, tf, G, B, dip, temperature), with
//                  the standard deviations of the frames' angles and the QC flags; STABILITY when
//                  the averaged vectors' spread shows that the tool moved. One survey per quiet
//                  period; a period that ends in the settle time, ends while averaging, or sees a
//                  sensor fault gives none and is counted (short / moved / faulted).
//   dynamics       every `dynamics_period_s` (periods [kP, (k+1)P) of the probe's clock, by the
//                  frames' gx instants): mean rpm (+ when the toolface increases), the extremes
//                  of the per-frame rate over the last `ss_window_s` (kept as per-period
//                  extremes: exact, and W entries instead of a frame history), the stick-slip
//                  index over that window (0 unless the window's mean rate is above the ROTATING
//                  threshold), the lateral and axial vibration, the shock count.
//
// Residuals for the vibration: each frame's gx, gy, gz conversions against the gravity that the
// period's mean inclination and a smoothed toolface predict at their own instants. The smoothed
// toolface is a centred quadratic least-squares fit (Savitzky–Golay) of the unwrapped frame
// toolface over `vib_smooth_frames` frames, so the residuals lag by half that window; the
// gy instant is reached with the window's mean rate. Sums of g², g·cos φ̂, cos² φ̂ … are kept so
// that the period's mean inclination enters at the period's end, exactly.
//
// Everything per frame is in the pipeline's scalar T (the same bits on the MCUs as on the host);
// the records are converted to double once, when they are made. No heap, no exceptions, no I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "mwd/algo/channels.hpp"
#include "mwd/algo/fixed.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/algo/scalar.hpp"
#include "mwd/algo/static_solution.hpp"
#include "mwd/fw/pipeline.hpp"

namespace mwd::fw {

enum class MotionState : std::uint8_t { kStatic = 0, kSliding = 1, kRotating = 2 };
/// The flow input (a digital line: pumps on/off), or none on this board / in a replay.
enum class Flow : std::uint8_t { kOff = 0, kOn = 1, kNoInput = 3 };

constexpr const char* to_string(MotionState s) {
  return s == MotionState::kStatic ? "STATIC" : s == MotionState::kRotating ? "ROTATING" : "SLIDING";
}

/// Flags that mean a sensor or the sampling failed in a frame: such a frame disturbs a survey.
inline constexpr std::uint32_t kSensorFaultFlags =
    algo::kFlagGInvalid | algo::kFlagMInvalid | algo::kFlagSaturated | algo::kFlagMissing | algo::kFlagLate |
    algo::kFlagStuck | algo::kFlagSpike | algo::kFlagBrownout | algo::kFlagBadInput | algo::kFlagTimeOrder |
    algo::kFlagOverrun;
/// Flags under which a frame's toolface gives no rate.
inline constexpr std::uint32_t kNoRateFlags = kSensorFaultFlags | algo::kFlagTfUndefined;
/// The survey's own QC flags: the solution's QC of the averaged vectors, and what held for the frames.
inline constexpr std::uint32_t kSurveyFlagMask = algo::kFlagGTotal | algo::kFlagBTotal | algo::kFlagDip |
                                                 algo::kFlagGInvalid | algo::kFlagMInvalid |
                                                 algo::kFlagTfUndefined | algo::kFlagAziUndefined |
                                                 algo::kFlagStability | algo::kFlagTempRange |
                                                 algo::kFlagUncalibrated;

struct DirectionalConfig {
  double settle_s = 5.0;           ///< STATIC this long before averaging starts (0..600 s)
  double average_s = 2.0;          ///< frames averaged for a survey (0.1..25 s)
  double dynamics_period_s = 1.0;  ///< one dynamics record per period (0.1..60 s)
  double ss_window_s = 10.0;       ///< stick-slip window: a whole number of periods (1..NWindow of them)
  double static_rate_rpm = 3.0;       ///< STATIC starts: |per-frame rate| below this ...
  double static_exit_rate_rpm = 6.0;  ///< ... and ends above this
  double static_resid_g = 0.005;      ///< STATIC starts: |g − low-passed g| below this ...
  double static_exit_resid_g = 0.01;  ///< ... and ends above this
  std::uint16_t static_exit_frames = 3;  ///< frames in a row over an exit threshold that end STATIC
  double resid_tau_s = 0.1;           ///< time constant of the low-passed g of the STATIC residual
  double rotating_rpm = 10.0;         ///< ROTATING starts: |mean rpm over the period| above this ...
  double rotating_exit_rpm = 5.0;     ///< ... and ends below this
  double stability_g = 0.001;    ///< STABILITY: RMS spread of the averaged g over the frames above (g)
  double stability_nT = 150.0;   ///< ... or of the averaged m (nT)
  std::uint8_t vib_smooth_frames = 25;  ///< toolface smoothing window for the residuals (odd, 5..31)
};

/// The nearest integer of a value ≥ 0 (no libm: this header runs on every target).
constexpr std::int64_t round_nonneg(double v) {
  const auto i = static_cast<std::int64_t>(v);
  return v - static_cast<double>(i) >= 0.5 ? i + 1 : i;
}

/// nullptr if usable with a window of `max_window_periods` periods and a smoothing window of
/// `max_smooth_frames` frames, else what is wrong.
inline const char* validate(const DirectionalConfig& c, std::size_t max_window_periods,
                            std::size_t max_smooth_frames = 31) {
  auto finite = [](double v) { return v == v && v - v == 0.0; };
  if (!finite(c.settle_s) || c.settle_s < 0 || c.settle_s > 600) return "survey settle time must be within 0..600 s";
  if (!finite(c.average_s) || c.average_s < 0.1 || c.average_s > 25)
    return "survey averaging time must be within 0.1..25 s";
  if (!finite(c.dynamics_period_s) || c.dynamics_period_s < 0.1 || c.dynamics_period_s > 60)
    return "dynamics period must be within 0.1..60 s";
  if (!finite(c.ss_window_s) || c.ss_window_s < c.dynamics_period_s * 0.999999)
    return "stick-slip window must be at least one dynamics period";
  const double n = c.ss_window_s / c.dynamics_period_s;
  const auto r = static_cast<double>(round_nonneg(n));
  if (n - r > 1e-6 || r - n > 1e-6) return "stick-slip window must be a whole number of dynamics periods";
  if (r > static_cast<double>(max_window_periods)) {
    return "stick-slip window longer than this board keeps (see docs/directional.md)";
  }
  if (!finite(c.static_rate_rpm) || c.static_rate_rpm <= 0 || !finite(c.static_exit_rate_rpm) ||
      c.static_exit_rate_rpm < c.static_rate_rpm)
    return "STATIC rate thresholds must be > 0 with exit >= enter";
  if (!finite(c.static_resid_g) || c.static_resid_g <= 0 || !finite(c.static_exit_resid_g) ||
      c.static_exit_resid_g < c.static_resid_g || c.static_exit_resid_g > 1)
    return "STATIC residual thresholds must be within 0..1 g with exit >= enter";
  if (c.static_exit_frames < 1) return "STATIC exit count must be >= 1 frame";
  if (!finite(c.resid_tau_s) || c.resid_tau_s < 0.01 || c.resid_tau_s > 10) return "residual time constant 0.01..10 s";
  if (!finite(c.rotating_rpm) || c.rotating_rpm <= 0 || !finite(c.rotating_exit_rpm) ||
      c.rotating_exit_rpm > c.rotating_rpm || c.rotating_exit_rpm < 0)
    return "ROTATING thresholds must be > 0 with exit <= enter";
  if (!finite(c.stability_g) || c.stability_g <= 0 || !finite(c.stability_nT) || c.stability_nT <= 0)
    return "STABILITY thresholds must be > 0";
  if (c.vib_smooth_frames < 5 || c.vib_smooth_frames > max_smooth_frames || (c.vib_smooth_frames & 1u) == 0)
    return "vibration smoothing window must be odd, from 5 frames to what the board keeps (31; the M0 25)";
  return nullptr;
}

/// One survey, in engineering units (the surveys CSV and the MWD_SurveyRec* messages).
struct SurveyRecord {
  std::uint16_t number = 0;  ///< from 1; 0 = no record
  std::int64_t t_start_ns = 0, t_end_ns = 0;  ///< gx instants of the first and last averaged frames
  std::uint32_t frames = 0;
  double inc_deg = 0, azi_deg = 0, tf_deg = 0;
  double gtotal_g = 0, btotal_nT = 0, dip_deg = 0, temp_c = 0;
  double inc_sd_deg = 0, azi_sd_deg = 0, tf_sd_deg = 0;
  algo::ToolfaceType tf_type = algo::ToolfaceType::kGravity;
  std::uint32_t flags = 0;
};

/// One dynamics period (the dynamics CSV and the MWD_Dynamics* messages).
struct DynamicsRecord {
  std::int64_t t_end_ns = 0;  ///< end of the period
  MotionState state = MotionState::kSliding;
  Flow flow = Flow::kNoInput;
  double rpm = 0, rpm_min = 0, rpm_max = 0, stick_slip = 0;
  double lat_vib_g = 0, ax_vib_g = 0;
  std::uint32_t shocks = 0;
};

/// Why quiet periods gave no survey, and how many did.
struct SurveyCounters {
  std::uint32_t taken = 0;
  std::uint32_t short_periods = 0;  ///< STATIC ended within the settle time
  std::uint32_t moved = 0;          ///< STATIC ended while averaging
  std::uint32_t faulted = 0;        ///< a sensor-fault flag in the settle or averaging time
};

/// What a frame brings besides its result: the calibrated conversions it was solved from.
template <class T>
struct DirectionalSamples {
  std::uint32_t seq = 0;
  algo::Vec3<T> g = algo::Vec3<T>::Zero(), m = algo::Vec3<T>::Zero();  ///< g in g, m in B_ref units
  T temp_c = T(0);
  std::int64_t t_gx = 0, t_gy = 0, t_mx = 0, t_my = 0;
  bool accel_saturated = false;
  std::int64_t t_sat_ns = 0;  ///< first saturated accelerometer conversion
  Flow flow = Flow::kNoInput;
  bool valid = false;  ///< all six sensor channels present
  bool used = false;
};

/// NSurveys: survey records kept (REQUEST_SURVEY can resend those); NWindow: the most periods a
/// stick-slip window may span; NRing: the longest toolface smoothing window (frames). None
/// changes a result, only what is kept (validate() refuses a configuration that needs more).
template <class T, std::size_t NSurveys = 16, std::size_t NWindow = 60, std::size_t NRing = 31>
class Directional {
  static_assert(NSurveys >= 1 && NWindow >= 1 && NRing >= 5);

 public:
  static constexpr std::size_t kRing = NRing;
  static constexpr std::size_t kPending = 3;  ///< frames between sampling and result: the latency (2) + 1

  Directional(const DirectionalConfig& c, const PipelineConfig& pc)
      : cfg_(c),
        solver_(make_solver_config<T>(pc)),
        btotal_ref_(static_cast<T>(pc.ref.btotal_nT)),
        inv_b_ref_(static_cast<T>(1.0 / pc.ref.btotal_nT)),
        period_ns_(round_nonneg(c.dynamics_period_s * 1e9)),
        settle_ns_(round_nonneg(c.settle_s * 1e9)),
        average_ns_(round_nonneg(c.average_s * 1e9)),
        window_periods_(static_cast<std::size_t>(round_nonneg(c.ss_window_s / c.dynamics_period_s))),
        static_rate_(static_cast<T>(c.static_rate_rpm * kRadPerSPerRpm)),
        static_exit_rate_(static_cast<T>(c.static_exit_rate_rpm * kRadPerSPerRpm)),
        resid2_(static_cast<T>(c.static_resid_g * c.static_resid_g)),
        exit_resid2_(static_cast<T>(c.static_exit_resid_g * c.static_exit_resid_g)),
        inv_tau_(static_cast<T>(1.0 / c.resid_tau_s)),
        rot_enter_(static_cast<T>(c.rotating_rpm * kRadPerSPerRpm)),
        rot_exit_(static_cast<T>(c.rotating_exit_rpm * kRadPerSPerRpm)),
        stab_g2_(static_cast<T>(c.stability_g * c.stability_g)),
        stab_m2_(static_cast<T>((c.stability_nT / pc.ref.btotal_nT) * (c.stability_nT / pc.ref.btotal_nT))),
        // Savitzky–Golay quadratic smoothing at the centre of 2M+1 points: c_j = (A − 15 j²) / D,
        // A = 3(3M² + 3M − 1), D = (2M − 1)(2M + 1)(2M + 3).
        half_(static_cast<int>(c.vib_smooth_frames / 2)),
        sg_inv_d_(static_cast<T>(1.0 / ((2.0 * half_ - 1.0) * (2.0 * half_ + 1.0) * (2.0 * half_ + 3.0)))) {
    if (window_periods_ < 1) window_periods_ = 1;
    if (window_periods_ > NWindow) window_periods_ = NWindow;
    // Integers (|c_j| < 2¹² for M ≤ 15): exact in T as they were in double.
    const int M = half_, a = 3 * (3 * M * M + 3 * M - 1);
    for (int j = -half_; j <= half_; ++j) {
      const int k = j + half_;
      sg_c_[static_cast<std::size_t>(k)] = static_cast<SgCoef>(a - 15 * j * j);
    }
  }

  /// A frame as it enters the pipeline: its calibrated samples (and the flow input then).
  /// `accel_saturated`: an accelerometer conversion of the frame saturated, the first at t_sat_ns.
  void push_samples(const algo::FrameSamples<T>& s, Flow flow, bool accel_saturated = false,
                    std::int64_t t_sat_ns = 0) {
    using algo::Channel;
    DirectionalSamples<T>& d = pending_[pend_head_];
    pend_head_ = (pend_head_ + 1) % kPending;
    d.seq = s.seq;
    d.valid = s.has(Channel::gx) && s.has(Channel::gy) && s.has(Channel::gz) && s.has(Channel::mx) &&
              s.has(Channel::my) && s.has(Channel::mz);
    d.g = algo::Vec3<T>(s[Channel::gx], s[Channel::gy], s[Channel::gz]);
    d.m = algo::Vec3<T>(s[Channel::mx], s[Channel::my], s[Channel::mz]) * inv_b_ref_;
    d.temp_c = s.has(Channel::temp) ? s[Channel::temp] : T(0);
    d.t_gx = s.t(Channel::gx);
    d.t_gy = s.t(Channel::gy);
    d.t_mx = s.t(Channel::mx);
    d.t_my = s.t(Channel::my);
    d.accel_saturated = accel_saturated;
    d.used = true;
    d.t_sat_ns = t_sat_ns;
    d.flow = flow;
  }

  /// A frame's result (in order); `sol` is the solution the result was made from. Calls
  /// out.survey(const SurveyRecord&) when a survey is taken and out.dynamics(const DynamicsRecord&)
  /// when a period ends.
  template <class Out>
  void on_result(const FrameResult& r, const algo::Solution<T>& sol, Out& out) {
    const DirectionalSamples<T>* d = find(r.seq);
    const std::int64_t t = r.t_ref_ns;
    if (!have_period_) {
      period_end_ = period_end_after(t);
      have_period_ = true;
    }
    while (t >= period_end_) {
      close_period(out);
      const std::int64_t next = period_end_ + period_ns_;
      period_end_ = t >= next ? period_end_after(t) : next;
    }
    if (d) flow_ = d->flow;
    const bool fault = (r.flags & kSensorFaultFlags) != 0 || !d || !d->valid;
    // Shocks: saturated accelerometer conversions, one event per run, a new one after 50 ms quiet.
    if (d && d->accel_saturated) {
      constexpr std::int64_t kShockGapNs = 50'000'000;
      if (!have_sat_ || d->t_sat_ns - last_sat_ns_ > kShockGapNs) ++cur_.shocks;
      have_sat_ = true;
      last_sat_ns_ = d->t_sat_ns;
    }
    // Per-frame rate from the unwrapped toolface.
    bool have_rate = false;
    T rate = T(0);
    const bool tf_ok = !(r.flags & kNoRateFlags);
    if (tf_ok && have_prev_tf_ && sol.tf_type == prev_tf_type_) {
      const std::int64_t dt_ns = t - prev_t_;
      if (dt_ns > 0 && dt_ns < kMaxRateGapNs) {
        const T dphi = algo::wrap_pi<T>(sol.tf_rad - prev_tf_);
        const T dt_s = seconds(dt_ns);
        rate = algo::quot_(dphi, dt_s);
        have_rate = true;
        cur_.sum_dphi += dphi;
        cur_.sum_dt += dt_s;
        if (!cur_.have_rate || rate < cur_.rate_min) cur_.rate_min = rate;
        if (!cur_.have_rate || rate > cur_.rate_max) cur_.rate_max = rate;
        cur_.have_rate = true;
        unwrapped_ += dphi;
      }
    }
    if (tf_ok) {
      if (!have_rate) unwrapped_ = sol.tf_rad;  // a new track: start from this frame's toolface
      prev_tf_ = sol.tf_rad;
      prev_tf_type_ = sol.tf_type;
      prev_t_ = t;
      have_prev_tf_ = true;
    } else {
      have_prev_tf_ = false;
    }
    // STATIC residual: |g − low-passed g|.
    T resid2 = T(0);
    bool have_resid = false;
    if (d && d->valid && !fault) {
      if (have_lp_) {
        const algo::Vec3<T> e = d->g - g_lp_;
        resid2 = e.x() * e.x() + e.y() * e.y() + e.z() * e.z();
        have_resid = true;
        const std::int64_t dt_ns = t - lp_t_;
        T a = T(1);
        if (dt_ns > 0 && dt_ns < kMaxRateGapNs) {
          a = seconds(dt_ns) * inv_tau_;
          if (a > T(1)) a = T(1);
        }
        g_lp_ += e * a;
      } else {
        g_lp_ = d->g;
        have_lp_ = true;
      }
      lp_t_ = t;
    } else if (fault) {
      have_lp_ = false;
    }
    update_state(have_rate, rate, have_resid, resid2, fault);
    survey_step(r, sol, d, fault, out);
    vibration_step(r, d, fault);
  }

  MotionState state() const {
    return static_ ? MotionState::kStatic : rotating_ ? MotionState::kRotating : MotionState::kSliding;
  }
  const SurveyCounters& counters() const { return counters_; }
  /// Survey `number` (0 = the latest) if it is kept, else nullptr.
  const SurveyRecord* survey(std::uint16_t number) const {
    if (kept_ == 0) return nullptr;
    const std::size_t newest = (surv_head_ + NSurveys - 1) % NSurveys;
    if (number == 0) return &surveys_[newest];
    for (std::size_t i = 0; i < kept_; ++i) {
      const SurveyRecord& s = surveys_[(newest + NSurveys - i) % NSurveys];
      if (s.number == number) return &s;
    }
    return nullptr;
  }
  std::size_t surveys_kept() const { return kept_; }
  static constexpr std::size_t kSurveysKept = NSurveys;
  const DirectionalConfig& config() const { return cfg_; }

 private:
  static constexpr std::int64_t kMaxRateGapNs = 500'000'000;  ///< no rate across a gap this long
  static constexpr double kRadPerSPerRpm = 0.10471975511965977462;  ///< 2π/60

  struct Period {
    T sum_dphi = T(0), sum_dt = T(0);
    T rate_min = T(0), rate_max = T(0);
    bool have_rate = false;
    std::uint32_t shocks = 0;
    // Vibration sums over the frames whose residuals were formed in the period; ψ̂ the smoothed
    // magnetic toolface at the gx (x) and gy (y) instants.
    std::uint32_t nv = 0;
    T sxx = T(0), sxc = T(0), sxs = T(0);    // Σgx², Σgx·cos ψ̂x, Σgx·sin ψ̂x
    T cxx = T(0), sxx_s = T(0), pxx = T(0);  // Σcos² ψ̂x, Σsin² ψ̂x, Σsin ψ̂x cos ψ̂x
    T syy = T(0), syc = T(0), sys = T(0);
    T cyy = T(0), syy_s = T(0), pyy = T(0);
    T szz = T(0), sz = T(0);  // Σgz², Σgz
  };
  struct WindowEntry {
    T sum_dphi = T(0), sum_dt = T(0), rate_min = T(0), rate_max = T(0);
    bool have_rate = false;
  };
  struct RingEntry {
    T u = T(0);  ///< unwrapped magnetic toolface (rad), re-based by whole turns
    T gx = T(0), gy = T(0), gz = T(0);
    std::int64_t t_psi = 0;                ///< its instant
    std::int32_t dt_gx_ns = 0, dt_gy_ns = 0;  ///< the gx and gy conversions relative to it
  };

  /// Seconds from nanoseconds below 2^31 in T: a product with an exact integer, as every target does it.
  static T seconds(std::int64_t ns) {
    constexpr T kUsPerNs = algo::k<T>(1e-3), kSPerUs = algo::k<T>(1e-6);
    const std::int64_t c = clamp_i32(ns);
    const std::uint64_t m = static_cast<std::uint64_t>(c < 0 ? -c : c);
    // m/1000 by a product (no division on a Cortex-M0): within one of the quotient, the
    // remainder taking up the difference, so us·1000 + rem = m exactly.
    const auto us = static_cast<std::int32_t>(algo::fixed::detail::mul32x32(static_cast<std::uint32_t>(m), 4294968u) >> 32);
    // us·1000 ≤ m + 1000 < 2³²: the remainder in 32-bit words (no 64-bit product)
    const auto rem = static_cast<std::int32_t>(static_cast<std::uint32_t>(m) - static_cast<std::uint32_t>(us) * 1000u);
    const T v = (T(us) + T(rem) * kUsPerNs) * kSPerUs;
    return c < 0 ? -v : v;
  }

  std::int64_t period_end_after(std::int64_t t) const {
    // The end of the period [kP, (k+1)P) that holds t (t may be negative: floor).
    std::int64_t k = t / period_ns_;
    if (t < 0 && k * period_ns_ != t) --k;
    return (k + 1) * period_ns_;
  }

  const DirectionalSamples<T>* find(std::uint32_t seq) const {
    for (const auto& d : pending_)
      if (d.used && d.seq == seq) return &d;
    return nullptr;
  }

  void update_state(bool have_rate, T rate, bool have_resid, T resid2, bool fault) {
    if (flow_ == Flow::kOn) {
      static_ = false;
      exit_count_ = 0;
      return;
    }
    const T ar = have_rate ? algo::abs_(rate) : T(0);
    if (!static_) {
      if (have_rate && have_resid && !fault && ar < static_rate_ && resid2 < resid2_) {
        static_ = true;
        exit_count_ = 0;
      }
      return;
    }
    if (fault) return;  // a faulty frame says nothing about the motion (it disturbs the survey)
    const bool over = (have_rate && ar > static_exit_rate_) || (have_resid && resid2 > exit_resid2_);
    if (!over) {
      exit_count_ = 0;
    } else if (++exit_count_ >= cfg_.static_exit_frames) {
      static_ = false;
      exit_count_ = 0;
    }
  }

  // ---- survey ----------------------------------------------------------------------------------
  enum class Phase : std::uint8_t { kIdle, kSettle, kAverage, kDone };

  template <class Out>
  void survey_step(const FrameResult& r, const algo::Solution<T>& sol, const DirectionalSamples<T>* d, bool fault,
                   Out& out) {
    const std::int64_t t = r.t_ref_ns;
    if (!static_) {
      if (phase_ == Phase::kSettle) ++counters_.short_periods;
      if (phase_ == Phase::kAverage) ++counters_.moved;
      phase_ = Phase::kIdle;
      return;
    }
    if (phase_ == Phase::kIdle) {
      phase_ = Phase::kSettle;
      static_t0_ = t;
    }
    if (phase_ == Phase::kDone) return;
    if (fault) {
      ++counters_.faulted;
      phase_ = Phase::kDone;
      return;
    }
    if (phase_ == Phase::kSettle && t - static_t0_ >= settle_ns_) {
      phase_ = Phase::kAverage;
      acc_ = Accum{};
      acc_.t0 = t;
    }
    if (phase_ != Phase::kAverage) return;
    if (t - acc_.t0 >= average_ns_ && acc_.n > 0) {
      take_survey(out);
      phase_ = Phase::kDone;
      return;
    }
    accumulate(r, sol, *d);
  }

  struct Accum {
    std::uint32_t n = 0;
    std::int64_t t0 = 0, t_last = 0;
    algo::Vec3<T> g0 = algo::Vec3<T>::Zero(), m0 = algo::Vec3<T>::Zero();
    algo::Vec3<T> dg = algo::Vec3<T>::Zero(), dm = algo::Vec3<T>::Zero();  // Σ(g − g0), Σ(m − m0)
    T dg2 = T(0), dm2 = T(0);                                                // Σ|g − g0|², Σ|m − m0|²
    T temp = T(0);
    T inc0 = T(0), azi0 = T(0), tf0 = T(0);
    T si = T(0), sa = T(0), st = T(0), si2 = T(0), sa2 = T(0), st2 = T(0);  // angle deltas and squares
    std::uint32_t flags = 0;
  };

  void accumulate(const FrameResult& r, const algo::Solution<T>& sol, const DirectionalSamples<T>& d) {
    Accum& a = acc_;
    if (a.n == 0) {
      a.g0 = d.g;
      a.m0 = d.m;
      a.inc0 = sol.inc_rad;
      a.azi0 = sol.azi_rad;
      a.tf0 = sol.tf_rad;
    }
    const algo::Vec3<T> eg = d.g - a.g0, em = d.m - a.m0;
    a.dg += eg;
    a.dm += em;
    a.dg2 += eg.x() * eg.x() + eg.y() * eg.y() + eg.z() * eg.z();
    a.dm2 += em.x() * em.x() + em.y() * em.y() + em.z() * em.z();
    a.temp += d.temp_c;
    const T di = sol.inc_rad - a.inc0;
    const T da = algo::wrap_pi<T>(sol.azi_rad - a.azi0);
    const T dt = algo::wrap_pi<T>(sol.tf_rad - a.tf0);
    a.si += di, a.sa += da, a.st += dt;
    a.si2 += di * di, a.sa2 += da * da, a.st2 += dt * dt;
    a.flags |= r.flags;
    a.t_last = r.t_ref_ns;
    ++a.n;
  }

  static T spread(T sum, T sum2, T inv_n) {
    const T mean = sum * inv_n;
    T v = sum2 * inv_n - mean * mean;
    if (v < T(0)) v = T(0);
    return algo::sqrt_(v);
  }

  template <class Out>
  void take_survey(Out& out) {
    const Accum& a = acc_;
    const T inv_n = algo::recip_(T(static_cast<std::int32_t>(a.n)));
    const algo::Vec3<T> g = a.g0 + a.dg * inv_n;
    const algo::Vec3<T> m = a.m0 + a.dm * inv_n;
    // The spread of the averaged vectors: Σ|v − v̄|²/n = Σ|v − v0|²/n − |v̄ − v0|².
    const algo::Vec3<T> mg = a.dg * inv_n, mm = a.dm * inv_n;
    const T var_g = a.dg2 * inv_n - (mg.x() * mg.x() + mg.y() * mg.y() + mg.z() * mg.z());
    const T var_m = a.dm2 * inv_n - (mm.x() * mm.x() + mm.y() * mm.y() + mm.z() * mm.z());
    std::uint32_t flags = a.flags & (algo::kFlagTempRange | algo::kFlagUncalibrated);
    if (var_g > stab_g2_ || var_m > stab_m2_) flags |= algo::kFlagStability;
    const algo::Solution<T> s = algo::solve_static<T>(g, m, solver_, 0);
    flags |= s.flags & kSurveyFlagMask;
    constexpr T r2d = algo::kDegPerRad<T>, full = algo::k<T>(360.0);
    T azi = s.azi_rad * r2d, tf = s.tf_rad * r2d;
    if (azi >= full) azi -= full;
    if (tf >= full) tf -= full;
    SurveyRecord rec;
    number_ = static_cast<std::uint16_t>(number_ == 0xFFFFu ? 1u : number_ + 1u);
    rec.number = number_;
    rec.t_start_ns = a.t0;
    rec.t_end_ns = a.t_last;
    rec.frames = a.n;
    rec.inc_deg = static_cast<double>(s.inc_rad * r2d);
    rec.azi_deg = static_cast<double>(azi);
    rec.tf_deg = static_cast<double>(tf);
    rec.gtotal_g = static_cast<double>(s.gtotal_g);
    rec.btotal_nT = static_cast<double>(s.btotal_rel * btotal_ref_);
    rec.dip_deg = static_cast<double>(s.dip_rad * r2d);
    rec.temp_c = static_cast<double>(a.temp * inv_n);
    rec.inc_sd_deg = static_cast<double>(spread(a.si, a.si2, inv_n) * r2d);
    rec.azi_sd_deg = static_cast<double>(spread(a.sa, a.sa2, inv_n) * r2d);
    rec.tf_sd_deg = static_cast<double>(spread(a.st, a.st2, inv_n) * r2d);
    rec.tf_type = s.tf_type;
    rec.flags = flags;
    surveys_[surv_head_] = rec;
    surv_head_ = (surv_head_ + 1) % NSurveys;
    if (kept_ < NSurveys) ++kept_;
    ++counters_.taken;
    out.survey(rec);
  }

  // ---- vibration -------------------------------------------------------------------------------
  void vibration_step(const FrameResult& r, const DirectionalSamples<T>* d, bool fault) {
    // The smoothing window follows the magnetic toolface ψ = atan2(−my, mx): vibration does not
    // move it (it moves the gravity toolface by up to the vibration over the transverse gravity).
    // It restarts after a frame with a fault or without a transverse field.
    const bool ok = !fault && d && !(r.flags & (algo::kFlagMInvalid | algo::kFlagAziUndefined));
    constexpr T kMinTransverse = algo::k<T>(0.05);  // of B_ref: the field within 3° of the axis
    if (!ok || !algo::hypot_exceeds_(d->m.x(), d->m.y(), kMinTransverse)) {
      ring_n_ = 0;
      w_ = T(0);
      return;
    }
    // my is converted after mx: brought back to the mx instant with the last window's rate
    // (−my = A sin ψ, mx = A cos ψ: d(−my)/dt = ω·mx), so that ψ is the phase at t_mx.
    const T dt_m = seconds(d->t_my - d->t_mx);
    const T psi = algo::atan2_fast_(-d->m.y() - w_ * dt_m * d->m.x(), d->m.x());
    psi_u_ = ring_n_ == 0 ? psi : psi_u_ + algo::wrap_pi<T>(psi - psi_prev_);
    psi_prev_ = psi;
    // Keep the unwrapped angle within a few turns (whole turns: the angles are unchanged).
    constexpr T kFourPi = algo::k<T>(12.566370614359172954);
    if (psi_u_ > kFourPi || psi_u_ < -kFourPi) {
      const T shift = psi_u_ > T(0) ? kFourPi : -kFourPi;
      psi_u_ -= shift;
      for (auto& e : ring_) e.u -= shift;
    }
    RingEntry& e = ring_[ring_head_];
    ring_head_ = ring_index(ring_head_ + 1);
    e.u = psi_u_;
    e.gx = d->g.x();
    e.gy = d->g.y();
    e.gz = d->g.z();
    // ψ's instant: the mx conversion; the accelerometers' relative to it.
    e.t_psi = d->t_mx;
    e.dt_gx_ns = static_cast<std::int32_t>(clamp_i32(d->t_gx - e.t_psi));
    e.dt_gy_ns = static_cast<std::int32_t>(clamp_i32(d->t_gy - e.t_psi));
    const auto n = static_cast<std::size_t>(half_) * 2 + 1;
    if (ring_n_ < n) ++ring_n_;
    if (ring_n_ < n) return;
    // The window: entries newest−2M .. newest; its centre is the frame M back.
    const std::size_t newest = ring_index(ring_head_ + kRing - 1);
    const std::size_t oldest = ring_index(newest + kRing - (n - 1));
    const std::size_t centre = ring_index(newest + kRing - static_cast<std::size_t>(half_));
    const RingEntry& c = ring_[centre];
    const T psi_c = c.u + smoothed_offset(oldest, n, c.u) * sg_inv_d_;
    const std::int64_t span_ns = ring_[newest].t_psi - ring_[oldest].t_psi;
    if (span_ns <= 0 || span_ns >= kMaxRateGapNs) return;
    const T w = algo::quot_(ring_[newest].u - ring_[oldest].u, seconds(span_ns));
    w_ = w;
    T sx = T(0), cx = T(1), sy = T(0), cy = T(1);
    algo::sincos_fast_(algo::wrap_pi<T>(psi_c + w * seconds(c.dt_gx_ns)), sx, cx);
    algo::sincos_fast_(algo::wrap_pi<T>(psi_c + w * seconds(c.dt_gy_ns)), sy, cy);
    Period& p = cur_;
    p.sxx += c.gx * c.gx, p.sxc += c.gx * cx, p.sxs += c.gx * sx;
    p.cxx += cx * cx, p.sxx_s += sx * sx, p.pxx += sx * cx;
    p.syy += c.gy * c.gy, p.syc += c.gy * cy, p.sys += c.gy * sy;
    p.cyy += cy * cy, p.syy_s += sy * sy, p.pyy += sy * cy;
    p.szz += c.gz * c.gz, p.sz += c.gz;
    ++p.nv;
  }

  /// i mod kRing for i < 2·kRing (no division: the M0 has none).
  static std::size_t ring_index(std::size_t i) { return i >= kRing ? i - kRing : i; }

  /// Σ c_j·(u_j − u_c) over the window's n entries from `oldest`, in T. Fixed point: on the raw
  /// values, which is exact (the Q32 loop's bits: no product rounds, no sum reaches a rail) while
  /// every |u_j − u_c| < 2⁸ rad (the unwrapped angles of a window: a few turns); else the Q32 loop.
  T smoothed_offset(std::size_t oldest, std::size_t n, T uc) const {
    if constexpr (std::is_same_v<T, algo::fixed::Q32>) {
      const std::int64_t c = uc.raw();
      std::int64_t acc = 0;
      bool exact = hi_word(c) < (1u << 29);  // |u_c| < 2⁶¹: no difference below wraps
      for (std::size_t j = 0, i = oldest; exact && j < n; ++j, i = ring_index(i + 1)) {
        const auto d = static_cast<std::int64_t>(static_cast<std::uint64_t>(ring_[i].u.raw()) - static_cast<std::uint64_t>(c));
        const std::uint64_t mag = d < 0 ? 0 - static_cast<std::uint64_t>(d) : static_cast<std::uint64_t>(d);
        const std::int32_t k = sg_c_[j];
        const std::uint32_t km = k < 0 ? 0u - static_cast<std::uint32_t>(k) : static_cast<std::uint32_t>(k);
        const std::uint32_t hi = hi_word(mag);
        exact = hi < (1u << 8);
        // |k|·|d| < 2¹²·2⁴⁰: from the words, one 32×32 product
        const auto p = static_cast<std::int64_t>(algo::fixed::detail::mul32x32(static_cast<std::uint32_t>(mag), km) +
                                                 (static_cast<std::uint64_t>(hi * km) << 32));
        acc += (d < 0) != (k < 0) ? -p : p;
      }
      if (exact) return T::from_raw(acc);
      T q = T(0);
      for (std::size_t j = 0, i = oldest; j < n; ++j, i = ring_index(i + 1)) q += T(sg_c_[j]) * (ring_[i].u - uc);
      return q;
    } else {
      T acc = T(0);
      for (std::size_t j = 0, i = oldest; j < n; ++j, i = ring_index(i + 1)) acc += sg_c_[j] * (ring_[i].u - uc);
      return acc;
    }
  }

  /// The high word of a 64-bit value's magnitude bits (no 64-bit shift: a library call on the M0).
  static std::uint32_t hi_word(std::int64_t v) {
    const std::uint64_t m = v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
    return static_cast<std::uint32_t>(m >> 32);
  }
  static std::uint32_t hi_word(std::uint64_t m) { return static_cast<std::uint32_t>(m >> 32); }

  static std::int64_t clamp_i32(std::int64_t v) {
    return v > 2147483647 ? 2147483647 : v < -2147483647 ? -2147483647 : v;
  }

  // ---- the period's end ------------------------------------------------------------------------
  template <class Out>
  void close_period(Out& out) {
    constexpr T kRpmPerRadS = algo::k<T>(9.5492965855137201461);  // 60/(2π)
    const Period& p = cur_;
    DynamicsRecord rec;
    rec.t_end_ns = period_end_;
    T mean_rate = T(0);
    if (p.have_rate && p.sum_dt > T(0)) mean_rate = algo::quot_(p.sum_dphi, p.sum_dt);
    const T am = algo::abs_(mean_rate);
    rotating_ = p.have_rate && (rotating_ ? am > rot_exit_ : am > rot_enter_);
    // The window: this period and the W−1 before it.
    WindowEntry& we = window_[win_head_];
    win_head_ = (win_head_ + 1) % NWindow;
    we = WindowEntry{p.sum_dphi, p.sum_dt, p.rate_min, p.rate_max, p.have_rate};
    if (win_n_ < window_periods_) ++win_n_;
    T wmin = T(0), wmax = T(0), wdphi = T(0), wdt = T(0);
    bool any = false;
    for (std::size_t i = 0; i < win_n_; ++i) {
      const WindowEntry& x = window_[(win_head_ + NWindow - 1 - i) % NWindow];
      if (!x.have_rate) continue;
      if (!any || x.rate_min < wmin) wmin = x.rate_min;
      if (!any || x.rate_max > wmax) wmax = x.rate_max;
      wdphi += x.sum_dphi;
      wdt += x.sum_dt;
      any = true;
    }
    rec.rpm = static_cast<double>(mean_rate * kRpmPerRadS);
    rec.rpm_min = static_cast<double>(wmin * kRpmPerRadS);
    rec.rpm_max = static_cast<double>(wmax * kRpmPerRadS);
    // The index is the window's: 0 unless its mean rate is a rotation (a stall of seconds inside
    // a long stick-slip period is part of it, not the end of the rotation).
    if (any && wdt > T(0)) {
      const T wmean = algo::abs_(algo::quot_(wdphi, wdt));
      if (wmean > rot_enter_) rec.stick_slip = static_cast<double>(algo::quot_(wmax - wmin, wmean + wmean));
    }
    // Vibration: the residuals against the period's mean gravity, from the sums. The transverse
    // gravity is s·(−cos(ψ̂ + c), sin(ψ̂ + c)): the correlation Z = Σ(−gx)e^{−iψ̂x} + Σ i·gy e^{−iψ̂y}
    // ≈ n·s·e^{ic} gives both the offset c of the gravity toolface from the magnetic one and the
    // transverse gravity s (vibration averages out of it, not out of the frames' inclination);
    // the axial residual is against the period's mean gz. Then, with cos(ψ + c) expanded,
    // Σrx² = Σ(gx + s cos(ψ̂x + c))², Σry² = Σ(gy − s sin(ψ̂y + c))², Σrz² = Σ(gz − mean gz)².
    if (p.nv > 0) {
      const T inv_n = algo::recip_(T(static_cast<std::int32_t>(p.nv)));
      const T zr = (p.sys - p.sxc) * inv_n, zi = (p.sxs + p.syc) * inv_n;
      const T sg = algo::hypot_(zr, zi);  // s: each of the x and y terms carries s/2
      T cc = T(1), sc = T(0);
      if (sg > T(0)) algo::divide_both(zr, zi, sg, cc, sc);
      const T gxc = cc * p.sxc - sc * p.sxs;                                   // Σgx cos(ψ̂x + c)
      const T cos2 = cc * cc * p.cxx - T(2) * sc * cc * p.pxx + sc * sc * p.sxx_s;  // Σcos²(ψ̂x + c)
      const T gys = cc * p.sys + sc * p.syc;                                   // Σgy sin(ψ̂y + c)
      const T sin2 = cc * cc * p.syy_s + T(2) * sc * cc * p.pyy + sc * sc * p.cyy;  // Σsin²(ψ̂y + c)
      T rx = p.sxx + T(2) * sg * gxc + sg * sg * cos2;
      T ry = p.syy - T(2) * sg * gys + sg * sg * sin2;
      const T mz = p.sz * inv_n;
      T rz = p.szz * inv_n - mz * mz;
      if (rx < T(0)) rx = T(0);
      if (ry < T(0)) ry = T(0);
      if (rz < T(0)) rz = T(0);
      rec.lat_vib_g = static_cast<double>(algo::sqrt_((rx + ry) * inv_n));
      rec.ax_vib_g = static_cast<double>(algo::sqrt_(rz));
    }
    rec.shocks = p.shocks;
    rec.flow = flow_;
    rec.state = state();
    cur_ = Period{};
    out.dynamics(rec);
  }

  DirectionalConfig cfg_;
  algo::SolverConfig<T> solver_;
  T btotal_ref_, inv_b_ref_;
  std::int64_t period_ns_, settle_ns_, average_ns_;
  std::size_t window_periods_;
  T static_rate_{}, static_exit_rate_{}, resid2_{}, exit_resid2_{}, inv_tau_{}, rot_enter_{}, rot_exit_{};
  T stab_g2_{}, stab_m2_{};
  int half_;
  T sg_inv_d_;
  /// The coefficients: integers, kept as int32 in fixed point (int_times), as T otherwise.
  using SgCoef = std::conditional_t<std::is_same_v<T, algo::fixed::Q32>, std::int32_t, T>;
  std::array<SgCoef, kRing> sg_c_{};

  std::array<DirectionalSamples<T>, kPending> pending_{};
  std::size_t pend_head_ = 0;
  Flow flow_ = Flow::kNoInput;

  // state
  bool static_ = false, rotating_ = false;
  std::uint16_t exit_count_ = 0;
  // rate
  bool have_prev_tf_ = false;
  T prev_tf_ = T(0), unwrapped_ = T(0);
  algo::ToolfaceType prev_tf_type_ = algo::ToolfaceType::kGravity;
  std::int64_t prev_t_ = 0;
  // STATIC residual
  bool have_lp_ = false;
  algo::Vec3<T> g_lp_ = algo::Vec3<T>::Zero();
  std::int64_t lp_t_ = 0;
  // shocks
  bool have_sat_ = false;
  std::int64_t last_sat_ns_ = 0;
  // periods
  bool have_period_ = false;
  std::int64_t period_end_ = 0;
  Period cur_{};
  std::array<WindowEntry, NWindow> window_{};
  std::size_t win_head_ = 0, win_n_ = 0;
  // smoothing ring
  std::array<RingEntry, kRing> ring_{};
  std::size_t ring_head_ = 0, ring_n_ = 0;
  T psi_u_ = T(0), psi_prev_ = T(0);
  T w_ = T(0);  ///< the last smoothing window's mean rate (rad/s)
  // survey
  Phase phase_ = Phase::kIdle;
  std::int64_t static_t0_ = 0;
  Accum acc_{};
  std::array<SurveyRecord, NSurveys> surveys_{};
  std::size_t surv_head_ = 0, kept_ = 0;
  std::uint16_t number_ = 0;
  SurveyCounters counters_{};
};

}  // namespace mwd::fw
