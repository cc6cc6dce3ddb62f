// Configuration commands from the surface (MWD_Command) → acknowledgement (MWD_CommandAck) and,
// only when the command is valid and the probe is in a state that allows it, a new configuration.
//
// Checks, in this order (the first failure is the ack's AckResult; nothing is changed):
//   BAD_LENGTH    dlc != 8
//   BAD_CRC       E2E CRC wrong (counted in rx_crc_errors)
//   REPEATED      same E2E counter as the last accepted-for-processing command (a duplicate)
//   UNKNOWN_COMMAND
//   OUT_OF_RANGE  a parameter outside its DBC range or rule (AckDetail = 1-based parameter);
//                 REQUEST_SURVEY of a survey number the probe does not keep (0 = the latest: none yet)
//   BUS_LOAD      SET_RATES that would put the schedule over its bus-load budget
//   UNSAFE_STATE  a configuration command (poll sequence, method, reference field/gravity)
//                 while the probe is not IDLE
// Rates, raw diagnostics, survey requests and mode changes are accepted in any state.
// Pure logic: no I/O, no heap; the caller applies `config` / `state` when `applied`.
#pragma once

#include <cstdint>

#include "mwd/fw/can/schedule.hpp"
#include "mwd/fw/can/telemetry.hpp"
#include "mwd/fw/pipeline.hpp"

namespace mwd::fw::can {

struct ProbeConfig {
  std::uint8_t poll_variant = 1;  ///< Table 1 variant 1..4
  Method method = Method::kAuto;
  ReferenceField ref{};
  Rates rates{};
  ProbeState mode = ProbeState::kSampling;
};

/// The survey records a probe keeps: numbers newest−count+1 .. newest (from 1, wrapping 65535 → 1).
struct SurveyRange {
  std::uint16_t newest = 0;
  std::uint16_t count = 0;
  constexpr bool has(std::uint16_t n) const {
    if (count == 0) return false;
    if (n == 0) return true;
    const unsigned d = newest >= n ? unsigned(newest) - n : unsigned(newest) + 65535u - n;
    return d < count;
  }
};

struct CommandOutcome {
  bool for_us = false;  ///< an MWD_Command for this node (else: ignore, no ack)
  Frame ack{};          ///< valid when for_us
  AckResult result = AckResult::kUnknownCommand;
  bool applied = false;  ///< config changed (or the action was taken)
  bool survey_requested = false;
  std::uint16_t survey_number = 0;  ///< REQUEST_SURVEY: the record to resend (0 = the latest)
  ProbeConfig config{};  ///< the configuration after the command (== input unless applied)
};

#if !defined(MWD_CAN_NO_TEXT) && !defined(MWD_CAN_NO_COMMANDS)
/// Reads a command's parameters by their signal names (signal_index): not on a build without the
/// table's texts or the command messages' signals (MWD_CAN_NO_TEXT, MWD_CAN_NO_COMMANDS: the MCU
/// images, which take no commands; messages.hpp).
class CommandProcessor {
 public:
  explicit CommandProcessor(std::uint8_t node) : node_(static_cast<std::uint8_t>(node & 0x0Fu)) {}

  CommandOutcome process(const Frame& f, ProbeState state, const ProbeConfig& cfg, SurveyRange surveys = {}) {
    CommandOutcome o;
    o.config = cfg;
    std::uint8_t node = 0;
    const MessageDef* d = lookup(f.id, f.extended, node);
    if (!d || d->msg != Msg::kCommand || node != node_) return o;
    o.for_us = true;
    const MessageDef& cd = def(Msg::kCommand);
    const auto code = f.dlc >= 3 ? f.data[2] : std::uint8_t{0};
    const std::uint8_t counter = f.dlc >= 2 ? e2e_counter(f) : std::uint8_t{0};
    std::uint8_t detail = 0;
    AckResult r = check(f, cd, code, counter, state, cfg, surveys, o, detail);
    if (r == AckResult::kAccepted) {
      o.applied = true;
    } else {
      o.config = cfg;
      o.survey_requested = false;
    }
    o.result = r;
    const ProbeState after = o.applied ? o.config.mode : state;
    const double v[] = {0,
                        0,
                        static_cast<double>(code),
                        static_cast<double>(static_cast<std::uint8_t>(r)),
                        static_cast<double>(counter),
                        static_cast<double>(detail),
                        static_cast<double>(static_cast<std::uint8_t>(after))};
    o.ack = pack(Msg::kCommandAck, node_, bump(), v, std::size(v));
    return o;
  }

  std::uint32_t rx_crc_errors() const { return rx_crc_errors_; }

