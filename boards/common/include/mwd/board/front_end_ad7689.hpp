// The probe's analogue front end, shared by every board that carries it (host simulation,
// Cortex-M4F, Cortex-M0): an AD7689-like 16-bit, 8-channel SAR ADC at 4.096 V behind the mux,
// wired in Table 1 variant 1 order (gx..temp on A0..A7). Accelerometers ±2 g on ±2.048 V around
// mid scale (1 V/g); fluxgates ±100 000 nT (20 µV/nT); supply through a 1:10 divider; temperature
// from a 10 mV/°C sensor with 500 mV at 0 °C.
#pragma once

#include "mwd/fw/board.hpp"

namespace mwd::board {

inline constexpr std::array<std::uint8_t, algo::kNumChannels> kAd7689Mux{0, 1, 2, 3, 4, 5, 6, 7};
inline constexpr std::array<fw::ChannelAnalog, algo::kNumChannels> kAd7689Analog{{
    {2.048, 1.0}, {2.048, 1.0}, {2.048, 1.0},           // gx gy gz
    {2.048, 2.0e-5}, {2.048, 2.0e-5}, {2.048, 2.0e-5},  // mx my mz
    {0.0, 0.1},                                         // vsup
    {0.5, 0.01}}};                                      // temp

/// The probe board's timing and checks: 1 ms slots (0.98 ms mux settling + 20 µs conversion),
/// LATE beyond 50 µs, STUCK after 16 identical codes, BROWNOUT below 18 V.
constexpr fw::BoardConfig ad7689_board(const char* name) {
  return fw::BoardConfig{name, 4.096, 65535, kAd7689Mux, kAd7689Analog, 980'000, 20'000, 50'000, 16, 18.0};
}

}  // namespace mwd::board
