// Host simulation board: the probe's AD7689 front end (boards/common) on the simulated ADC.
#pragma once

#include "mwd/board/front_end_ad7689.hpp"
#include "mwd/fw/board.hpp"

namespace mwd::board {

inline constexpr fw::BoardConfig kHostBoard = ad7689_board("host-sim");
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
