// Typed packers for the probe's telemetry: one FrameResult (plus health figures) → CAN frames of
// messages.hpp. Header-only, no heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/can/messages.hpp"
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

/// The algo flag bit carried by the QC signal at `start` (MWD_SurveyQc bits 40..48 → flag bits
/// 0..8, bits 52..62 → flag bits 16..26).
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

inline Frame pack_survey_angles(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  const double v[] = {0,         0,         r.tf_type == algo::ToolfaceType::kMagnetic ? 1.0 : 0.0,
                      r.inc_deg, r.azi_deg, r.tf_deg};
  static_assert(std::size(kSigSurveyAngles) == std::size(v));
  return pack(Msg::kSurveyAngles, node, counter, v, std::size(v));
}

inline Frame pack_survey_field(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  const double v[] = {0, 0, r.gtotal_g, r.btotal_nT, r.dip_deg};
  static_assert(std::size(kSigSurveyField) == std::size(v));
  return pack(Msg::kSurveyField, node, counter, v, std::size(v));
}

inline Frame pack_survey_qc(std::uint8_t node, std::uint8_t counter, const FrameResult& r,
                            std::uint16_t survey_number, double temp_c) {
  constexpr const MessageDef& d = def(Msg::kSurveyQc);
  std::array<double, std::size(kSigSurveyQc)> v{};
  v[2] = survey_number;
  v[3] = temp_c;
  for (std::size_t i = 4; i < d.nsig; ++i)
    v[i] = static_cast<double>((r.flags >> qc_flag_bit(d.sig[i].start)) & 1u);
  return pack(Msg::kSurveyQc, node, counter, v.data(), v.size());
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
