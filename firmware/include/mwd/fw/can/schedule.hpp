// The periodic CAN schedule of the probe and its bus-load budget.
//
// Which message at which rate (defaults = messages.hpp period_ms):
//   MWD_FastToolface                          every fast_tf_ms   (10 ms)
//   MWD_StreamAngles, _StreamField, _StreamQc every stream_ms    (100 ms): the latest frame
//   MWD_SurveyRec* (6 frames)                 when a survey is taken, and on REQUEST_SURVEY:
//                                             budgeted at kSurveyBudgetPerS records per second
//   MWD_Dynamics, MWD_DynamicsVib             every dynamics period (1 s; budgeted at its
//                                             shortest, 0.1 s)
//   MWD_Health, MWD_HealthCounters            every health_s     (1 s)
//   MWD_RawG, _RawM, _RawAux                  every raw_ms       (0 = off; on request)
//   MWD_Command / MWD_CommandAck              sporadic: budgeted at kCommandBudgetPerS each
// The bus load is Σ worst-case frame bits (frame.hpp, incl. stuff bits) / period over that table;
// at the defaults it must stay ≤ kBusLoadBudget of 250 kbit/s (static_assert below, and tested).
// tick() only packs and queues: it never waits for the bus.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/fw/can/telemetry.hpp"
#include "mwd/fw/can/tx_queue.hpp"

namespace mwd::fw::can {

inline constexpr std::uint32_t kDefaultBitrate = 250000;
inline constexpr double kBusLoadBudget = 0.30;
inline constexpr double kCommandBudgetPerS = 10.0;  ///< commands (and as many acks) per second budgeted
inline constexpr double kSurveyBudgetPerS = 1.0;    ///< survey records (6 frames each) per second budgeted
inline constexpr double kDynamicsBudgetPerS = 10.0; ///< dynamics periods (2 frames each) per second budgeted

struct Rates {
  std::uint16_t fast_tf_ms = 10;  ///< 0 = off, else 2..10000
  std::uint16_t stream_ms = 100;  ///< 0 = off, else 20..60000
  std::uint8_t health_s = 1;      ///< 1..255
  std::uint16_t raw_ms = 0;       ///< 0 = off, else 20..10000
};

constexpr bool operator==(const Rates& a, const Rates& b) {
  return a.fast_tf_ms == b.fast_tf_ms && a.stream_ms == b.stream_ms && a.health_s == b.health_s &&
         a.raw_ms == b.raw_ms;
}

/// Checks the rates' ranges; nullptr if fine, else what is wrong. `param` gets the 1-based index
/// of the offending field (fast_tf, survey, health, raw).
constexpr const char* validate(const Rates& r, std::uint8_t* param = nullptr) {
  auto bad = [&](std::uint8_t p, const char* why) {
    if (param) *param = p;
    return why;
  };
  if (r.fast_tf_ms != 0 && (r.fast_tf_ms < 2 || r.fast_tf_ms > 10000))
    return bad(1, "fast toolface period 0 or 2..10000 ms");
  if (r.stream_ms != 0 && (r.stream_ms < 20 || r.stream_ms > 60000))
    return bad(2, "survey period 0 or 20..60000 ms");
  if (r.health_s < 1) return bad(3, "health period 1..255 s");
  if (r.raw_ms != 0 && (r.raw_ms < 20 || r.raw_ms > 10000))
    return bad(4, "raw diagnostics period 0 or 20..10000 ms");
  return nullptr;
}

/// Worst-case bits per second the schedule puts on the bus (all frames 8 bytes, 29-bit ids).
constexpr double bus_bits_per_s(const Rates& r) {
  const double f = frame_bits_worst(8, true);
  double bps = 0;
  if (r.fast_tf_ms) bps += f * 1000.0 / r.fast_tf_ms;
  if (r.stream_ms) bps += 3.0 * f * 1000.0 / r.stream_ms;
  if (r.health_s) bps += 2.0 * f / r.health_s;
  if (r.raw_ms) bps += 3.0 * f * 1000.0 / r.raw_ms;
  bps += 2.0 * f * kCommandBudgetPerS;
  bps += 6.0 * f * kSurveyBudgetPerS + 2.0 * f * kDynamicsBudgetPerS;
  return bps;
}

constexpr double bus_load(const Rates& r, std::uint32_t bitrate = kDefaultBitrate) {
  return bus_bits_per_s(r) / static_cast<double>(bitrate);
}

static_assert(bus_load(Rates{}) <= kBusLoadBudget, "default CAN schedule over its bus-load budget");

template <std::size_t N>
class Scheduler {
 public:
  Scheduler(std::uint8_t node, const Rates& r) : node_(static_cast<std::uint8_t>(node & 0x0Fu)), rates_(r) {}

  void set_rates(const Rates& r) {
    rates_ = r;
    started_ = false;  // restart the phases at the next tick
  }
  const Rates& rates() const { return rates_; }
  std::uint8_t node() const { return node_; }
  std::uint16_t stream_count() const { return stream_count_; }

