// Typed packers for the probe's telemetry: one FrameResult (plus health figures) → CAN frames of
// messages.hpp. Header-only, no heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/can/messages.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/pipeline.hpp"

namespace mwd::fw::can {

enum class ProbeState : std::uint8_t { kIdle = 0, kSampling = 1, kFault = 2 };

/// What the telemetry reports besides the latest frame, its supply and temperature in the probe's
/// scalar T (Health: double, the host tools'). Counters saturate at the field width.
template <class T>
struct HealthT {
  ProbeState state = ProbeState::kSampling;
  bool calibrated = true;
  T supply_v = T(0);
  T temp_c = T(0);
  std::uint32_t resets = 0;
  std::uint32_t rx_crc_errors = 0;
  std::uint64_t overruns = 0;
  std::uint64_t dropped_conversions = 0;
  std::uint64_t tx_dropped = 0;
};
using Health = HealthT<double>;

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

/// The algo flag bit carried by the survey record's SQC signal at `start` (MWD_SurveyRecQc bits
/// 52..59 → flag bits 0..6 and 9 (STABILITY), 60 → 22 (TEMP_RANGE), 61 → 23 (UNCALIBRATED)).
constexpr unsigned survey_qc_flag_bit(unsigned start) {
  return start < 59 ? start - 52u : start == 59 ? 9u : start - 38u;
}

/// A FrameResult's values as the host's double (what the packers without a T take).
inline ResultValues<double> values_of(const FrameResult& r) {
  ResultValues<double> v;
  v.inc_deg = r.inc_deg;
  v.azi_deg = r.azi_deg;
  v.tf_deg = r.tf_deg;
  v.gtotal_g = r.gtotal_g;
  v.btotal_nT = r.btotal_nT;
  v.dip_deg = r.dip_deg;
  return v;
}

namespace detail {
/// The flag bit that signal I of message M carries (BitOf of its start bit), a constant.
template <Msg M, std::size_t I, unsigned (*BitOf)(unsigned)>
inline constexpr unsigned kFlagBit = BitOf(def(M).sig[I].start);

/// Signals First.. of message M, one flag bit each, from `flags`.
template <Msg M, std::size_t First, unsigned (*BitOf)(unsigned), std::size_t... I>
void put_flag_bits(Packer<M>& p, std::uint32_t flags, std::index_sequence<I...> /*bits*/) {
  (p.template raw<First + I>((flags >> kFlagBit<M, First + I, BitOf>) & 1u), ...);
}
template <Msg M, std::size_t First, unsigned (*BitOf)(unsigned)>
void put_flag_bits(Packer<M>& p, std::uint32_t flags) {
  put_flag_bits<M, First, BitOf>(p, flags, std::make_index_sequence<def(M).nsig - First>{});
}
}  // namespace detail

// Every packer below takes the frame's values in the probe's scalar T (Packer::value: integer
// arithmetic for float and Q31.32); the overloads without them take a FrameResult's doubles.

template <class T>
Frame pack_fast_toolface(std::uint8_t node, std::uint8_t counter, const FrameResult& r, const ResultValues<T>& v) {
  static_assert(std::size(kSigFastToolface) == 7);
  Packer<Msg::kFastToolface> p(node);
  p.raw<2>(r.tf_type == algo::ToolfaceType::kMagnetic ? 1u : 0u);
  p.raw<3>((r.flags & kTfInvalidFlags) ? 0u : 1u);
  p.value<4>(v.tf_deg);
  p.value<5>(v.inc_deg);
  p.raw<6>(r.seq & 0xFFFFu);
  return p.finish(counter);
}
inline Frame pack_fast_toolface(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  return pack_fast_toolface(node, counter, r, values_of(r));
}

template <class T>
Frame pack_stream_angles(std::uint8_t node, std::uint8_t counter, const FrameResult& r, const ResultValues<T>& v) {
  static_assert(std::size(kSigStreamAngles) == 6);
  Packer<Msg::kStreamAngles> p(node);
  p.raw<2>(r.tf_type == algo::ToolfaceType::kMagnetic ? 1u : 0u);
  p.value<3>(v.inc_deg);
  p.value<4>(v.azi_deg);
  p.value<5>(v.tf_deg);
  return p.finish(counter);
}
inline Frame pack_stream_angles(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  return pack_stream_angles(node, counter, r, values_of(r));
}

template <class T>
Frame pack_stream_field(std::uint8_t node, std::uint8_t counter, const ResultValues<T>& v) {
  static_assert(std::size(kSigStreamField) == 5);
  Packer<Msg::kStreamField> p(node);
  p.value<2>(v.gtotal_g);
  p.value<3>(v.btotal_nT);
  p.value<4>(v.dip_deg);
  return p.finish(counter);
}
inline Frame pack_stream_field(std::uint8_t node, std::uint8_t counter, const FrameResult& r) {
  return pack_stream_field(node, counter, values_of(r));
}

template <class T>
Frame pack_stream_qc(std::uint8_t node, std::uint8_t counter, const FrameResult& r, std::uint16_t stream_count,
                     const T& temp_c) {
  Packer<Msg::kStreamQc> p(node);
  p.raw<2>(stream_count);
  p.value<3>(temp_c);
  detail::put_flag_bits<Msg::kStreamQc, 4, qc_flag_bit>(p, r.flags);
  return p.finish(counter);
}

/// The six frames of a survey record, in their order (MWD_SurveyRecQc last), on a probe whose
/// scalar is T (the record's doubles hold T values: Packer::record). `counter(m)` gives each
/// message's E2E counter.
template <class T = double, class Counter, class Push>
void pack_survey_record(std::uint8_t node, const SurveyRecord& s, Counter&& counter, Push&& push) {
  const std::int64_t n = s.number;
  const unsigned mtf = s.tf_type == algo::ToolfaceType::kMagnetic ? 1u : 0u;
  {
    static_assert(std::size(kSigSurveyRecAngles) == 5);
    Packer<Msg::kSurveyRecAngles> p(node);
    p.integer<2>(n);
    p.record<3, T>(s.inc_deg);
    p.record<4, T>(s.azi_deg);
    push(p.finish(counter(Msg::kSurveyRecAngles)));
  }
  {
    static_assert(std::size(kSigSurveyRecToolface) == 6);
    Packer<Msg::kSurveyRecToolface> p(node);
    p.integer<2>(n);
    p.record<3, T>(s.tf_deg);
    p.raw<4>(mtf);
    p.record<5, T>(s.temp_c);
    push(p.finish(counter(Msg::kSurveyRecToolface)));
  }
  {
    static_assert(std::size(kSigSurveyRecField) == 5);
    Packer<Msg::kSurveyRecField> p(node);
    p.integer<2>(n);
    p.record<3, T>(s.gtotal_g);
    p.record<4, T>(s.btotal_nT);
    push(p.finish(counter(Msg::kSurveyRecField)));
  }
  {
    static_assert(std::size(kSigSurveyRecSpread) == 6);
    Packer<Msg::kSurveyRecSpread> p(node);
    p.integer<2>(n);
    p.record<3, T>(s.dip_deg);
    p.record<4, T>(s.inc_sd_deg);
    p.record<5, T>(s.tf_sd_deg);
    push(p.finish(counter(Msg::kSurveyRecSpread)));
  }
  {
    static_assert(std::size(kSigSurveyRecTime) == 5);
    Packer<Msg::kSurveyRecTime> p(node);
    p.integer<2>(n);
    p.seconds_of_ns<3, T>(s.t_end_ns);
    p.seconds_of_ns<4, T>(s.t_end_ns - s.t_start_ns);
    push(p.finish(counter(Msg::kSurveyRecTime)));
  }
  {
    Packer<Msg::kSurveyRecQc> p(node);
    p.integer<2>(n);
    p.record<3, T>(s.azi_sd_deg);
    p.count<4>(s.frames);
    detail::put_flag_bits<Msg::kSurveyRecQc, 5, survey_qc_flag_bit>(p, s.flags);
    push(p.finish(counter(Msg::kSurveyRecQc)));
  }
}

/// The two frames of a dynamics period (MWD_DynamicsVib last), on a probe whose scalar is T.
template <class T = double, class Counter, class Push>
void pack_dynamics(std::uint8_t node, const DynamicsRecord& r, Counter&& counter, Push&& push) {
  {
    static_assert(std::size(kSigDynamics) == 7);
    Packer<Msg::kDynamics> p(node);
    p.integer<2>(static_cast<std::uint8_t>(r.state));
    p.integer<3>(static_cast<std::uint8_t>(r.flow));
    p.record<4, T>(r.rpm);
    p.record<5, T>(r.rpm_min);
    p.record<6, T>(r.rpm_max);
    push(p.finish(counter(Msg::kDynamics)));
  }
  {
    static_assert(std::size(kSigDynamicsVib) == 6);
    Packer<Msg::kDynamicsVib> p(node);
    p.record<2, T>(r.stick_slip);
    p.record<3, T>(r.lat_vib_g);
    p.record<4, T>(r.ax_vib_g);
    p.count<5>(r.shocks);
    push(p.finish(counter(Msg::kDynamicsVib)));
  }
}

template <class T>
Frame pack_health(std::uint8_t node, std::uint8_t counter, const HealthT<T>& h) {
  static_assert(std::size(kSigHealth) == 8);
  Packer<Msg::kHealth> p(node);
  p.integer<2>(static_cast<std::uint8_t>(h.state));
  p.raw<3>(h.calibrated ? 1u : 0u);
  p.value<4>(h.supply_v);
  p.value<5>(h.temp_c);
  p.count<6>(h.resets);
  p.count<7>(h.rx_crc_errors);
  return p.finish(counter);
}

template <class T>
Frame pack_health_counters(std::uint8_t node, std::uint8_t counter, const HealthT<T>& h) {
  static_assert(std::size(kSigHealthCounters) == 5);
  Packer<Msg::kHealthCounters> p(node);
  p.count<2>(h.overruns);
  p.count<3>(h.dropped_conversions);
  p.count<4>(h.tx_dropped);
  return p.finish(counter);
}

/// One of the three raw-diagnostics messages (kRawG, kRawM, kRawAux; another packs as kRawAux).
/// Codes clamp to 0..65535.
inline Frame pack_raw(Msg m, std::uint8_t node, std::uint8_t counter, const RawCodes& rc) {
  auto c = [&](algo::Channel ch) { return rc.code[static_cast<std::size_t>(algo::index(ch))]; };
  using algo::Channel;
  auto three = [&](auto& p, std::int64_t a, std::int64_t b, std::int64_t d) {
    p.template integer<2>(a);
    p.template integer<3>(b);
    p.template integer<4>(d);
    return p.finish(counter);
  };
  if (m == Msg::kRawG) {
    Packer<Msg::kRawG> p(node);
    return three(p, c(Channel::gx), c(Channel::gy), c(Channel::gz));
  }
  if (m == Msg::kRawM) {
    Packer<Msg::kRawM> p(node);
    return three(p, c(Channel::mx), c(Channel::my), c(Channel::mz));
  }
  Packer<Msg::kRawAux> p(node);
  return three(p, c(Channel::vsup), c(Channel::temp), static_cast<std::int64_t>(rc.seq & 0xFFFFu));
}

}  // namespace mwd::fw::can
