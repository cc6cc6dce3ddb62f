// Calibration files on the host: the JSON form of algo::Calibration<double> (docs/calibration.md).
//
//   {"format": "mwd-calibration", "version": 1, "serial": N,
//    "temp_ref_c": .., "temp_min_c": .., "temp_max_c": .., "ratiometric": true, "vsup_nominal_v": ..,
//    "accel": {"bias_g": [[c0,c1,c2,c3] ×3], "scale": [[c0,c1,c2,c3] ×3], "misalignment": [[..] ×3]},
//    "mag":   {"bias_nT": [...], "scale": [...], "misalignment": [...]},
//    "comment": "free text, ignored"}
//
// "format" and "version" are required; every other key is optional and takes its identity default.
// Refused, with an error naming the key path (`mag.scale[1][0]: expected a number`): malformed JSON,
// wrong types, wrong array sizes, non-finite or out-of-range numbers, unknown or duplicate keys, and
// the value checks of algo::check_calibration (the ones a blob fails as kBadValue).
#pragma once

#include <cstddef>
#include <string>

#include "mwd/algo/calibration.hpp"

namespace mwd::sim {

/// The largest calibration file read (a real one is 2 kB): what readers cap their input at.
inline constexpr std::size_t kMaxCalibJsonBytes = std::size_t{1} << 20;

/// Parses a calibration file (refused beyond kMaxCalibJsonBytes). On success returns true and sets `out`; on failure returns false,
/// leaves `out` untouched and sets `error` to "<key path>: <what is wrong>". Never throws.
bool calibration_from_json(const std::string& text, algo::Calibration<double>& out, std::string& error);

/// The calibration as a calibration file (pretty-printed, one polynomial or matrix row per line).
/// Numbers are written with round-trip precision: calibration_from_json gives back the same doubles.
std::string calibration_to_json(const algo::Calibration<double>& cal);

}  // namespace mwd::sim