  /// Queues whatever is due at `now_ns`. `frame` is the latest frame (nullptr: none yet, so
  /// nothing frame-based is sent) and `values` its values in the probe's scalar T, which the
  /// packers read (fw/can/telemetry.hpp). Never blocks; a full queue drops per TxQueue's rule.
  template <class T>
  void tick(std::int64_t now_ns, const FrameResult* frame, const ResultValues<T>* values, const HealthT<T>& health,
            const RawCodes* raw, TxQueue<N>& q) {
    if (!started_) {
      next_fast_ = next_survey_ = next_health_ = next_raw_ = now_ns;
      started_ = true;
    }
    if (frame && !values) frame = nullptr;
    if (frame && rates_.fast_tf_ms && due(now_ns, next_fast_, ms(rates_.fast_tf_ms)))
      push<Msg::kFastToolface>(q, pack_fast_toolface(node_, bump(Msg::kFastToolface), *frame, *values));
    const bool periodic_stream = rates_.stream_ms && due(now_ns, next_survey_, ms(rates_.stream_ms));
    if (frame && periodic_stream) {
      push<Msg::kStreamAngles>(q, pack_stream_angles(node_, bump(Msg::kStreamAngles), *frame, *values));
      push<Msg::kStreamField>(q, pack_stream_field(node_, bump(Msg::kStreamField), *values));
      push<Msg::kStreamQc>(q, pack_stream_qc(node_, bump(Msg::kStreamQc), *frame, stream_count_++, health.temp_c));
    }
    if (rates_.health_s && due(now_ns, next_health_, ms(1000u * rates_.health_s))) {
      HealthT<T> h = health;
      h.tx_dropped = q.dropped();
      push<Msg::kHealth>(q, pack_health(node_, bump(Msg::kHealth), h));
      push<Msg::kHealthCounters>(q, pack_health_counters(node_, bump(Msg::kHealthCounters), h));
    }
    if (raw && rates_.raw_ms && due(now_ns, next_raw_, ms(rates_.raw_ms))) {
      push<Msg::kRawG>(q, pack_raw(Msg::kRawG, node_, bump(Msg::kRawG), *raw));
      push<Msg::kRawM>(q, pack_raw(Msg::kRawM, node_, bump(Msg::kRawM), *raw));
      push<Msg::kRawAux>(q, pack_raw(Msg::kRawAux, node_, bump(Msg::kRawAux), *raw));
    }
  }
  /// The same from a FrameResult's doubles (the host tools).
  void tick(std::int64_t now_ns, const FrameResult* frame, const Health& health, const RawCodes* raw, TxQueue<N>& q) {
    const ResultValues<double> v = frame ? values_of(*frame) : ResultValues<double>{};
    tick<double>(now_ns, frame, frame ? &v : nullptr, health, raw, q);
  }

  /// Queues the six frames of a survey record (when taken, or resent on request), packed as a
  /// probe whose scalar is T does.
  template <class T = double>
  void send_survey(const SurveyRecord& rec, TxQueue<N>& q) {
    pack_survey_record<T>(node_, rec, [&](Msg m) { return bump(m); }, [&](const Frame& f) { push_any(q, f); });
  }
  /// Queues the two frames of a dynamics period.
  template <class T = double>
  void send_dynamics(const DynamicsRecord& rec, TxQueue<N>& q) {
    pack_dynamics<T>(node_, rec, [&](Msg m) { return bump(m); }, [&](const Frame& f) { push_any(q, f); });
  }

 private:
  static constexpr std::int64_t ms(std::uint32_t v) { return static_cast<std::int64_t>(v) * 1000000; }

  /// True if `next` has come; advances it by one period (or, after a stall of more than one
  /// period, re-phases to now so no burst of catch-up frames follows).
  static bool due(std::int64_t now, std::int64_t& next, std::int64_t period) {
    if (now < next) return false;
    next += period;
    if (next <= now) next = now + period;
    return true;
  }

  std::uint8_t bump(Msg m) {
    auto& c = counter_[static_cast<std::size_t>(m)];
    const std::uint8_t v = c;
    c = static_cast<std::uint8_t>((c + 1u) & 0x0Fu);
    return v;
  }

  /// A frame of message M, queued at its function code's priority (a drop is counted by the queue).
  template <Msg M>
  static void push(TxQueue<N>& q, const Frame& f) {
    constexpr std::uint8_t kPrio = def(M).function;
    (void)q.push(f, kPrio);
  }
  /// A frame of ours, its priority from its id (the function code: bits 4..11).
  static void push_any(TxQueue<N>& q, const Frame& f) {
    (void)q.push(f, static_cast<std::uint8_t>((f.id >> 4) & 0xFFu));
  }

  std::uint8_t node_;
  Rates rates_;
  std::array<std::uint8_t, kNumMsgs> counter_{};
  std::int64_t next_fast_ = 0, next_survey_ = 0, next_health_ = 0, next_raw_ = 0;
  std::uint16_t stream_count_ = 0;
  bool started_ = false;
};

}  // namespace mwd::fw::can
