// Cortex-M0 probe board (emulated as QEMU's microbit: nRF51822, 16 MHz, 256 KiB flash, 16 KiB
// RAM). No FPU and no divide instruction, so the pipeline runs in fixed point (algo::Q32). The
// analogue front end is the probe's AD7689 (boards/common).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mwd/algo/fixed.hpp"
#include "mwd/board/front_end_ad7689.hpp"

namespace mwd::board::cortex_m0 {

using Scalar = algo::Q32;
inline constexpr const char* kCoreName = "cortex-m0";
inline constexpr fw::BoardConfig kBoard = ad7689_board("cortex-m0");
static_assert(fw::board_is_valid(kBoard));

inline constexpr std::uint32_t kCoreHz = 16'000'000;
/// SysTick counts → ns: 62.5 ns per count at 16 MHz.
inline constexpr std::uint32_t kNsNum = 125, kNsDen = 2;
/// Scheduling tick of the sampling loop: 50 µs.
inline constexpr std::uint32_t kTickCounts = kCoreHz / 20'000;
/// The directional module's records kept (fw::Probe's NSurveys, NWindow, NRing): survey records
/// for REQUEST_SURVEY, the longest stick-slip window in dynamics periods and the longest toolface
/// smoothing window in frames; RAM only, no result changes (fw::validate refuses a configuration
/// that needs more; mcu_main.cpp checks that the defaults fit). 10 periods: the default 10 s
/// window at the default 1 s period; 25 frames: the default vib_smooth_frames; 1 survey (the
/// least, the latest; 120 B a record): the image takes no commands, so no REQUEST_SURVEY could ask
/// for an older one (docs/directional-mcu.md).
inline constexpr std::size_t kSurveysKept = 1, kWindowPeriods = 10, kSmoothFrames = 25;
/// fw::Probe's CAN transmit queue (NTx): one result releases at most 17 frames, and the image takes
/// no REQUEST_SURVEY; 24 B a frame.
inline constexpr std::size_t kTxQueueFrames = 24;
/// Memory limits of the image (checked by the linker script), bytes.
inline constexpr std::uint32_t kFlashLimit = 96u * 1024u, kRamLimit = 12u * 1024u;

}  // namespace mwd::board::cortex_m0
