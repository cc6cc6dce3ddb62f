// The board table type of the Linux boards (linux-sbc, and linux-host = the same board for x86-64
// and the test VM): the analogue front end plus where its lines are on the Linux side.
#pragma once

#include "mwd/board/front_end_ad7689.hpp"
#include "mwd/fw/board.hpp"

namespace mwd::board {

struct LinuxBoard {
  fw::BoardConfig front;      ///< the AD7689 front end (boards/common)
  const char* gpiochip;       ///< chip: name ("gpiochip0"), path, number or label ("mwd-sim")
  unsigned line_a0, line_a1, line_a2;  ///< mux address A0 (LSB)..A2: Table 1 slot addresses 0..7
  unsigned line_power;        ///< sensor power enable
  bool power_active_low;
  unsigned line_data_ready;   ///< ADC data-ready / EOC (both edges requested)
  const char* can_iface;      ///< SocketCAN interface
  const char* spidev;         ///< the AD7689's spidev node
  std::uint32_t spi_hz;       ///< SCK
  std::uint8_t can_node;      ///< node id 0..15 (low 4 bits of every CAN id)
};

constexpr bool linux_board_is_valid(const LinuxBoard& b) {
  const unsigned l[] = {b.line_a0, b.line_a1, b.line_a2, b.line_power, b.line_data_ready};
  for (unsigned i = 0; i < 5; ++i)
    for (unsigned j = i + 1; j < 5; ++j)
      if (l[i] == l[j]) return false;
  return fw::board_is_valid(b.front) && b.gpiochip && b.gpiochip[0] && b.can_iface && b.can_iface[0] &&
         b.spidev && b.spidev[0] && b.spi_hz > 0 && b.spi_hz <= 40'000'000 && b.can_node <= 15;
}

}  // namespace mwd::board
