// The simulated probe's physics, behind the simulated ADC: the tool's pose at every conversion
// instant, the sensors with their errors and noise, the analogue front end of the board, and the
// fault schedule. Every channel is evaluated at the instant the sampler converts it.
#pragma once

#include <array>
#include <cstdint>
#include <random>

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

class ProbeModel final : public hal::sim::AnalogSource {
 public:
  ProbeModel(const Scenario& sc, const fw::BoardConfig& board, const SensorModel& sensors);

  double volts(std::uint8_t mux, std::int64_t t_ns) override;
  hal::sim::ConversionFault fault(std::uint8_t mux, std::int64_t t_ns) override;
  std::int64_t wake_delay_ns(std::uint8_t mux, std::int64_t deadline_ns) override;

  /// A simultaneous-sampling converter: every conversion of a frame sees the instant of the
  /// frame's first slot (the zero-skew physical limit), frames `frame_ns` long from t = 0.
  void set_simultaneous(std::int64_t frame_ns) { simultaneous_frame_ns_ = frame_ns; }

  Truth truth(double t_s) const;
  /// The true value of a channel at t (g, nT, V, °C), before any sensor error.
  double true_value(algo::Channel c, double t_s) const;

 private:
  double supply_v(double t_s) const;
  double gauss();
  void pose_vectors(double t_s, algo::Vec3<double>& g, algo::Vec3<double>& m) const;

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
  double sd_ = 0, cd_ = 1;
  algo::Mat3<double> accel_minv_ = algo::Mat3<double>::Identity(), mag_minv_ = algo::Mat3<double>::Identity();
  mutable double cached_inc_ = -1e300, cached_azi_ = -1e300;
  mutable double st_ = 0, ct_ = 1, sa_ = 0, ca_ = 1;
};

}  // namespace mwd::sim