 private:
  AckResult check(const Frame& f, const MessageDef& cd, std::uint8_t code, std::uint8_t counter,
                  ProbeState state, const ProbeConfig& cfg, SurveyRange surveys, CommandOutcome& o,
                  std::uint8_t& detail) {
    if (f.dlc != cd.dlc) return AckResult::kBadLength;
    if (!e2e_crc_ok(f)) {
      ++rx_crc_errors_;
      return AckResult::kBadCrc;
    }
    if (last_counter_ == counter) return AckResult::kRepeated;
    last_counter_ = counter;
    auto phys = [&](const char* name) {
      return unpack(cd, static_cast<std::size_t>(signal_index(cd, name)), f);
    };
    auto in_range = [&](const char* name) {
      const SignalDef& s = cd.sig[static_cast<std::size_t>(signal_index(cd, name))];
      const double v = phys(name);
      return v >= s.min - 1e-9 && v <= s.max + 1e-9;
    };
    ProbeConfig& n = o.config;
    bool config_cmd = false;
    switch (static_cast<CommandCode>(code)) {
      case CommandCode::kSetPollSequence:
        if (!in_range("PollVariant")) return detail = 1, AckResult::kOutOfRange;
        n.poll_variant = static_cast<std::uint8_t>(phys("PollVariant"));
        config_cmd = true;
        break;
      case CommandCode::kSetMethod:
        if (!in_range("Method")) return detail = 1, AckResult::kOutOfRange;
        n.method = static_cast<Method>(static_cast<std::uint8_t>(phys("Method")));
        config_cmd = true;
        break;
      case CommandCode::kSetReferenceField:
        if (!in_range("RefBTotal")) return detail = 1, AckResult::kOutOfRange;
        if (!in_range("RefDip")) return detail = 2, AckResult::kOutOfRange;
        n.ref.btotal_nT = phys("RefBTotal");
        n.ref.dip_deg = phys("RefDip");
        config_cmd = true;
        break;
      case CommandCode::kSetReferenceGravity:
        if (!in_range("RefGTotal")) return detail = 1, AckResult::kOutOfRange;
        n.ref.gtotal_g = phys("RefGTotal");
        config_cmd = true;
        break;
      case CommandCode::kSetRates: {
        Rates r;
        r.fast_tf_ms = static_cast<std::uint16_t>(phys("FastTfPeriod"));
        r.stream_ms = static_cast<std::uint16_t>(phys("StreamPeriod"));
        r.health_s = static_cast<std::uint8_t>(phys("HealthPeriod"));
        r.raw_ms = cfg.rates.raw_ms;
        if (validate(r, &detail)) return AckResult::kOutOfRange;
        if (bus_load(r) > kBusLoadBudget) return AckResult::kBusLoad;
        n.rates = r;
        break;
      }
      case CommandCode::kRequestSurvey: {
        const auto number = static_cast<std::uint16_t>(phys("SurveyNumber"));
        if (!surveys.has(number)) return detail = 1, AckResult::kOutOfRange;
        o.survey_requested = true;
        o.survey_number = number;
        break;
      }
      case CommandCode::kSetRawDiag: {
        Rates r = cfg.rates;
        r.raw_ms = static_cast<std::uint16_t>(phys("RawDiagPeriod"));
        if (validate(r, &detail)) return detail = 1, AckResult::kOutOfRange;
        if (bus_load(r) > kBusLoadBudget) return AckResult::kBusLoad;
        n.rates = r;
        break;
      }
      case CommandCode::kSetMode:
        if (!in_range("ProbeMode")) return detail = 1, AckResult::kOutOfRange;
        n.mode = phys("ProbeMode") > 0.5 ? ProbeState::kSampling : ProbeState::kIdle;
        break;
      case CommandCode::kNone:
      default:
        return AckResult::kUnknownCommand;
    }
    if (config_cmd && state != ProbeState::kIdle) return AckResult::kUnsafeState;
    // Belt and braces: the resulting pipeline configuration must pass the firmware's own check.
    if (config_cmd) {
      PipelineConfig pc;
      pc.method = n.method;
      pc.ref = n.ref;
      if (validate(pc)) return detail = 1, AckResult::kOutOfRange;
    }
    return AckResult::kAccepted;
  }

  std::uint8_t bump() {
    const std::uint8_t v = ack_counter_;
    ack_counter_ = static_cast<std::uint8_t>((ack_counter_ + 1u) & 0x0Fu);
    return v;
  }

  std::uint8_t node_;
  std::uint8_t ack_counter_ = 0;
  int last_counter_ = -1;
  std::uint32_t rx_crc_errors_ = 0;
};

/// Builds a command frame (surface side; also used by tests). `params` are the physical values of
/// the command's own parameters in table order (e.g. RefBTotal, RefDip for SET_REFERENCE_FIELD).
inline Frame make_command(std::uint8_t node, std::uint8_t counter, CommandCode code,
                          const double* params = nullptr, std::size_t nparams = 0) {
  const MessageDef& d = def(Msg::kCommand);
  std::array<double, std::size(kSigCommand)> v{};
  v[2] = static_cast<double>(static_cast<std::uint8_t>(code));
  std::size_t k = 0;
  for (std::size_t i = 3; i < d.nsig; ++i)
    if (d.sig[i].mux == static_cast<std::int16_t>(code) && k < nparams) v[i] = params[k++];
  return pack(Msg::kCommand, node, counter, v.data(), v.size());
}
#endif  // !MWD_CAN_NO_TEXT && !MWD_CAN_NO_COMMANDS

}  // namespace mwd::fw::can
