// A simulated drilling scenario: the truth (pose and its motion, the Earth field, temperature,
// supply), the sensor imperfections, and the faults to inject. Seeded: the same scenario gives the
// same run, bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mwd/algo/channels.hpp"

namespace mwd::sim {

enum class Profile : std::uint8_t { kStatic, kSine, kTwoSine, kRotate, kStickSlip };
const char* to_string(Profile p);
bool profile_from_name(const std::string& s, Profile& out);

enum class FaultKind : std::uint8_t { kStuck, kDrop, kSaturate, kSpike, kLate, kBrownout };
const char* to_string(FaultKind k);

/// One injected fault: on `channel`, active for t in [t0_s, t1_s). Spike: the first conversion of
/// the channel in the window. Late: the channel's conversions in the window wake late_s late.
/// Brown-out: the supply drops to brownout_v in the window (the channel is ignored).
struct Fault {
  FaultKind kind = FaultKind::kStuck;
  algo::Channel channel = algo::Channel::gx;
  double t0_s = 0, t1_s = 1e30;
};
/// "kind:channel[:t0_s[:t1_s]]", e.g. "stuck:gy:0.5:1.0", "brownout:vsup:1:2". nullptr or the error.
const char* parse_fault(const std::string& s, Fault& out);

struct Scenario {
  // --- motion: toolface φ(t) ---
  Profile profile = Profile::kSine;
  double phi0_deg = 0;      ///< φ at t = 0
  double amp_deg = 30;      ///< sine / two_sine: amplitude of the first component
  double freq_hz = 2;       ///< sine / two_sine: first frequency; stick_slip: stick-slip frequency
  double amp2_deg = 10;     ///< two_sine: second component
  double freq2_hz = 5.3;    ///< two_sine: second frequency
  double rps = 1;           ///< rotate: rev/s; stick_slip: mean rev/s (peak = 8/3 × mean, minimum 0)
  // --- pose and field ---
  double inc_deg = 45, azi_deg = 120;
  double inc_rate_deg_s = 0, azi_rate_deg_s = 0;  ///< slow build / walk
  double dip_deg = 60, btotal_nT = 50000, gtotal_g = 1.0;
  // --- environment ---
  double temp_c = 85, temp_rate_c_s = 0;
  double vsup_v = 24, brownout_v = 15;
  double late_s = 0.0003;   ///< how late a `late` fault makes a conversion
  // --- sensors ---
  std::uint64_t seed = 1;
  bool ideal = false;       ///< perfect sensors: no bias, scale, misalignment, noise; 31-bit ADC
  bool sensor_errors = true;  ///< bias, scale, misalignment (ISCWSA-size residuals after calibration)
  double noise_g = 1e-4;    ///< white noise per conversion (1σ)
  double noise_nT = 30;
  std::vector<Fault> faults;

  double phi_rad(double t_s) const;
  double inc_rad(double t_s) const;
  double azi_rad(double t_s) const;
  double temp_at(double t_s) const { return temp_c + temp_rate_c_s * t_s; }
};

/// nullptr if the scenario is physically sensible, else what is wrong (for a CLI error).
const char* validate(const Scenario& s);

}  // namespace mwd::sim
