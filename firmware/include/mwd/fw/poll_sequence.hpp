// Poll sequences: the order in which the sampler converts the channels. Table 1 of the thesis
// gives four variants (slots A0..A7); any custom order or subset is allowed.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "mwd/algo/channels.hpp"

namespace mwd::fw {

using algo::Channel;

struct PollSequence {
  std::array<Channel, algo::kNumChannels> slot{};
  std::uint8_t count = 0;

  constexpr bool contains(Channel c) const {
    for (std::uint8_t i = 0; i < count; ++i)
      if (slot[i] == c) return true;
    return false;
  }
  constexpr std::uint8_t mask() const {
    std::uint8_t m = 0;
    for (std::uint8_t i = 0; i < count; ++i) m = static_cast<std::uint8_t>(m | algo::bit(slot[i]));
    return m;
  }
  /// Slot position of channel c, or -1.
  constexpr int position(Channel c) const {
    for (std::uint8_t i = 0; i < count; ++i)
      if (slot[i] == c) return i;
    return -1;
  }
};

namespace detail {
using C = Channel;
}

/// Table 1: variant 1..4.
inline constexpr PollSequence kTable1[4] = {
    {{detail::C::gx, detail::C::gy, detail::C::gz, detail::C::mx, detail::C::my, detail::C::mz, detail::C::vsup,
      detail::C::temp},
     8},
    {{detail::C::gx, detail::C::gy, detail::C::mx, detail::C::my, detail::C::gz, detail::C::mz, detail::C::vsup,
      detail::C::temp},
     8},
    {{detail::C::gx, detail::C::mx, detail::C::gy, detail::C::my, detail::C::gz, detail::C::mz, detail::C::vsup,
      detail::C::temp},
     8},
    {{detail::C::gx, detail::C::mx, detail::C::gy, detail::C::my, detail::C::gz, detail::C::mz}, 6},
};

/// A poll sequence from "gx,gy,gz,..." (names of algo::kChannelNames). Returns nullptr on success,
/// else what is wrong. Every channel at most once; gx..mz all required.
inline const char* parse_poll_order(std::string_view text, PollSequence& out) {
  PollSequence p;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view name = text.substr(pos, end - pos);
    Channel c{};
    if (!algo::channel_from_name(name, c)) return "unknown channel in the order (use gx gy gz mx my mz vsup temp)";
    if (p.contains(c)) return "a channel appears twice in the order";
    p.slot[p.count++] = c;
    pos = end + 1;
  }
  if ((p.mask() & algo::kSensorMask) != algo::kSensorMask) return "the order must contain all of gx gy gz mx my mz";
  out = p;
  return nullptr;
}

}  // namespace mwd::fw
