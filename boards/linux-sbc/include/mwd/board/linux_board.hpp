// Linux SBC board (aarch64): AD7689 on /dev/spidev0.0 (SPI0 CE0, CNV = chip select, 10 MHz),
// mux A0..A2 on GPIO 5, 6, 13, sensor power enable on GPIO 19, AD7689 busy/EOC on GPIO 26, all on
// gpiochip0 (the SoC's main bank, e.g. "pinctrl-bcm2711" on a Raspberry Pi 4); CAN on can0
// (an MCP2515/MCP251xFD HAT; bitrate set with ip link, docs/linux-sbc.md).
#pragma once

#include "mwd/board/linux_board_table.hpp"

namespace mwd::board {

inline constexpr LinuxBoard kLinuxBoard{
    ad7689_board("linux-sbc"), "gpiochip0", 5, 6, 13, 19, false, 26, "can0", "/dev/spidev0.0", 10'000'000, 0};
static_assert(linux_board_is_valid(kLinuxBoard));

}  // namespace mwd::board
