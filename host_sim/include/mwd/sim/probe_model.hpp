// The simulated probe's physics, behind the simulated ADC: the tool's pose at every conversion
// instant, the sensors with their errors and noise, the analogue front end of the board, and the
// fault schedule. Every channel is evaluated at the instant the sampler converts it.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "mwd/algo/calibration.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/hal/sim/sim_adc.hpp"
#include "mwd/sim/scenario.hpp"

namespace mwd::sim {

/// The sensor as built and as calibrated: the firmware gets `lab`; the sensor behaves as `actual`.
/// `actual` = `lab` + residual errors of ISCWSA MWD Rev.5 size (1σ: accel bias 0.004 m/s², scale
/// 5e-4; mag bias 70 nT, scale 1.6e-3; misalignment 0.1° per axis pair). Ideal: both are the identity.
struct SensorModel {
  algo::Calibration<double> lab;
  algo::Calibration<double> actual;
};
SensorModel make_sensor_model(const Scenario& sc);

/// The truth at an instant.
struct Truth {
  double inc_rad, azi_rad, gtf_rad, mtf_rad;
};

/// The vibration the model applied in one dynamics period [t_end_s − P, t_end_s) (by conversion
/// instant): sums over the period's conversions of each accelerometer of its own axis' vibration
/// acceleration (g, tool frame), and the shocks that started in the period.
struct VibPeriod {
  double t_end_s = 0;
  double sum_ax = 0, sum_ay = 0, sum_az = 0;     ///< Σ a over the gx, gy, gz conversions
  double sum_ax2 = 0, sum_ay2 = 0, sum_az2 = 0;  ///< Σ a²
  std::uint32_t n_gx = 0, n_gy = 0, n_gz = 0;    ///< conversions seen
  std::uint32_t shocks = 0;                      ///< shocks started in the period
  /// Lateral RMS: sqrt(mean ax(t_gx)² + mean ay(t_gy)²).
  double lat_vib_g() const {
    return std::sqrt((n_gx ? sum_ax2 / static_cast<double>(n_gx) : 0.0) +
                     (n_gy ? sum_ay2 / static_cast<double>(n_gy) : 0.0));
  }
  /// Axial RMS: sqrt(mean az(t_gz)²).
  double ax_vib_g() const { return std::sqrt(n_gz ? sum_az2 / static_cast<double>(n_gz) : 0.0); }
  double mean_ax_g() const { return n_gx ? sum_ax / static_cast<double>(n_gx) : 0.0; }
  double mean_ay_g() const { return n_gy ? sum_ay / static_cast<double>(n_gy) : 0.0; }
  double mean_az_g() const { return n_gz ? sum_az / static_cast<double>(n_gz) : 0.0; }
};

/// Vibration: a random-phase multisine per axis, kVibLines lines of equal amplitude 1 Hz apart from
/// kVibF0Hz (5.38 .. 49.38 Hz), phases drawn from the scenario's seed. The lines being whole hertz
/// apart, the cross terms of the mean square vanish over any whole second: the RMS over a period of
/// whole seconds is the requested one (within ~0.5 %, what is left of each line's own term); the
/// offset of the grid from whole hertz keeps the signal from repeating every second.
inline constexpr double kVibF0Hz = 5.381966011250105;  ///< 5 + (3 − √5)/2
inline constexpr std::size_t kVibLines = 45;

class ProbeModel final : public hal::sim::AnalogSource {
 public:
  ProbeModel(const Scenario& sc, const fw::BoardConfig& board, const SensorModel& sensors);

  double volts(std::uint8_t mux, std::int64_t t_ns) override;
  hal::sim::ConversionFault fault(std::uint8_t mux, std::int64_t t_ns) override;
  std::int64_t wake_delay_ns(std::uint8_t mux, std::int64_t deadline_ns) override;

