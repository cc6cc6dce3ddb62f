// The eight ADC channels of the probe and the frames they form.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace mwd::algo {

/// The probe's measured channels. The enum value is the channel's index in a frame's arrays, not
/// its position in the poll sequence (that is the poll sequence's business).
enum class Channel : std::uint8_t { gx = 0, gy, gz, mx, my, mz, vsup, temp };
inline constexpr int kNumChannels = 8;
inline constexpr std::uint8_t kSensorMask = 0x3F;  ///< gx..mz: needed for a solution

inline constexpr std::array<std::string_view, kNumChannels> kChannelNames = {"gx", "gy", "gz", "mx",
                                                                              "my", "mz", "vsup", "temp"};

constexpr int index(Channel c) { return static_cast<int>(c); }
constexpr std::uint8_t bit(Channel c) { return static_cast<std::uint8_t>(1u << index(c)); }

/// Channel from its log name; false if the name is not a channel.
constexpr bool channel_from_name(std::string_view name, Channel& out) {
  for (int i = 0; i < kNumChannels; ++i) {
    if (kChannelNames[static_cast<std::size_t>(i)] == name) {
      out = static_cast<Channel>(i);
      return true;
    }
  }
  return false;
}

/// One poll sequence's worth of conversions, in physical units, each with its own instant.
/// Units: gx..gz in g; mx..mz in nT; vsup in V; temp in °C. t_ns: the conversion instant.
template <class T>
struct FrameSamples {
  std::array<T, kNumChannels> value{};
  std::array<std::int64_t, kNumChannels> t_ns{};
  std::uint8_t present = 0;  ///< bit i set: channel i was converted in this frame
  std::uint32_t flags = 0;   ///< input-side flags (kFlagSaturated, kFlagMissing, ...)
  std::uint32_t seq = 0;     ///< frame counter

  T& operator[](Channel c) { return value[static_cast<std::size_t>(index(c))]; }
  const T& operator[](Channel c) const { return value[static_cast<std::size_t>(index(c))]; }
  std::int64_t& t(Channel c) { return t_ns[static_cast<std::size_t>(index(c))]; }
  std::int64_t t(Channel c) const { return t_ns[static_cast<std::size_t>(index(c))]; }
  bool has(Channel c) const { return (present & bit(c)) != 0; }
};

}  // namespace mwd::algo
