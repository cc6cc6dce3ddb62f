#include "mwd/sim/probe_model.hpp"

#include <algorithm>
#include <cmath>

#include "mwd/algo/static_solution.hpp"
#include "mwd/fw/calib_blob.hpp"

namespace mwd::sim {

namespace {

constexpr double kD2R = 0.017453292519943295769;

/// Standard normal from a 64-bit engine (Box–Muller; the same on every platform, unlike
/// std::normal_distribution).
double normal(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

/// A calibration of gross factory-size errors (what the lab measures and removes).
void draw_lab(algo::TriadCal<double>& t, std::mt19937_64& rng, double bias, double bias_tc, double scale_tc) {
  for (std::size_t i = 0; i < 3; ++i) {
    t.bias[i].c = {bias * normal(rng), bias_tc * normal(rng), 0.0, 0.0};
    t.scale[i].c = {1.0 + 0.01 * normal(rng), scale_tc * normal(rng), 0.0, 0.0};
  }
  t.misalignment = algo::Mat3<double>::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c) t.misalignment(r, c) = 0.5 * kD2R * normal(rng);
}

/// The actual sensor: the lab calibration plus residuals of ISCWSA size.
void add_residual(algo::TriadCal<double>& t, std::mt19937_64& rng, double bias, double scale, double misalign_rad) {
  for (std::size_t i = 0; i < 3; ++i) {
    t.bias[i].c[0] += bias * normal(rng);
    t.scale[i].c[0] *= 1.0 + scale * normal(rng);
  }
  algo::Mat3<double> e = algo::Mat3<double>::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c) e(r, c) = misalign_rad * normal(rng);
  t.misalignment = t.misalignment * e;
}

}  // namespace

SensorModel make_sensor_model(const Scenario& sc) {
  SensorModel m;
  if (sc.ideal || !sc.sensor_errors) return m;
  std::mt19937_64 rng(sc.seed * 0x9E3779B97F4A7C15ull + 0x51ED);
  m.lab.serial = static_cast<std::uint32_t>(sc.seed);
  m.lab.temp_ref_c = 25.0;
  draw_lab(m.lab.accel, rng, 0.005, 20e-6, 5e-5);
  draw_lab(m.lab.mag, rng, 500.0, 2.0, 5e-5);
  // The probe keeps its calibration as binary32 in flash: the sensor is built so that the stored
  // calibration is the one that matches it, up to the residuals.
  std::uint8_t blob[fw::kCalibBlobSize];
  const std::size_t n = fw::serialize_calibration(m.lab, blob, sizeof blob);
  algo::Calibration<double> stored;
  if (fw::deserialize_calibration(blob, n, stored) == fw::BlobStatus::kOk) m.lab = stored;
  m.actual = m.lab;
  add_residual(m.actual.accel, rng, 0.004 / 9.80665, 5e-4, 0.1 * kD2R);
  add_residual(m.actual.mag, rng, 70.0, 1.6e-3, 0.1 * kD2R);
  return m;
}

