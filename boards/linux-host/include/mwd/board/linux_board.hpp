// The Linux board on x86-64 as the test VM has it (tests/kernel/vm): the gpio-sim chip labelled
// "mwd-sim" with A0..A2 on lines 0..2, power enable on 3, data-ready on 4 (hal/linux/README.md);
// the defaults of mwd-probe-linux stay those of the real board (can0, /dev/spidev0.0): the VM
// tests pass --can vcan0 and the gpio-sim chip explicitly.
#pragma once

#include "mwd/board/linux_board_table.hpp"

namespace mwd::board {

inline constexpr LinuxBoard kLinuxBoard{
    ad7689_board("linux-host"), "mwd-sim", 0, 1, 2, 3, false, 4, "can0", "/dev/spidev0.0", 10'000'000, 0};
static_assert(linux_board_is_valid(kLinuxBoard));

}  // namespace mwd::board
