// A simulated drilling scenario: the truth (pose and its motion, the Earth field, temperature,
// supply), the sensor imperfections, and the faults to inject. Seeded: the same scenario gives the
// same run, bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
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

/// One segment of a timeline (the scenario file's "timeline", docs/timeline.md), as written: how
/// long it lasts and the keys it sets. A motion key it does not set (an empty optional) takes the
/// top-level scenario's value (not the previous segment's); vibration and shocks default to 0;
/// `flow` keeps the previous segment's value (segments before the first that sets it take that
/// first value). The toolface is continuous: a segment's profile is evaluated at t − start_s and
/// offset so that φ does not jump; `phi0_deg` therefore only means something in the first segment
/// (φ at t = 0) and is ignored in later ones.
struct Segment {
  double duration_s = 0;  ///< > 0, required
  std::optional<Profile> profile;
  std::optional<double> phi0_deg, amp_deg, freq_hz, amp2_deg, freq2_hz, rps;
  /// Band-limited vibration (5–50 Hz), RMS in g: vib_lat_g of the lateral vector (each of x and y
  /// vib_lat_g/√2), vib_ax_g along the tool axis z.
  std::optional<double> vib_lat_g, vib_ax_g;
  /// Shocks: flat pulses of one frame period, ±shock_g on every accelerometer axis, at random
  /// instants (Poisson) at shock_rate_hz on average.
  std::optional<double> shock_g, shock_rate_hz;
  std::optional<bool> flow;  ///< mud flow (pumps) on or off
};

/// A segment's effective values (its keys over the top-level scenario) and where it lies in time.
struct SegmentState {
  std::size_t index = 0;
  double start_s = 0, end_s = 0;
  Profile profile = Profile::kStatic;
  double phi0_deg = 0, amp_deg = 0, freq_hz = 0, amp2_deg = 0, freq2_hz = 0, rps = 0;
  double vib_lat_g = 0, vib_ax_g = 0, shock_g = 0, shock_rate_hz = 0;
  bool flow = false;         ///< meaningful when Scenario::has_flow()
  double phi_start_rad = 0;  ///< φ at start_s: phi0 for the first segment, else where the previous one ended
  /// φ(t) within this segment: the profile's formula with φ0 = phi_start_rad, at t − start_s.
  double phi_rad(double t_s) const;
};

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
  // --- timeline (docs/timeline.md): empty = one motion for the whole run, no vibration or shock ---
  std::vector<Segment> timeline;

  /// The toolface; with a timeline the continuous φ(t) across its segments (before t = 0 the first
  /// segment's formula, after the end the last one's).
  double phi_rad(double t_s) const;
  double inc_rad(double t_s) const;
  double azi_rad(double t_s) const;
  double temp_at(double t_s) const { return temp_c + temp_rate_c_s * t_s; }

  bool has_timeline() const { return !timeline.empty(); }
  /// The run length a timeline asks for: the sum of its durations (0 without a timeline).
  double duration_s() const;
  /// The frames a timeline run takes: ceil(duration_s() / frame_period_s) (a quotient within 1e-9
  /// of a whole number counts as that number); 0 without a timeline or for a bad frame period.
  std::uint64_t timeline_frames(double frame_period_s) const;
  /// The segments with their effective values, start and end (empty without a timeline).
  std::vector<SegmentState> segments() const;
  /// The segment t falls in ([start_s, end_s); before 0 the first, after the end the last), without
  /// allocating; needs a timeline.
  SegmentState segment_state_at(double t_s) const;
  /// Whether the scenario has a flow input at all: some segment sets `flow`.
  bool has_flow() const;
  /// Mud flow at t (false when !has_flow()); before 0 the first segment's, after the end the last one's.
  bool flow_at(double t_s) const;

 private:
  /// The effective state of the segment after `prev` (the first one for nullptr).
  SegmentState next_segment(const SegmentState* prev) const;
};

/// The segment of `segs` that t falls in ([start_s, end_s); clamped to the first and the last).
std::size_t segment_index_at(const std::vector<SegmentState>& segs, double t_s);

/// nullptr if the scenario is physically sensible, else what is wrong (for a CLI error; for a
/// timeline segment "timeline segment I (counted from 0): KEY: ...", valid until the next call on
/// the same thread).
const char* validate(const Scenario& s);

}  // namespace mwd::sim
