// Host simulation board: an AD7689-like 16-bit, 8-channel SAR ADC at 4.096 V behind the mux, wired
// in Table 1 variant 1 order (gx..temp on A0..A7). Accelerometers ±2 g on ±2.048 V around mid
// scale (1 V/g); fluxgates ±100 000 nT (20 µV/nT); supply through a 1:10 divider; temperature from
// a 10 mV/°C sensor with 500 mV at 0 °C.
#pragma once

#include "mwd/fw/board.hpp"

namespace mwd::board {

inline constexpr fw::BoardConfig kHostBoard{
    "host-sim",
    4.096,
    65535,
    {0, 1, 2, 3, 4, 5, 6, 7},
    {{{2.048, 1.0}, {2.048, 1.0}, {2.048, 1.0},                 // gx gy gz
      {2.048, 2.0e-5}, {2.048, 2.0e-5}, {2.048, 2.0e-5},        // mx my mz
      {0.0, 0.1},                                               // vsup
      {0.5, 0.01}}},                                            // temp
    980'000,   // settle: 0.98 ms (mux settling before a valid conversion)
    20'000,    // conversion: 20 µs → 1 ms slots by default
    50'000,    // late tolerance 50 µs
    16,        // stuck after 16 identical codes
    18.0,      // brown-out below 18 V
};
static_assert(fw::board_is_valid(kHostBoard));

/// The same board with an ideal converter: 31-bit codes, no noise (for model checks). Stuck
/// detection is off: a noise-free converter repeats codes legitimately when the tool is still.
inline constexpr fw::BoardConfig kHostBoardIdeal{
    "host-sim-ideal",
    4.096,
    2147483647,
    kHostBoard.mux_address,
    kHostBoard.analog,
    kHostBoard.settle_ns,
    kHostBoard.conversion_ns,
    kHostBoard.late_tolerance_ns,
    0,
    kHostBoard.vsup_min_v,
};
static_assert(fw::board_is_valid(kHostBoardIdeal));

}  // namespace mwd::board
