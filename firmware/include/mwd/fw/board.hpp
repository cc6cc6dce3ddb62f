// What a board tells the firmware about its analogue front end and its ADC timing. Each board
// folder (boards/<name>/) defines its constexpr BoardConfig; shared code never asks which board.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/channels.hpp"

namespace mwd::fw {

/// A channel's transfer function: value = (volts − offset_v) / volts_per_unit, in the channel's
/// unit (g, nT, V, °C).
struct ChannelAnalog {
  double offset_v;
  double volts_per_unit;
};

struct BoardConfig {
  const char* name;
  double vref_v;             ///< ADC reference: code_max ↔ vref_v
  std::int32_t code_max;     ///< full-scale code (2^bits − 1)
  std::array<std::uint8_t, algo::kNumChannels> mux_address;  ///< channel → mux input (A0..A7)
  std::array<ChannelAnalog, algo::kNumChannels> analog;
  std::int64_t settle_ns;      ///< after a mux switch, before the conversion is valid
  std::int64_t conversion_ns;  ///< one conversion
  std::int64_t late_tolerance_ns;  ///< a conversion later than its slot + this is LATE
  std::uint16_t stuck_frames;  ///< identical code this many frames running: STUCK (0: off)
  double vsup_min_v;           ///< supply below this: BROWNOUT

  constexpr std::int64_t slot_ns() const { return settle_ns + conversion_ns; }
};

/// Compile-time checks every board table must pass.
constexpr bool board_is_valid(const BoardConfig& b) {
  if (b.vref_v <= 0 || b.code_max < 255) return false;
  if (b.settle_ns < 0 || b.conversion_ns <= 0) return false;
  for (int i = 0; i < algo::kNumChannels; ++i) {
    if (b.mux_address[static_cast<std::size_t>(i)] > 7) return false;
    if (b.analog[static_cast<std::size_t>(i)].volts_per_unit == 0.0) return false;
    for (int j = 0; j < i; ++j)
      if (b.mux_address[static_cast<std::size_t>(i)] == b.mux_address[static_cast<std::size_t>(j)]) return false;
  }
  return true;
}

}  // namespace mwd::fw
