// `mwd-sim run`: the real firmware loop (sampler → front end → pipeline) on the simulated board,
// and the error statistics against the truth. Used by the CLI, the sweep and the benchmarks.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/sim/directional_out.hpp"
#include "mwd/sim/probe_model.hpp"
#include "mwd/sim/scenario.hpp"

namespace mwd::sim {

enum class ScalarType : std::uint8_t { kDouble, kFloat, kFixed };  ///< kFixed: algo::Q32 (Q31.32)

struct RunConfig {
  Scenario sc{};
  fw::PollSequence seq = fw::kTable1[0];
  double slot_s = 0.001;
  std::uint64_t frames = 1000;
  fw::PipelineConfig pipe{};  ///< method, QC; the reference field is taken from the scenario
  ScalarType scalar = ScalarType::kDouble;
  bool simultaneous = false;  ///< a simultaneous-sampling ADC (zero skew): the physical limit
  double ref_btotal_error_nT = 0;  ///< the reference B-total the probe is given, minus the true one
  /// Calibration the probe boots with: empty = the lab calibration of the simulated sensor (through
  /// the flash blob path); else the bytes of a blob (e.g. read from --calib-blob), which may be bad.
  std::vector<std::uint8_t> calib_blob;
  bool use_calib_blob = false;
  std::FILE* samples_out = nullptr;  ///< sample log (t_s,channel,value,flags)
  std::FILE* frames_out = nullptr;   ///< frames CSV
  std::FILE* raw_out = nullptr;      ///< raw-frame log (codes, instants; fw/raw_log.hpp)
  fw::SamplerCounters* live_counters = nullptr;  ///< if set: the sampler's counters after every frame
  double dynamics_period_s = 1.0;  ///< the period of the timeline's vibration and shock accounting (s)
  // The directional module (surveys, dynamics; fw/directional.hpp); its dynamics period is
  // dir.dynamics_period_s (run_scenario keeps dynamics_period_s equal to it).
  fw::DirectionalConfig dir{};
  bool keep_records = true;  ///< RunResult::dir collects every record (a soak turns it off: no allocation)
  std::FILE* surveys_out = nullptr;   ///< surveys CSV
  std::FILE* dynamics_out = nullptr;  ///< dynamics CSV
  std::function<void(const fw::SurveyRecord&)> on_survey;      ///< e.g. the CAN log
  std::function<void(const fw::DynamicsRecord&)> on_dynamics;
  /// If set: checked per frame; a non-zero value (a signal number) ends the run after the frame in
  /// hand (RunResult::stopped_by).
  int (*stop)() = nullptr;
};

/// Frames excluded from error statistics: the solution is undefined or the data is known bad.
inline constexpr std::uint32_t kExcludeFromStats =
    algo::kFlagGInvalid | algo::kFlagMInvalid | algo::kFlagTfUndefined | algo::kFlagAziUndefined |
    algo::kFlagWarmup | algo::kFlagMissing | algo::kFlagSaturated | algo::kFlagSpike | algo::kFlagStuck |
    algo::kFlagBadInput;

struct AngleStats {
  std::uint64_t n = 0;
  double sum_sq = 0, max_abs = 0;
  void add(double e) {
    ++n;
    sum_sq += e * e;
    if (std::fabs(e) > max_abs) max_abs = std::fabs(e);
  }
  double rms() const { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }
};

struct ErrorStats {
  AngleStats inc, azi, tf;  ///< degrees
  std::uint64_t frames = 0, excluded = 0, non_finite = 0;
  std::uint32_t flags_seen = 0;  ///< OR of every frame's flags
  void merge(const ErrorStats& o);
};

struct RunResult {
  ErrorStats err;
  fw::SamplerCounters counters;
  std::string calib_status = "lab";  ///< "lab", "blob ok", or why the blob was refused
  bool calibrated = true;
  DirectionalResult dir;  ///< every survey and dynamics record, and the survey counters
  std::vector<VibPeriod> vib_truth;  ///< the vibration and shocks the model applied, per dynamics period
  int stopped_by = 0;  ///< the signal that ended the run early (RunConfig::stop), or 0
};

/// Per-frame observer: the frame and the truth at its instant.
using FrameObserver = std::function<void(const fw::FrameResult&, const Truth&)>;

/// nullptr, or the reason run_scenario would refuse `cfg` (checked before any output is opened).
const char* check_run_config(const RunConfig& cfg);

/// Runs the scenario. Returns nullptr and fills `out`, or the reason the config is unusable.
const char* run_scenario(const RunConfig& cfg, RunResult& out, const FrameObserver& observe = {});

/// Signed angle errors (degrees) of a frame against the truth; tf against GTF or MTF per tf_type.
double inc_error_deg(const fw::FrameResult& r, const Truth& t);
double azi_error_deg(const fw::FrameResult& r, const Truth& t);
double tf_error_deg(const fw::FrameResult& r, const Truth& t);

/// Writes the truth file (JSON): the scenario and what evaluates φ(t) at any t.
void write_truth_json(std::FILE* out, const RunConfig& cfg, const SensorModel& sensors);

}  // namespace mwd::sim
