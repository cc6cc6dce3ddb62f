#include "mwd/sim/run.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "mwd/board/host_board.hpp"
#include "mwd/algo/fixed.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/front_end.hpp"
#include "mwd/fw/raw_log.hpp"
#include "mwd/hal/sim/sim_adc.hpp"
#include "mwd/sim/calib_json.hpp"
#include "mwd/sim/sample_log.hpp"

namespace mwd::sim {

namespace {
constexpr double kR2D = 57.295779513082320876798;

double wrap180(double d) {
  d = std::fmod(d, 360.0);
  if (d >= 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return d;
}

template <class T>
const char* run_typed(const RunConfig& cfg, RunResult& out, const FrameObserver& observe) {
  const fw::BoardConfig& board = cfg.sc.ideal ? board::kHostBoardIdeal : board::kHostBoard;
  const SensorModel sensors = make_sensor_model(cfg.sc);
  ProbeModel probe(cfg.sc, board, sensors);

  const auto slot_ns = static_cast<std::int64_t>(std::llround(cfg.slot_s * 1e9));
  if (slot_ns < board.conversion_ns) return "--slot-s must be at least the ADC conversion time (20 us)";
  const std::int64_t frame_ns = slot_ns * cfg.seq.count;
  if (cfg.simultaneous) probe.set_simultaneous(frame_ns);
  probe.set_frame_period(frame_ns);  // a timeline's shocks last one frame period
  probe.set_dynamics_period(cfg.dynamics_period_s);

  // Boot: the calibration from flash.
  algo::Calibration<T> cal = algo::Calibration<T>::identity();
  bool calibrated = true;
  {
    std::vector<std::uint8_t> blob = cfg.calib_blob;
    if (!cfg.use_calib_blob) {
      blob.resize(fw::kCalibBlobSize);
      blob.resize(fw::serialize_calibration(sensors.lab, blob.data(), blob.size()));
    }
    algo::CalibrationIssue issue;
    const fw::BlobStatus st = fw::deserialize_calibration<T>(blob.data(), blob.size(), cal, &issue);
    if (st != fw::BlobStatus::kOk) {
      cal = algo::Calibration<T>::identity();
      calibrated = false;
      out.calib_status = std::string("calibration blob refused: ") + fw::to_string(st);
      if (st == fw::BlobStatus::kBadValue) {
        char what[128];
        fw::format_issue(issue, what, sizeof what);
        out.calib_status += std::string(" (") + what + ")";
      }
    } else {
      out.calib_status = cfg.use_calib_blob ? "blob ok" : "lab";
    }
  }
  out.calibrated = calibrated;

  hal::sim::SimClock clock(-slot_ns);  // the first conversion is at t = 0
  hal::sim::SimAdc adc(clock, probe, board.vref_v, board.code_max, board.conversion_ns);
  fw::RingBuffer<fw::RawFrame, 16> ring;
  fw::Sampler<16> sampler(adc, clock, board, cfg.seq, slot_ns, ring);
  fw::FrontEndConfig fec;
  fec.b_ref_nT = cfg.sc.btotal_nT;
  fec.g_ref = cfg.sc.gtotal_g;
  fw::FrontEnd<T> front(board, cal, calibrated, fec);

  fw::PipelineConfig pc = cfg.pipe;
  pc.expected_mask = cfg.seq.mask();
  if (const char* why = fw::validate(pc)) return why;
  fw::Pipeline<T> pipe(pc);
  if (const char* why = fw::validate(cfg.dir, 60)) return why;
  fw::Directional<T> dir(cfg.dir, pc);
  struct Sink {
    DirectionalSink files;
    const RunConfig& cfg;
    void survey(const fw::SurveyRecord& s) {
      files.survey(s);
      if (cfg.on_survey) cfg.on_survey(s);
    }
    void dynamics(const fw::DynamicsRecord& d) {
      files.dynamics(d);
      if (cfg.on_dynamics) cfg.on_dynamics(d);
    }
  } sink{DirectionalSink{cfg.surveys_out, cfg.dynamics_out, cfg.keep_records ? &out.dir : nullptr}, cfg};
  if (cfg.surveys_out) std::fputs(kSurveysCsvHeader, cfg.surveys_out);
  if (cfg.dynamics_out) std::fputs(kDynamicsCsvHeader, cfg.dynamics_out);

  if (cfg.samples_out) write_samples_header(cfg.samples_out);
  if (cfg.frames_out) write_frames_header(cfg.frames_out);
  fw::Line<400> raw_line;
  if (cfg.raw_out) {
    fw::format_raw_header(raw_line);
    std::fputs(raw_line.c_str(), cfg.raw_out);
  }

  ErrorStats& es = out.err;
  auto emit = [&](const fw::FrameResult& r) {
    const Truth tr = probe.truth(r.t_s());
    ++es.frames;
    es.flags_seen |= r.flags;
    if (!(std::isfinite(r.inc_deg) && std::isfinite(r.azi_deg) && std::isfinite(r.tf_deg))) ++es.non_finite;
    if (r.flags & kExcludeFromStats) {
      ++es.excluded;
    } else {
      es.inc.add(inc_error_deg(r, tr));
      es.azi.add(azi_error_deg(r, tr));
      es.tf.add(tf_error_deg(r, tr));
    }
    if (cfg.frames_out) write_frame_row(cfg.frames_out, r);
    if (observe) observe(r, tr);
    dir.on_result(r, pipe.last_solution(), sink);
  };

  fw::RawFrame raw;
  fw::CalibratedFrame<T> cf;
  for (std::uint64_t n = 0; n < cfg.frames; ++n) {
    if (cfg.stop && (out.stopped_by = cfg.stop()) != 0) break;
    sampler.run_frame();
    if (cfg.live_counters) *cfg.live_counters = sampler.counters();
    while (ring.pop(raw)) {
      if (cfg.simultaneous) {
        // A simultaneous-sampling ADC latches every channel at once: one instant per frame.
        const std::int64_t t0 = (raw.t_ns[0] / frame_ns) * frame_ns;
        for (auto& t : raw.t_ns) t = t0;
      }
      front.process(raw, cf);
      {
        bool sat = false;
        std::int64_t t_sat = 0;
        for (std::size_t i = 0; i < 3; ++i) {
          if (((static_cast<unsigned>(cf.s.present) >> i) & 1u) && (cf.ch_flags[i] & algo::kFlagSaturated) && (!sat || cf.s.t_ns[i] < t_sat)) {
            t_sat = cf.s.t_ns[i];
            sat = true;
          }
        }
        // The flow input at the frame's first conversion (a timeline that sets `flow`), else none.
        fw::Flow flow = fw::Flow::kNoInput;
        if (probe.has_flow()) flow = probe.flow_at(1e-9 * static_cast<double>(raw.t_ns[0])) ? fw::Flow::kOn : fw::Flow::kOff;
        dir.push_samples(cf.s, flow, sat, t_sat);
      }
      if (cfg.raw_out) {
        raw_line.clear();
        fw::format_raw_row(raw, raw_line);
        std::fputs(raw_line.c_str(), cfg.raw_out);
      }
      if (cfg.samples_out) {
        for (std::uint8_t k = 0; k < cfg.seq.count; ++k) {
          const algo::Channel c = cfg.seq.slot[k];
          const auto i = static_cast<std::size_t>(algo::index(c));
          if (!cf.s.has(c)) continue;
          write_sample_row(cfg.samples_out, cf.s.t_ns[i], c, static_cast<double>(cf.s.value[i]), cf.ch_flags[i]);
        }
      }
      pipe.push(cf.s, emit);
    }
  }
  pipe.finish(emit);
  out.counters = sampler.counters();
  out.dir.counters = dir.counters();
  if (cfg.keep_records) out.vib_truth = probe.vibration_periods();
  return nullptr;
}

}  // namespace

void ErrorStats::merge(const ErrorStats& o) {
  auto m = [](AngleStats& a, const AngleStats& b) {
    a.n += b.n;
    a.sum_sq += b.sum_sq;
    a.max_abs = std::max(a.max_abs, b.max_abs);
  };
  m(inc, o.inc);
  m(azi, o.azi);
  m(tf, o.tf);
  frames += o.frames;
  excluded += o.excluded;
  non_finite += o.non_finite;
  flags_seen |= o.flags_seen;
}

double inc_error_deg(const fw::FrameResult& r, const Truth& t) { return r.inc_deg - t.inc_rad * kR2D; }
double azi_error_deg(const fw::FrameResult& r, const Truth& t) { return wrap180(r.azi_deg - t.azi_rad * kR2D); }
double tf_error_deg(const fw::FrameResult& r, const Truth& t) {
  const double want = r.tf_type == algo::ToolfaceType::kGravity ? t.gtf_rad : t.mtf_rad;
  return wrap180(r.tf_deg - want * kR2D);
}

namespace {
/// The configuration run_typed runs: the reference field from the scenario.
RunConfig effective(const RunConfig& cfg) {
  RunConfig c = cfg;
  c.dynamics_period_s = cfg.dir.dynamics_period_s;
  c.pipe.ref.btotal_nT = cfg.sc.btotal_nT + cfg.ref_btotal_error_nT;
  c.pipe.ref.dip_deg = cfg.sc.dip_deg;
  c.pipe.ref.gtotal_g = cfg.sc.gtotal_g;
  return c;
}
}  // namespace

const char* check_run_config(const RunConfig& cfg) {
  if (const char* why = validate(cfg.sc)) return why;
  if (!(cfg.slot_s > 0) || cfg.slot_s > 1.0) return "--slot-s must be within 0..1 s";
  if (cfg.frames == 0) return "--frames must be > 0";
  const fw::BoardConfig& board = cfg.sc.ideal ? board::kHostBoardIdeal : board::kHostBoard;
  if (std::llround(cfg.slot_s * 1e9) < board.conversion_ns)
    return "--slot-s must be at least the ADC conversion time (20 us)";
  fw::PipelineConfig pc = effective(cfg).pipe;
  pc.expected_mask = cfg.seq.mask();
  if (const char* why = fw::validate(pc)) return why;
  return fw::validate(cfg.dir, 60);
}

const char* run_scenario(const RunConfig& cfg, RunResult& out, const FrameObserver& observe) {
  if (const char* why = check_run_config(cfg)) return why;
  const RunConfig c = effective(cfg);
  out = RunResult{};
  switch (cfg.scalar) {
    case ScalarType::kFloat: return run_typed<float>(c, out, observe);
    case ScalarType::kFixed: return run_typed<algo::Q32>(c, out, observe);
    case ScalarType::kDouble: break;
  }
  return run_typed<double>(c, out, observe);
}

void write_truth_json(std::FILE* out, const RunConfig& cfg, const SensorModel& sensors) {
  const Scenario& s = cfg.sc;
  nlohmann::json j;
  j["format"] = "mwd-truth";
  j["version"] = 1;
  j["profile"] = to_string(s.profile);
  const auto phi_formula = [](Profile profile) -> const char* {
    switch (profile) {
      case Profile::kStatic: return "phi0";
      case Profile::kSine: return "phi0 + amp*sin(2*pi*freq*t)";
      case Profile::kTwoSine: return "phi0 + amp*sin(2*pi*freq*t) + amp2*sin(2*pi*freq2*t)";
      case Profile::kRotate: return "phi0 + 360*rps*t";
      case Profile::kStickSlip:
        return "phi0 + w*t - (4/3)*(w/W)*sin(W*t) + (1/6)*(w/W)*sin(2*W*t), w = 360*rps deg/s, W = 2*pi*freq rad/s";
    }
    return "";
  };
  j["phi_formula"] = phi_formula(s.profile);
  j["phi0_deg"] = s.phi0_deg;
  j["amp_deg"] = s.amp_deg;
  j["freq_hz"] = s.freq_hz;
  j["amp2_deg"] = s.amp2_deg;
  j["freq2_hz"] = s.freq2_hz;
  j["rps"] = s.rps;
  j["inc_deg"] = s.inc_deg;
  j["azi_deg"] = s.azi_deg;
  j["inc_rate_deg_s"] = s.inc_rate_deg_s;
  j["azi_rate_deg_s"] = s.azi_rate_deg_s;
  j["dip_deg"] = s.dip_deg;
  j["btotal_nT"] = s.btotal_nT;
  j["gtotal_g"] = s.gtotal_g;
  j["temp_c"] = s.temp_c;
  j["temp_rate_c_s"] = s.temp_rate_c_s;
  j["vsup_v"] = s.vsup_v;
  j["seed"] = s.seed;
  j["ideal"] = s.ideal;
  j["sensor_errors"] = s.sensor_errors && !s.ideal;
  j["noise_g"] = s.ideal ? 0.0 : s.noise_g;
  j["noise_nT"] = s.ideal ? 0.0 : s.noise_nT;
  std::vector<std::string> order;
  for (std::uint8_t k = 0; k < cfg.seq.count; ++k)
    order.emplace_back(algo::kChannelNames[static_cast<std::size_t>(algo::index(cfg.seq.slot[k]))]);
  j["order"] = order;
  j["slot_s"] = cfg.slot_s;
  j["frame_period_s"] = cfg.slot_s * cfg.seq.count;
  j["t0_s"] = 0.0;
  j["sample_instant"] = "slot k of frame n at n*frame_period_s + k*slot_s";
  j["frames"] = cfg.frames;
  j["simultaneous"] = cfg.simultaneous;
  nlohmann::json faults = nlohmann::json::array();
  for (const Fault& f : s.faults)
    faults.push_back({{"kind", to_string(f.kind)},
                      {"channel", algo::kChannelNames[static_cast<std::size_t>(algo::index(f.channel))]},
                      {"t0_s", f.t0_s},
                      {"t1_s", f.t1_s < 1e29 ? f.t1_s : -1.0}});
  j["faults"] = faults;
  j["sensor_lab_calibration"] = nlohmann::json::parse(calibration_to_json(sensors.lab));
  j["sensor_actual"] = nlohmann::json::parse(calibration_to_json(sensors.actual));
  if (s.has_timeline()) {
    // The timeline (docs/timeline.md): what each segment did, and what the model applied.
    const fw::BoardConfig& board = s.ideal ? board::kHostBoardIdeal : board::kHostBoard;
    ProbeModel probe(s, board, sensors);
    const auto slot_ns = static_cast<std::int64_t>(std::llround(cfg.slot_s * 1e9));
    const std::int64_t frame_ns = slot_ns * cfg.seq.count;
    if (cfg.simultaneous) probe.set_simultaneous(frame_ns);
    probe.set_frame_period(frame_ns);
    const double period_s = cfg.dir.dynamics_period_s;  // the run's period: run_scenario sets it from dir
    probe.set_dynamics_period(period_s);
    const std::vector<double>& shocks = probe.shock_starts();
    j["phi_formula"] = "timeline: in each segment phi_start_deg + f(t - start_s), f its profile's phi_formula with phi0 = 0";
    j["timeline_duration_s"] = s.duration_s();
    j["has_flow"] = s.has_flow();
    j["vibration_model"] = "per axis a multisine of equal lines at 5, 6, ..., 50 Hz, random phases from the seed; "
                           "the accelerometers read g - a (a: the tool's acceleration, g, tool frame)";
    j["shock_model"] = "flat pulses of one frame period (frame_period_s) at Poisson instants; each pushes every "
                       "accelerometer axis' reading shock_g further from zero";
    nlohmann::json segs = nlohmann::json::array();
    for (const SegmentState& g : probe.segments()) {
      nlohmann::json e = {{"segment", g.index},
                          {"start_s", g.start_s},
                          {"end_s", g.end_s},
                          {"profile", to_string(g.profile)},
                          {"phi_formula", phi_formula(g.profile)},
                          {"phi_start_deg", g.phi_start_rad * kR2D},
                          {"amp_deg", g.amp_deg},
                          {"freq_hz", g.freq_hz},
                          {"amp2_deg", g.amp2_deg},
                          {"freq2_hz", g.freq2_hz},
                          {"rps", g.rps},
                          {"vib_lat_g", g.vib_lat_g},
                          {"vib_ax_g", g.vib_ax_g},
                          {"shock_g", g.shock_g},
                          {"shock_rate_hz", g.shock_rate_hz},
                          {"shocks", std::lower_bound(shocks.begin(), shocks.end(), g.end_s) -
                                         std::lower_bound(shocks.begin(), shocks.end(), g.start_s)}};
      if (g.index == 0) e["phi0_deg"] = g.phi0_deg;
      if (s.has_flow()) e["flow"] = g.flow;
      segs.push_back(e);
    }
    j["timeline"] = segs;
    j["shocks_s"] = shocks;  // every shock's start
    // The vibration the model applied, per dynamics period: the run's sampler replayed on a model
    // of the same scenario (deterministic: the same conversions at the same instants as the run).
    if (slot_ns >= board.conversion_ns && cfg.seq.count > 0) {
      hal::sim::SimClock clock(-slot_ns);
      hal::sim::SimAdc adc(clock, probe, board.vref_v, board.code_max, board.conversion_ns);
      fw::RingBuffer<fw::RawFrame, 16> ring;
      fw::Sampler<16> sampler(adc, clock, board, cfg.seq, slot_ns, ring);
      fw::RawFrame raw;
      for (std::uint64_t n = 0; n < cfg.frames; ++n) {
        if (cfg.stop && cfg.stop() != 0) break;  // the caller drops the truth of a stopped run
        sampler.run_frame();
        while (ring.pop(raw)) {
        }
      }
    }
    j["dynamics_period_s"] = period_s;
    nlohmann::json periods = nlohmann::json::array();
    for (const VibPeriod& p : probe.vibration_periods())
      periods.push_back(
          {{"t_end_s", p.t_end_s}, {"lat_vib_g", p.lat_vib_g()}, {"ax_vib_g", p.ax_vib_g()}, {"shocks", p.shocks}});
    j["dynamics_periods"] = periods;
  }
  const std::string text = j.dump(2);
  std::fputs(text.c_str(), out);
  std::fputc('\n', out);
}

}  // namespace mwd::sim
