// Cortex-M4F probe board (emulated as QEMU's mps2-an386: Cortex-M4 with FPv4-SP, 25 MHz core
// clock). Single-precision FPU, so the pipeline runs in float. The analogue front end is the
// probe's AD7689 (boards/common).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mwd/board/front_end_ad7689.hpp"

namespace mwd::board::cortex_m4f {

using Scalar = float;
inline constexpr const char* kCoreName = "cortex-m4f";
inline constexpr fw::BoardConfig kBoard = ad7689_board("cortex-m4f");
static_assert(fw::board_is_valid(kBoard));

inline constexpr std::uint32_t kCoreHz = 25'000'000;
/// SysTick counts → ns: 40 ns per count at 25 MHz.
inline constexpr std::uint32_t kNsNum = 40, kNsDen = 1;
/// Scheduling tick of the sampling loop: 50 µs (the loop sleeps between ticks).
inline constexpr std::uint32_t kTickCounts = kCoreHz / 20'000;
/// The directional module's records kept (fw::Probe's NSurveys, NWindow, NRing): survey records
/// for REQUEST_SURVEY, the longest stick-slip window in dynamics periods and the longest toolface
/// smoothing window in frames; RAM only, no result changes (fw::Probe's defaults, as on the host;
/// docs/directional-mcu.md).
inline constexpr std::size_t kSurveysKept = 16, kWindowPeriods = 60, kSmoothFrames = 31;
/// fw::Probe's CAN transmit queue (NTx): fw::Probe's default, as on the host.
inline constexpr std::size_t kTxQueueFrames = 32;
/// Memory limits of the image (checked by the linker script), bytes.
inline constexpr std::uint32_t kFlashLimit = 128u * 1024u, kRamLimit = 32u * 1024u;

}  // namespace mwd::board::cortex_m4f
