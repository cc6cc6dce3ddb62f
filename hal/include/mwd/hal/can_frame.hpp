// A classic CAN 2.0B data frame: what a CanBus sends and receives. Only the type and its limits;
// the bit packing and the E2E protection are the firmware's (mwd/fw/can/frame.hpp, which names
// this type fw::can::Frame). No heap, no exceptions (it runs on the probe's MCU).
#pragma once

#include <array>
#include <cstdint>

namespace mwd::hal {

inline constexpr std::uint32_t kCanExtIdMask = 0x1FFFFFFFu;  ///< 29-bit identifier
inline constexpr std::uint32_t kCanStdIdMask = 0x7FFu;       ///< 11-bit identifier
inline constexpr std::uint8_t kCanMaxDlc = 8;

struct CanFrame {
  std::uint32_t id = 0;  ///< without flag bits; 29-bit if `extended`, else 11-bit
  bool extended = true;
  std::uint8_t dlc = 0;  ///< data bytes, 0..8
  std::array<std::uint8_t, kCanMaxDlc> data{};
};

}  // namespace mwd::hal
