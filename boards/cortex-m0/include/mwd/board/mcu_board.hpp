// The board the MCU image is built for (the firmware's MCU main includes this, never a name).
#pragma once
#include "mwd/board/cortex_m0.hpp"
namespace mwd::board {
namespace mcu = cortex_m0;
}
