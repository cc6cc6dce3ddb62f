// One flag vocabulary for a frame, from the ADC to the surface. A frame is clean when its flag word
// is 0. Bits 0..15 are raised by algo/ (the solution and its quality control); bits 16..31 by the
// firmware's sampling loop and input handling, which pass them into the solution unchanged.
#pragma once

#include <cstdint>

namespace mwd::algo {

enum Flag : std::uint32_t {
  kFlagNone = 0,
  // --- raised by the solution / QC (algo/) ---
  kFlagGTotal = 1u << 0,        ///< |g| outside reference ± tolerance
  kFlagBTotal = 1u << 1,        ///< B-total outside reference ± tolerance
  kFlagDip = 1u << 2,           ///< dip outside reference ± tolerance
  kFlagGInvalid = 1u << 3,      ///< accelerometer vector zero, non-finite or beyond full scale
  kFlagMInvalid = 1u << 4,      ///< magnetometer vector zero, non-finite or beyond full scale
  kFlagTfUndefined = 1u << 5,   ///< tool axis exactly vertical: gravity toolface undefined
  kFlagAziUndefined = 1u << 6,  ///< azimuth undefined (vertical axis, or invalid vectors)
  kFlagCorrection = 1u << 7,    ///< dynamic correction could not be applied (singular, not converged)
  kFlagWarmup = 1u << 8,        ///< estimator still converging (first frames after start/reset)
  kFlagStability = 1u << 9,     ///< survey: the averaged vectors' spread shows that the tool moved
  // --- raised by the firmware / input side ---
  kFlagSaturated = 1u << 16,    ///< a channel's ADC code at the rails
  kFlagMissing = 1u << 17,      ///< a channel of the poll sequence is missing (dropped conversion)
  kFlagLate = 1u << 18,         ///< a conversion came late (slot overran its deadline)
  kFlagStuck = 1u << 19,        ///< a channel repeated the identical code for too long
  kFlagSpike = 1u << 20,        ///< a component outside the physical envelope (m > 1.1 × B-total, g > 1.1 × the accelerometer's range): a glitch
  kFlagBrownout = 1u << 21,     ///< supply channel below its minimum
  kFlagTempRange = 1u << 22,    ///< temperature outside the calibrated range
  kFlagUncalibrated = 1u << 23, ///< running on identity calibration (blob missing or refused)
  kFlagBadInput = 1u << 24,     ///< malformed input (a bad row of a sample log)
  kFlagTimeOrder = 1u << 25,    ///< timestamps out of order
  kFlagOverrun = 1u << 26,      ///< frame ring overrun: frames were lost before this one
};

struct FlagName {
  std::uint32_t bit;
  const char* name;
};

inline constexpr FlagName kFlagNames[] = {
    {kFlagGTotal, "G_TOTAL"},         {kFlagBTotal, "B_TOTAL"},
    {kFlagDip, "DIP"},                {kFlagGInvalid, "G_INVALID"},
    {kFlagMInvalid, "M_INVALID"},     {kFlagTfUndefined, "TF_UNDEFINED"},
    {kFlagAziUndefined, "AZI_UNDEFINED"}, {kFlagCorrection, "CORRECTION"},
    {kFlagWarmup, "WARMUP"},          {kFlagStability, "STABILITY"},
    {kFlagSaturated, "SATURATED"},
    {kFlagMissing, "MISSING"},        {kFlagLate, "LATE"},
    {kFlagStuck, "STUCK"},            {kFlagSpike, "SPIKE"},
    {kFlagBrownout, "BROWNOUT"},      {kFlagTempRange, "TEMP_RANGE"},
    {kFlagUncalibrated, "UNCALIBRATED"}, {kFlagBadInput, "BAD_INPUT"},
    {kFlagTimeOrder, "TIME_ORDER"},   {kFlagOverrun, "OVERRUN"},
};

}  // namespace mwd::algo
