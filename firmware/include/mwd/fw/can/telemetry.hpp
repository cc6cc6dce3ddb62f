// Typed packers for the probe's telemetry: one FrameResult (plus health figures) → CAN frames of
// messages.hpp. Header-only, no heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/can/messages.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/pipeline.hpp"

namespace mwd::fw::can {

enum class ProbeState : std::uint8_t { kIdle = 0, kSampling = 1, kFault = 2 };

/// What the telemetry reports besides the latest frame. Counters saturate at the field width.
struct Health {
  ProbeState state = ProbeState::kSampling;
  bool calibrated = true;
  double supply_v = 0;
  double temp_c = 0;
  std::uint32_t resets = 0;
  std::uint32_t rx_crc_errors = 0;
  std::uint64_t overruns = 0;
  std::uint64_t dropped_conversions = 0;
  std::uint64_t tx_dropped = 0;
};

/// Raw ADC codes of the latest frame (for the on-request diagnostics), indexed by algo::Channel.
struct RawCodes {
  std::array<std::int32_t, algo::kNumChannels> code{};
  std::uint32_t seq = 0;
};

/// Flags under which the toolface is not usable for steering.
inline constexpr std::uint32_t kTfInvalidFlags =
    algo::kFlagTfUndefined | algo::kFlagGInvalid | algo::kFlagMInvalid | algo::kFlagBadInput |
    algo::kFlagSaturated | algo::kFlagSpike | algo::kFlagStuck | algo::kFlagMissing;

/// The algo flag bit carried by the QC signal at `start` (MWD_StreamQc bits 40..49 → flag bits
/// 0..9, bits 52..62 → flag bits 16..26).
constexpr unsigned qc_flag_bit(unsigned start) {
  return start < 52 ? start - 40u : start - 36u;
}

constexpr double sat(std::uint64_t v, std::uint64_t max) {
  return static_cast<double>(v < max ? v : max);
}

inline Frame pack_fast_toolface(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  const double v[] = {0,
                      0,
                      r.tf_type == algo::ToolfaceType::kMagnetic ? 1.0 : 0.0,
                      (r.flags & kTfInvalidFlags) ? 0.0 : 1.0,
                      r.tf_deg,
                      r.inc_deg,
                      static_cast<double>(r.seq & 0xFFFFu)};
  static_assert(std::size(kSigFastToolface) == std::size(v));
  return pack(Msg::kFastToolface, node, counter, v, std::size(v));
}

inline Frame pack_stream_angles(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  const double v[] = {0,         0,         r.tf_type == algo::ToolfaceType::kMagnetic ? 1.0 : 0.0,
                      r.inc_deg, r.azi_deg, r.tf_deg};
  static_assert(std::size(kSigStreamAngles) == std::size(v));
  return pack(Msg::kStreamAngles, node, counter, v, std::size(v));
}

inline Frame pack_stream_field(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  const double v[] = {0, 0, r.gtotal_g, r.btotal_nT, r.dip_deg};
  static_assert(std::size(kSigStreamField) == std::size(v));
  return pack(Msg::kStreamField, node, counter, v, std::size(v));
}

inline Frame pack_stream_qc(std::uint8_t node, std::uint8_t counter, const FrameResult& r,
                            std::uint16_t stream_count, double temp_c) {
  constexpr const MessageDef& d = def(Msg::kStreamQc);
  std::array<double, std::size(kSigStreamQc)> v{};
  v[2] = stream_count;
  v[3] = temp_c;
  for (std::size_t i = 4; i < d.nsig; ++i)
    v[i] = static_cast<double>((r.flags >> qc_flag_bit(d.sig[i].start)) & 1u);
  return pack(Msg::kStreamQc, node, counter, v.data(), v.size());
}

/// The algo flag bit carried by the survey record's SQC signal at `start` (MWD_SurveyRecQc bits
/// 52..59 → flag bits 0..6 and 9 (STABILITY), 60 → 22 (TEMP_RANGE), 61 → 23 (UNCALIBRATED)).
constexpr unsigned survey_qc_flag_bit(unsigned start) {
  return start < 59 ? start - 52u : start == 59 ? 9u : start - 38u;
}

/// The six frames of a survey record, in their order (MWD_SurveyRecQc last). `counter(m)` gives
/// each message's E2E counter.
template <class Counter, class Push>
void pack_survey_record(std::uint8_t node, const SurveyRecord& s, Counter&& counter, Push&& push) {
  const double n = s.number;
  const double mtf = s.tf_type == algo::ToolfaceType::kMagnetic ? 1.0 : 0.0;
  const double t_end_s = 1e-9 * static_cast<double>(s.t_end_ns);
  const double span_s = 1e-9 * static_cast<double>(s.t_end_ns - s.t_start_ns);
  {
    const double v[] = {0, 0, n, s.inc_deg, s.azi_deg};
    static_assert(std::size(kSigSurveyRecAngles) == std::size(v));
    push(pack(Msg::kSurveyRecAngles, node, counter(Msg::kSurveyRecAngles), v, std::size(v)));
  }
  {
    const double v[] = {0, 0, n, s.tf_deg, mtf, s.temp_c};
    static_assert(std::size(kSigSurveyRecToolface) == std::size(v));
    push(pack(Msg::kSurveyRecToolface, node, counter(Msg::kSurveyRecToolface), v, std::size(v)));
  }
  {
    const double v[] = {0, 0, n, s.gtotal_g, s.btotal_nT};
    static_assert(std::size(kSigSurveyRecField) == std::size(v));
    push(pack(Msg::kSurveyRecField, node, counter(Msg::kSurveyRecField), v, std::size(v)));
  }
  {
    const double v[] = {0, 0, n, s.dip_deg, s.inc_sd_deg, s.tf_sd_deg};
    static_assert(std::size(kSigSurveyRecSpread) == std::size(v));
    push(pack(Msg::kSurveyRecSpread, node, counter(Msg::kSurveyRecSpread), v, std::size(v)));
  }
  {
    const double v[] = {0, 0, n, t_end_s, span_s};
    static_assert(std::size(kSigSurveyRecTime) == std::size(v));
    push(pack(Msg::kSurveyRecTime, node, counter(Msg::kSurveyRecTime), v, std::size(v)));
  }
  {
    constexpr const MessageDef& d = def(Msg::kSurveyRecQc);
    std::array<double, std::size(kSigSurveyRecQc)> v{};
    v[2] = n;
    v[3] = s.azi_sd_deg;
    v[4] = static_cast<double>(s.frames);
    for (std::size_t i = 5; i < d.nsig; ++i)
      v[i] = static_cast<double>((s.flags >> survey_qc_flag_bit(d.sig[i].start)) & 1u);
    push(pack(Msg::kSurveyRecQc, node, counter(Msg::kSurveyRecQc), v.data(), v.size()));
  }
}

/// The two frames of a dynamics period (MWD_DynamicsVib last).
template <class Counter, class Push>
void pack_dynamics(std::uint8_t node, const DynamicsRecord& r, Counter&& counter, Push&& push) {
  {
    const double v[] = {0,
                        0,
                        static_cast<double>(static_cast<std::uint8_t>(r.state)),
                        static_cast<double>(static_cast<std::uint8_t>(r.flow)),
                        r.rpm,
                        r.rpm_min,
                        r.rpm_max};
    static_assert(std::size(kSigDynamics) == std::size(v));
    push(pack(Msg::kDynamics, node, counter(Msg::kDynamics), v, std::size(v)));
  }
  {
    const double v[] = {0, 0, r.stick_slip, r.lat_vib_g, r.ax_vib_g, sat(r.shocks, 4095)};
    static_assert(std::size(kSigDynamicsVib) == std::size(v));
    push(pack(Msg::kDynamicsVib, node, counter(Msg::kDynamicsVib), v, std::size(v)));
  }
}

inline Frame pack_health(std::uint8_t node, std::uint8_t counter, const Health& h) {
  const double v[] = {0,
                      0,
                      static_cast<double>(static_cast<std::uint8_t>(h.state)),
                      h.calibrated ? 1.0 : 0.0,
                      h.supply_v,
                      h.temp_c,
                      sat(h.resets, 255),
                      sat(h.rx_crc_errors, 65535)};
  static_assert(std::size(kSigHealth) == std::size(v));
  return pack(Msg::kHealth, node, counter, v, std::size(v));
}

inline Frame pack_health_counters(std::uint8_t node, std::uint8_t counter, const Health& h) {
  const double v[] = {0, 0, sat(h.overruns, 65535), sat(h.dropped_conversions, 65535),
                      sat(h.tx_dropped, 65535)};
  static_assert(std::size(kSigHealthCounters) == std::size(v));
  return pack(Msg::kHealthCounters, node, counter, v, std::size(v));
}

/// One of the three raw-diagnostics messages (kRawG, kRawM, kRawAux). Codes clamp to 0..65535.
inline Frame pack_raw(Msg m, std::uint8_t node, std::uint8_t counter, const RawCodes& rc) {
  auto c = [&](algo::Channel ch) {
    return static_cast<double>(rc.code[static_cast<std::size_t>(algo::index(ch))]);
  };
  using algo::Channel;
  double v[5] = {0, 0, 0, 0, 0};
  if (m == Msg::kRawG) {
    v[2] = c(Channel::gx), v[3] = c(Channel::gy), v[4] = c(Channel::gz);
  } else if (m == Msg::kRawM) {
    v[2] = c(Channel::mx), v[3] = c(Channel::my), v[4] = c(Channel::mz);
  } else {
    m = Msg::kRawAux;
    v[2] = c(Channel::vsup), v[3] = c(Channel::temp), v[4] = static_cast<double>(rc.seq & 0xFFFFu);
  }
  return pack(m, node, counter, v, 5);
}

}  // namespace mwd::fw::can