  /// A simultaneous-sampling converter: every conversion of a frame sees the instant of the
  /// frame's first slot (the zero-skew physical limit), frames `frame_ns` long from t = 0.
  void set_simultaneous(std::int64_t frame_ns) { simultaneous_frame_ns_ = frame_ns; }

  /// The frame period (slot × slots of the poll sequence): a shock lasts one frame period, so that
  /// every channel is converted once during it. Default: 8 board slots.
  void set_frame_period(std::int64_t frame_ns) { frame_ns_ = frame_ns; }
  /// The period of the vibration accounting (vibration_periods()), s; default 1; below 1 ms no
  /// accounting.
  void set_dynamics_period(double period_s) { dyn_period_s_ = period_s; }

  Truth truth(double t_s) const;
  /// The true value of a channel at t (g, nT, V, °C), before any sensor error (and without
  /// vibration or shocks).
  double true_value(algo::Channel c, double t_s) const;

  // --- the timeline (docs/timeline.md) ---
  /// The vibration acceleration a(t) (g, tool frame) of the segment at t. The accelerometers read
  /// g − a (minus the specific force; a tool at rest reads +g in this project's convention).
  algo::Vec3<double> vibration_g(double t_s) const;
  /// The shock start instants (s), in time order, drawn at construction for the whole timeline.
  const std::vector<double>& shock_starts() const { return shock_t_; }
  /// Whether a shock pulse is on at t ([start, start + frame period)).
  bool shock_at(double t_s) const { return active_shock(t_s) < shock_t_.size(); }
  /// Per dynamics period from t = 0 up to the last conversion's: the vibration actually applied at
  /// the accelerometer conversions and the shocks started (empty without a timeline).
  const std::vector<VibPeriod>& vibration_periods() const { return periods_; }
  /// The timeline's segments with their effective values (empty without a timeline).
  const std::vector<SegmentState>& segments() const { return segs_; }
  bool has_flow() const { return has_flow_; }
  bool flow_at(double t_s) const { return has_flow_ && segs_[segment_index_at(segs_, t_s)].flow; }

 private:
  double supply_v(double t_s) const;
  double gauss();
  void pose_vectors(double t_s, algo::Vec3<double>& g, algo::Vec3<double>& m) const;
  double phi_rad(double t_s) const;
  /// Vibration and shocks on an accelerometer reading `v` (g) of axis `axis` at t; accounting.
  void apply_dynamics(int axis, std::int64_t t_ns, algo::Vec3<double>& v);
  double shock_pulse_s() const;
  /// The index of the shock pulse on at t (the latest started), or shock_t_.size() if none.
  std::size_t active_shock(double t_s) const;

  Scenario sc_;
  const fw::BoardConfig& board_;
  SensorModel sensors_;
  std::array<algo::Channel, 8> mux_to_channel_{};
  std::array<bool, 8> mux_used_{};
  std::mt19937_64 rng_;
  std::vector<bool> spike_fired_;
  std::int64_t simultaneous_frame_ns_ = 0;
  double spare_ = 0;
  bool have_spare_ = false;
  std::vector<SegmentState> segs_;
  bool has_flow_ = false;
  std::array<std::array<double, kVibLines>, 3> vib_re_{}, vib_im_{};  ///< per axis: e^{iφ} of each line
  std::vector<double> shock_t_;
  std::vector<double> shock_g_;  ///< each shock's peak (its segment's shock_g)
  std::int64_t frame_ns_ = 0;
  double dyn_period_s_ = 1.0;
  std::vector<VibPeriod> periods_;
  double sd_ = 0, cd_ = 1;
  algo::Mat3<double> accel_minv_ = algo::Mat3<double>::Identity(), mag_minv_ = algo::Mat3<double>::Identity();
  mutable double cached_inc_ = -1e300, cached_azi_ = -1e300;
  mutable double st_ = 0, ct_ = 1, sa_ = 0, ca_ = 1;
};

}  // namespace mwd::sim