ProbeModel::ProbeModel(const Scenario& sc, const fw::BoardConfig& board, const SensorModel& sensors)
    : sc_(sc), board_(board), sensors_(sensors), rng_(sc.seed), spike_fired_(sc.faults.size(), false) {
  for (std::size_t c = 0; c < algo::kNumChannels; ++c) {
    const std::uint8_t mux = board.mux_address[c];
    mux_to_channel_[mux] = static_cast<algo::Channel>(c);
    mux_used_[mux] = true;
  }
  sd_ = std::sin(sc.dip_deg * kD2R);
  cd_ = std::cos(sc.dip_deg * kD2R);
  // The sensor's raw reading is the exact inverse of the calibration model (raw_from_true), with
  // the inverse misalignment computed once here.
  if (!algo::inverse3(sensors_.actual.accel.misalignment, accel_minv_)) accel_minv_.setIdentity();
  if (!algo::inverse3(sensors_.actual.mag.misalignment, mag_minv_)) mag_minv_.setIdentity();
  if (sc.has_timeline()) {
    segs_ = sc.segments();
    has_flow_ = sc.has_flow();
    // Vibration and shocks have engines of their own: the noise stream (rng_) stays the one of a
    // run without a timeline.
    std::mt19937_64 vib_rng(sc.seed * 0xD1B54A32D192ED03ull + 0x7AB1E);
    for (std::size_t ax = 0; ax < 3; ++ax) {
      for (std::size_t l = 0; l < kVibLines; ++l) {
        const double ph = 6.283185307179586 * (static_cast<double>(vib_rng() >> 11) * 0x1.0p-53);
        vib_re_[ax][l] = std::cos(ph);
        vib_im_[ax][l] = std::sin(ph);
      }
    }
    // Shocks: a Poisson process per segment (exponential gaps), each segment from its own engine.
    for (const SegmentState& g : segs_) {
      if (!(g.shock_g > 0 && g.shock_rate_hz > 0)) continue;
      std::mt19937_64 shock_rng(sc.seed * 0x9E3779B97F4A7C15ull + 0x5B0C + 0x632BE59BD9B4E019ull * g.index);
      double t = g.start_s;
      while (true) {
        const double u = (static_cast<double>(shock_rng() >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
        t += -std::log(u) / g.shock_rate_hz;
        if (!(t < g.end_s)) break;
        shock_t_.push_back(t);
        shock_g_.push_back(g.shock_g);
      }
    }
  }
}

double ProbeModel::phi_rad(double t_s) const {
  return segs_.empty() ? sc_.phi_rad(t_s) : segs_[segment_index_at(segs_, t_s)].phi_rad(t_s);
}

algo::Vec3<double> ProbeModel::vibration_g(double t_s) const {
  if (segs_.empty()) return algo::Vec3<double>::Zero();
  const SegmentState& g = segs_[segment_index_at(segs_, t_s)];
  if (!(g.vib_lat_g > 0 || g.vib_ax_g > 0)) return algo::Vec3<double>::Zero();
  // Σ_l sin(2π(f0 + l)t + φ_l) = Im(e^{i2πf0 t} · Σ_l e^{iφ_l} w^l), w = e^{i2πt} (Horner); each
  // exponent from the fraction of its number of turns (accuracy for long runs).
  const double tw = t_s - std::floor(t_s), f0t = kVibF0Hz * t_s, te = f0t - std::floor(f0t);
  const double wr = std::cos(6.283185307179586 * tw), wi = std::sin(6.283185307179586 * tw);
  const double er = std::cos(6.283185307179586 * te), ei = std::sin(6.283185307179586 * te);
  const double per_line = 1.0 / std::sqrt(0.5 * static_cast<double>(kVibLines));  // the line amplitude of a unit RMS
  const double rms[3] = {g.vib_lat_g * 0.70710678118654752, g.vib_lat_g * 0.70710678118654752, g.vib_ax_g};
  algo::Vec3<double> a = algo::Vec3<double>::Zero();
  for (std::size_t ax = 0; ax < 3; ++ax) {
    if (!(rms[ax] > 0)) continue;
    const std::array<double, kVibLines>& cr = vib_re_[ax];
    const std::array<double, kVibLines>& ci = vib_im_[ax];
    double pr = cr[kVibLines - 1], pi = ci[kVibLines - 1];
    for (std::size_t l = kVibLines - 1; l-- > 0;) {
      const double nr = pr * wr - pi * wi + cr[l], ni = pr * wi + pi * wr + ci[l];
      pr = nr;
      pi = ni;
    }
    a(static_cast<int>(ax)) = rms[ax] * per_line * (er * pi + ei * pr);
  }
  return a;
}

double ProbeModel::shock_pulse_s() const {
  return static_cast<double>(frame_ns_ > 0 ? frame_ns_ : 8 * board_.slot_ns()) * 1e-9;
}

std::size_t ProbeModel::active_shock(double t_s) const {
  const auto it = std::upper_bound(shock_t_.begin(), shock_t_.end(), t_s);
  if (it == shock_t_.begin() || !(t_s < *(it - 1) + shock_pulse_s())) return shock_t_.size();
  return static_cast<std::size_t>(it - shock_t_.begin()) - 1;
}

void ProbeModel::apply_dynamics(int axis, std::int64_t t_ns, algo::Vec3<double>& v) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  const algo::Vec3<double> a = vibration_g(t);
  v -= a;  // the accelerometer reads g − a
  // The accounting, per dynamics period [k·P, (k+1)·P) of conversion instants.
  const auto period_ns = static_cast<std::int64_t>(std::llround(dyn_period_s_ * 1e9));
  // Only with a timeline (the only source of vibration and shocks): a plain run, a soak of 1e8
  // frames among them, keeps no record that grows with the run.
  if (sc_.has_timeline() && t_ns >= 0 && period_ns >= 1'000'000) {
    const auto n = static_cast<std::size_t>(t_ns / period_ns);
    while (periods_.size() <= n) {
      VibPeriod p;
      const double t0 = static_cast<double>(periods_.size()) * dyn_period_s_;
      p.t_end_s = static_cast<double>(periods_.size() + 1) * dyn_period_s_;
      p.shocks = static_cast<std::uint32_t>(std::lower_bound(shock_t_.begin(), shock_t_.end(), p.t_end_s) -
                                            std::lower_bound(shock_t_.begin(), shock_t_.end(), t0));
      periods_.push_back(p);
    }
    VibPeriod& p = periods_[n];
    const double ai = a(axis);
    if (axis == 0) {
      p.sum_ax += ai, p.sum_ax2 += ai * ai, ++p.n_gx;
    } else if (axis == 1) {
      p.sum_ay += ai, p.sum_ay2 += ai * ai, ++p.n_gy;
    } else {
      p.sum_az += ai, p.sum_az2 += ai * ai, ++p.n_gz;
    }
  }
  // A shock: every axis' reading pushed shock_g further from zero (a flat pulse of one frame
  // period), so that a shock beyond the accelerometer's range saturates each conversion in it.
  const std::size_t k = active_shock(t);
  if (k < shock_t_.size())
    for (int i = 0; i < 3; ++i) v(i) += v(i) < 0 ? -shock_g_[k] : shock_g_[k];
}

double ProbeModel::gauss() {
  // Box–Muller gives two independent normals per pair of uniforms: use both.
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(6.283185307179586 * u2);
  have_spare_ = true;
  return r * std::cos(6.283185307179586 * u2);
}

double ProbeModel::supply_v(double t_s) const {
  for (const Fault& f : sc_.faults)
    if (f.kind == FaultKind::kBrownout && t_s >= f.t0_s && t_s < f.t1_s) return sc_.brownout_v;
  return sc_.vsup_v;
}

Truth ProbeModel::truth(double t_s) const {
  Truth tr{};
  tr.inc_rad = sc_.inc_rad(t_s);
  tr.azi_rad = sc_.azi_rad(t_s);
  tr.gtf_rad = algo::wrap_2pi(std::fmod(phi_rad(t_s), 6.283185307179586));
  algo::Vec3<double> g, m;
  algo::forward_model<double>(tr.inc_rad, tr.azi_rad, phi_rad(t_s), sc_.dip_deg * kD2R, g, m);
  tr.mtf_rad = algo::wrap_2pi(std::atan2(-m.y(), m.x()));
  return tr;
}

double ProbeModel::true_value(algo::Channel c, double t_s) const {
  const int i = algo::index(c);
  if (i < 6) {
    algo::Vec3<double> g, m;
    algo::forward_model<double>(sc_.inc_rad(t_s), sc_.azi_rad(t_s), phi_rad(t_s), sc_.dip_deg * kD2R, g, m);
    return i < 3 ? g(i) * sc_.gtotal_g : m(i - 3) * sc_.btotal_nT;
  }
  return c == algo::Channel::vsup ? supply_v(t_s) : sc_.temp_at(t_s);
}

void ProbeModel::pose_vectors(double t, algo::Vec3<double>& g, algo::Vec3<double>& m) const {
  // The forward model of DOMAIN.md §2 with the trigonometry of the slow angles cached.
  const double inc = sc_.inc_rad(t), azi = sc_.azi_rad(t);
  if (inc != cached_inc_ || azi != cached_azi_) {
    cached_inc_ = inc;
    cached_azi_ = azi;
    st_ = std::sin(inc);
    ct_ = std::cos(inc);
    sa_ = std::sin(azi);
    ca_ = std::cos(azi);
  }
  const double phi = phi_rad(t);
  const double sp = std::sin(phi), cp = std::cos(phi);
  g = algo::Vec3<double>(-cp * st_, sp * st_, ct_);
  m = algo::Vec3<double>(-sd_ * cp * st_ + cd_ * (ca_ * ct_ * cp - sp * sa_), sd_ * sp * st_ - cd_ * (ca_ * ct_ * sp + cp * sa_),
                         cd_ * ca_ * st_ + sd_ * ct_);
}

double ProbeModel::volts(std::uint8_t mux, std::int64_t t_ns) {
  if (mux > 7 || !mux_used_[mux]) return 0.0;
  if (simultaneous_frame_ns_ > 0) t_ns = (t_ns / simultaneous_frame_ns_) * simultaneous_frame_ns_;
  const algo::Channel c = mux_to_channel_[mux];
  const auto ci = static_cast<std::size_t>(algo::index(c));
  const double t = static_cast<double>(t_ns) * 1e-9;
  double value = 0.0;  // set on every branch below
  if (ci < 6) {
    algo::Vec3<double> g, m;
    pose_vectors(t, g, m);
    const bool accel = ci < 3;
    algo::Vec3<double> truth_vec = accel ? algo::Vec3<double>(g * sc_.gtotal_g) : algo::Vec3<double>(m * sc_.btotal_nT);
    const int axis = static_cast<int>(accel ? ci : ci - 3);
    if (accel && !segs_.empty()) apply_dynamics(axis, t_ns, truth_vec);  // vibration, shocks: before the sensor errors
    const algo::Calibration<double>& a = sensors_.actual;
    const algo::TriadCal<double>& tc = accel ? a.accel : a.mag;
    const double dt = sc_.temp_at(t) - a.temp_ref_c;
    // The sensor's raw reading: the exact inverse of the calibration model (raw_from_true), one
    // component, with the inverse misalignment computed once.
    const algo::Mat3<double>& minv = accel ? accel_minv_ : mag_minv_;
    const double u = minv.row(axis).dot(truth_vec);
    const auto ax = static_cast<std::size_t>(axis);
    value = u / tc.scale[ax].eval(dt) + tc.bias[ax].eval(dt);
    if (a.ratiometric) value *= supply_v(t) / a.vsup_nominal_v;  // output follows the supply
    if (!sc_.ideal) value += (accel ? sc_.noise_g : sc_.noise_nT) * gauss();
    for (std::size_t k = 0; k < sc_.faults.size(); ++k) {
      const Fault& f = sc_.faults[k];
      if (f.kind == FaultKind::kSpike && f.channel == c && t >= f.t0_s && t < f.t1_s && !spike_fired_[k]) {
        spike_fired_[k] = true;
        value = accel ? 1.6 : 90000.0;  // a glitch well outside the physical envelope, inside the ADC range
      }
    }
  } else if (c == algo::Channel::vsup) {
    value = supply_v(t) + (sc_.ideal ? 0.0 : 0.005 * gauss());
  } else {
    value = sc_.temp_at(t) + (sc_.ideal ? 0.0 : 0.05 * gauss());
  }
  const fw::ChannelAnalog& an = board_.analog[ci];
  return an.offset_v + an.volts_per_unit * value;
}

hal::sim::ConversionFault ProbeModel::fault(std::uint8_t mux, std::int64_t t_ns) {
  hal::sim::ConversionFault out;
  if (mux > 7 || !mux_used_[mux]) return out;
  const algo::Channel c = mux_to_channel_[mux];
  const double t = static_cast<double>(t_ns) * 1e-9;
  for (const Fault& f : sc_.faults) {
    if (f.channel != c || t < f.t0_s || t >= f.t1_s) continue;
    if (f.kind == FaultKind::kDrop) out.drop = true;
    if (f.kind == FaultKind::kSaturate) out.saturate = true;
    if (f.kind == FaultKind::kStuck) out.hold = true;
  }
  return out;
}

std::int64_t ProbeModel::wake_delay_ns(std::uint8_t mux, std::int64_t deadline_ns) {
  if (mux > 7 || !mux_used_[mux]) return 0;
  const algo::Channel c = mux_to_channel_[mux];
  const double t = static_cast<double>(deadline_ns) * 1e-9;
  for (const Fault& f : sc_.faults)
    if (f.kind == FaultKind::kLate && f.channel == c && t >= f.t0_s && t < f.t1_s)
      return static_cast<std::int64_t>(std::llround(sc_.late_s * 1e9));
  return 0;
}

}  // namespace mwd::sim
