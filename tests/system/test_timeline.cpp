// The simulator's timeline (S9 part 5, docs/timeline.md): the "timeline" of a scenario file, its
// parsing and refusals, the continuous toolface across segments, the run length, the flow input,
// the vibration (RMS per dynamics period, band 5–50 Hz, how it enters the accelerometers), the
// shocks (saturated conversions, rate), the truth file, determinism, and that a run without a
// timeline is what it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../common/test_util.hpp"
#include "mwd/board/host_board.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/hal/sim/sim_adc.hpp"
#include "mwd/sim/cli.hpp"
#include "mwd/sim/probe_model.hpp"
#include "mwd/sim/scenario.hpp"

using namespace mwd::test;
namespace sim = mwd::sim;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kD2R = kPi / 180.0;
const std::string kSim = MWD_SIM_EXE;
const std::string kDemo = std::string(MWD_SOURCE_DIR) + "/host_sim/data/timeline_demo.json";

RunResult sim_cmd(const std::string& args, int timeout_s = 120) { return run(kSim + " " + args, timeout_s); }

/// A scenario file's text applied to a fresh RunCli; the top-level profile resolved as run_main does.
std::string apply_text(const std::string& text, sim::RunCli& rc) {
  std::string err = sim::apply_scenario_json(text, "t.json", rc);
  if (err.empty()) {
    EXPECT_TRUE(sim::profile_from_name(rc.profile, rc.cfg.sc.profile));
  }
  return err;
}

std::string apply_text(const std::string& text) {
  sim::RunCli rc;
  return apply_text(text, rc);
}

/// The sampler counters "sampler: conversions N, late N, dropped N, saturated N, ..." of a summary.
unsigned long long summary_count(const std::string& summary, const std::string& label) {
  const std::size_t at = summary.find("sampler:");
  if (at == std::string::npos) return ~0ull;
  const std::size_t k = summary.find(label + " ", at);
  if (k == std::string::npos) return ~0ull;
  return std::strtoull(summary.c_str() + k + label.size() + 1, nullptr, 10);
}

/// The sampler, SimAdc and model of a run (as run_scenario wires them), without the pipeline: the
/// model afterwards holds what it applied.
void drive(sim::ProbeModel& probe, const mwd::fw::BoardConfig& board, const mwd::fw::PollSequence& seq, double slot_s,
           std::uint64_t frames, double dynamics_period_s = 1.0) {
  const auto slot_ns = static_cast<std::int64_t>(std::llround(slot_s * 1e9));
  probe.set_frame_period(slot_ns * seq.count);
  probe.set_dynamics_period(dynamics_period_s);
  mwd::hal::sim::SimClock clock(-slot_ns);
  mwd::hal::sim::SimAdc adc(clock, probe, board.vref_v, board.code_max, board.conversion_ns);
  mwd::fw::RingBuffer<mwd::fw::RawFrame, 16> ring;
  mwd::fw::Sampler<16> sampler(adc, clock, board, seq, slot_ns, ring);
  mwd::fw::RawFrame raw;
  for (std::uint64_t n = 0; n < frames; ++n) {
    sampler.run_frame();
    while (ring.pop(raw)) {
    }
  }
}

sim::Segment seg(double d) {
  sim::Segment g;
  g.duration_s = d;
  return g;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(TimelineParse, TheDemoFileGivesItsSixSegmentsWithTheirKeys) {
  sim::RunCli rc;
  ASSERT_EQ(apply_text(read_file(kDemo), rc), "");
  const sim::Scenario& s = rc.cfg.sc;
  ASSERT_EQ(s.timeline.size(), 6u);
  const double want_d[] = {20, 12, 20, 4, 10, 12};
  const sim::Profile want_p[] = {sim::Profile::kRotate, sim::Profile::kStatic, sim::Profile::kStickSlip,
                                 sim::Profile::kStatic, sim::Profile::kSine,   sim::Profile::kStatic};
  const bool want_flow[] = {true, false, true, false, true, false};
  const std::vector<sim::SegmentState> segs = s.segments();
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(s.timeline[i].duration_s, want_d[i]) << i;
    EXPECT_EQ(segs[i].profile, want_p[i]) << i;
    EXPECT_EQ(segs[i].flow, want_flow[i]) << i;
  }
  EXPECT_EQ(segs[0].rps, 2.0);  // 120 rpm
  EXPECT_EQ(segs[0].vib_lat_g, 0.2);
  EXPECT_EQ(segs[1].vib_lat_g, 0.0);  // not the previous segment's
  EXPECT_EQ(segs[2].start_s, 32.0);
  EXPECT_EQ(segs[5].end_s, 78.0);
  EXPECT_EQ(s.duration_s(), 78.0);
  EXPECT_EQ(s.timeline_frames(0.008), 9750u);  // 78 s of 8 ms frames, exactly
  EXPECT_EQ(sim::validate(s), nullptr);
}

TEST(TimelineParse, AKeyASegmentDoesNotSetIsTheTopLevelsNotThePreviousSegments) {
  sim::RunCli rc;
  ASSERT_EQ(apply_text(R"({"rps": 0.5, "amp_deg": 7, "profile": "rotate", "timeline": [
      {"duration_s": 1, "rps": 3, "amp_deg": 20, "profile": "sine"}, {"duration_s": 1}]})",
                  rc),
            "");
  const std::vector<sim::SegmentState> segs = rc.cfg.sc.segments();
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].rps, 3.0);
  EXPECT_EQ(segs[0].profile, sim::Profile::kSine);
  EXPECT_EQ(segs[1].rps, 0.5);
  EXPECT_EQ(segs[1].amp_deg, 7.0);
  EXPECT_EQ(segs[1].profile, sim::Profile::kRotate);
}

TEST(TimelineParse, BadSegmentsAreRefusedNamingTheSegmentAndTheKey) {
  struct Case {
    const char* segment;  // the second segment (index 1)
    const char* key;      // the key the message must name
  };
  const Case cases[] = {
      {R"({"duration_s": 0})", "duration_s"},
      {R"({"duration_s": -2.5})", "duration_s"},
      {R"({"rps": 2})", "duration_s"},  // missing
      {R"({"duration_s": "10"})", "duration_s"},
      {R"({"duration_s": 1, "wobble": 3})", "wobble"},
      {R"({"duration_s": 1, "rps": "fast"})", "rps"},
      {R"({"duration_s": 1, "amp_deg": [1]})", "amp_deg"},
      {R"({"duration_s": 1, "vib_lat_g": -0.1})", "vib_lat_g"},
      {R"({"duration_s": 1, "vib_ax_g": -1})", "vib_ax_g"},
      {R"({"duration_s": 1, "shock_g": -5})", "shock_g"},
      {R"({"duration_s": 1, "shock_rate_hz": -1})", "shock_rate_hz"},
      {R"({"duration_s": 1, "profile": "spin"})", "profile"},
      {R"({"duration_s": 1, "profile": 3})", "profile"},
      {R"({"duration_s": 1, "flow": "on"})", "flow"},
      {R"({"duration_s": 1, "flow": 1})", "flow"},
  };
  for (const Case& c : cases) {
    const std::string text = std::string(R"({"timeline": [{"duration_s": 1}, )") + c.segment + "]}";
    const std::string err = apply_text(text);
    SCOPED_TRACE(text);
    ASSERT_FALSE(err.empty());
    EXPECT_EQ(err.rfind("t.json: ", 0), 0u) << err;
    EXPECT_NE(err.find("timeline segment 1 (counted from 0)"), std::string::npos) << err;
    EXPECT_NE(err.find("'" + std::string(c.key) + "'"), std::string::npos) << err;
  }
  // The same segment is accepted as the control.
  EXPECT_EQ(apply_text(R"({"timeline": [{"duration_s": 1}, {"duration_s": 1, "rps": 2, "vib_lat_g": 0.1}]})"), "");
  // Not a list, an empty list, a segment that is not an object.
  EXPECT_NE(apply_text(R"({"timeline": {"duration_s": 1}})").find("timeline: expected a non-empty list"), std::string::npos);
  EXPECT_NE(apply_text(R"({"timeline": []})").find("timeline: expected a non-empty list"), std::string::npos);
  EXPECT_NE(apply_text(R"({"timeline": [{"duration_s": 1}, 5]})").find("timeline segment 1 (counted from 0): expected an object"),
            std::string::npos);
  // "frames" and "timeline" in one file.
  EXPECT_NE(apply_text(R"({"frames": 100, "timeline": [{"duration_s": 1}]})").find("\"frames\" and \"timeline\""),
            std::string::npos);
}

TEST(TimelineParse, ValidateNamesTheSegmentOfAnEffectiveValueOutOfRange) {
  // The top-level values can come from flags after the file: validate checks what segments inherit.
  sim::Scenario s;
  s.timeline = {seg(1), seg(2)};
  EXPECT_EQ(sim::validate(s), nullptr);
  s.timeline[1].profile = sim::Profile::kStickSlip;
  s.freq_hz = 0;
  const char* why = sim::validate(s);
  ASSERT_NE(why, nullptr);
  EXPECT_NE(std::string(why).find("timeline segment 1 (counted from 0): freq_hz"), std::string::npos) << why;
  s.freq_hz = 2;
  s.timeline[0].vib_ax_g = -0.5;
  why = sim::validate(s);
  ASSERT_NE(why, nullptr);
  EXPECT_NE(std::string(why).find("timeline segment 0 (counted from 0): vib_ax_g"), std::string::npos) << why;
  s.timeline[0].vib_ax_g = 0.5;
  s.timeline[0].duration_s = 0;
  why = sim::validate(s);
  ASSERT_NE(why, nullptr);
  EXPECT_NE(std::string(why).find("timeline segment 0 (counted from 0): duration_s"), std::string::npos) << why;
}

TEST(TimelineCli, FramesWithATimelineIsAUsageError) {
  const RunResult flag = sim_cmd("run --scenario " + kDemo + " --frames 100 --format none");
  EXPECT_EQ(flag.exit_code, 2) << flag.err;
  EXPECT_NE(flag.err.find("--frames and a timeline"), std::string::npos) << flag.err;
  const std::string f = write_file("tl_frames_key.json", R"({"frames": 100, "timeline": [{"duration_s": 1}]})");
  const RunResult key = sim_cmd("run --scenario " + f + " --format none");
  EXPECT_EQ(key.exit_code, 2) << key.err;
  EXPECT_NE(key.err.find("\"frames\" and \"timeline\" together"), std::string::npos) << key.err;
  const std::string bad = write_file("tl_bad.json", R"({"timeline": [{"duration_s": 1}, {"duration_s": 1, "rps": "fast"}]})");
  const RunResult b = sim_cmd("run --scenario " + bad + " --format none");
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_NE(b.err.find("timeline segment 1 (counted from 0): 'rps': expected a number"), std::string::npos) << b.err;
}

// ---------------------------------------------------------------------------------------------
// Motion, run length, flow

TEST(TimelineMotion, ToolfaceIsContinuousAcrossSegmentsAndEachSegmentFollowsItsProfile) {
  sim::Scenario s;
  s.phi0_deg = 10;
  s.timeline = {seg(1.3), seg(0.7), seg(2.6), seg(0.9), seg(1.1), seg(0.5)};
  s.timeline[0].profile = sim::Profile::kRotate;
  s.timeline[0].rps = 2;
  s.timeline[1].profile = sim::Profile::kStatic;
  s.timeline[2].profile = sim::Profile::kStickSlip;
  s.timeline[2].rps = 1.5;
  s.timeline[2].freq_hz = 0.4;
  s.timeline[3].profile = sim::Profile::kSine;
  s.timeline[3].amp_deg = 25;
  s.timeline[3].freq_hz = 1.7;
  s.timeline[3].phi0_deg = 90;  // after the first segment: ignored (the toolface does not jump)
  s.timeline[4].profile = sim::Profile::kTwoSine;
  s.timeline[5].profile = sim::Profile::kRotate;
  s.timeline[5].rps = -3;
  ASSERT_EQ(sim::validate(s), nullptr);
  const std::vector<sim::SegmentState> segs = s.segments();
  // The fastest rate here is the stick-slip peak 8/3 × 1.5 rev/s: 25 rad/s; 1 µs either side of a
  // boundary moves φ by less than 3e-5 rad unless it jumps.
  for (std::size_t i = 1; i < segs.size(); ++i) {
    const double b = segs[i].start_s;
    EXPECT_EQ(s.phi_rad(b), segs[i - 1].phi_rad(b)) << "boundary " << i << ": phi(b) is where the previous segment ends";
    EXPECT_LT(std::fabs(s.phi_rad(b + 1e-6) - s.phi_rad(b - 1e-6)), 3e-5) << "boundary " << i;
  }
  // Inside: the profile relative to the segment start.
  const double t0 = segs[0].start_s + 0.4;
  EXPECT_EQ(s.phi_rad(t0), 10 * kD2R + 2 * kPi * 2 * t0);  // the first segment is the plain formula
  EXPECT_EQ(s.phi_rad(1.3 + 0.5), s.phi_rad(1.3));          // static holds where rotation stopped
  const double b3 = segs[3].start_s, ph3 = s.phi_rad(b3);
  for (double tau : {0.1, 0.3, 0.77})
    EXPECT_NEAR(s.phi_rad(b3 + tau), ph3 + 25 * kD2R * std::sin(2 * kPi * 1.7 * tau), 1e-12);
  const double b5 = segs[5].start_s;
  EXPECT_NEAR(s.phi_rad(b5 + 0.2) - s.phi_rad(b5), 2 * kPi * -3 * 0.2, 1e-12);
  // Stick-slip: its rate is 0 at the segment start (stick) and its mean is rps over whole cycles.
  const double b2 = segs[2].start_s;
  EXPECT_LT(std::fabs(s.phi_rad(b2 + 1e-4) - s.phi_rad(b2)), 1e-8);
  EXPECT_NEAR(s.phi_rad(b2 + 2.5) - s.phi_rad(b2), 2 * kPi * 1.5 * 2.5, 1e-9);  // one whole cycle of 0.4 Hz
  // The truth of the model is the same continuous φ.
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  sim::ProbeModel probe(s, mwd::board::kHostBoard, sensors);
  for (int n = 0; n < 518; ++n) {
    const double t = 0.0137 * n;  // 0 .. 7.08 s
    const double want = std::fmod(std::fmod(s.phi_rad(t), 2 * kPi) + 2 * kPi, 2 * kPi);
    EXPECT_NEAR(std::remainder(probe.truth(t).gtf_rad - want, 2 * kPi), 0.0, 1e-9) << t;
  }
}

TEST(TimelineMotion, RunLengthIsTheSumOfTheDurationsRoundedUpToWholeFrames) {
  sim::Scenario s;
  s.timeline = {seg(1.0), seg(0.5), seg(0.0125)};
  EXPECT_DOUBLE_EQ(s.duration_s(), 1.5125);
  EXPECT_EQ(s.timeline_frames(0.008), 190u);  // 189.06 frames → 190
  EXPECT_EQ(s.timeline_frames(0.0055), 275u);  // exactly 275: no spurious extra frame from rounding
  EXPECT_EQ(s.timeline_frames(0.0), 0u);
  sim::Scenario none;
  EXPECT_EQ(none.duration_s(), 0.0);
  EXPECT_EQ(none.timeline_frames(0.008), 0u);
  // The CLI runs that many frames: 190 frames of 8 slots (variant 1, 1 ms), 285 of 6 (variant 4).
  const std::string f = write_file("tl_len.json", R"({"slot_s": 0.001, "timeline": [{"duration_s": 1.0},
      {"duration_s": 0.5, "profile": "rotate"}, {"duration_s": 0.0125}]})");
  const std::string out = temp_dir() + "/tl_len_frames.csv";
  for (const auto& [variant, frames] : {std::pair<int, std::size_t>{1, 190}, {4, 253}}) {
    const RunResult r = sim_cmd("run --method none --scenario " + f + " --variant " + std::to_string(variant) +
                                " --frames-out " + out + " --format none");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(parse_csv(read_file(out)).rows.size(), frames) << "variant " << variant;
  }
}

TEST(TimelineMotion, FlowAtFollowsTheSegmentsAndBeforeTheFirstSetterTakesItsValue) {
  sim::Scenario s;
  s.timeline = {seg(2), seg(3), seg(1), seg(4), seg(2)};
  EXPECT_FALSE(s.has_flow());
  EXPECT_FALSE(s.flow_at(1.0));
  s.timeline[1].flow = true;   // [2, 5)
  s.timeline[3].flow = false;  // [6, 10)
  ASSERT_TRUE(s.has_flow());
  struct P {
    double t;
    bool flow;
  };
  for (const P p : {P{-1, true}, P{0, true}, P{1.99, true},  // before the first setter: its value
                    P{2, true}, P{4.9, true}, P{5, true}, P{5.99, true},  // segment 2 keeps segment 1's
                    P{6, false}, P{9.99, false}, P{10, false}, P{11.5, false}, P{100, false}})
    EXPECT_EQ(s.flow_at(p.t), p.flow) << "t = " << p.t;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  const sim::ProbeModel probe(s, mwd::board::kHostBoard, sensors);
  EXPECT_TRUE(probe.has_flow());
  for (int n = -4; n < 52; ++n) EXPECT_EQ(probe.flow_at(0.25 * n), s.flow_at(0.25 * n)) << 0.25 * n;
  // The first setter says false: everything before it is off.
  s.timeline[1].flow = false;
  EXPECT_FALSE(s.flow_at(0.5));
}

// ---------------------------------------------------------------------------------------------
// Vibration

TEST(TimelineVibration, RealisedRmsPerDynamicsPeriodIsTheRequestedOne) {
  sim::Scenario s;
  s.ideal = true;
  s.timeline = {seg(30), seg(5)};
  s.timeline[0].profile = sim::Profile::kRotate;
  s.timeline[0].rps = 2;
  s.timeline[0].vib_lat_g = 0.3;
  s.timeline[0].vib_ax_g = 0.12;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  for (const auto& [variant, slot] : {std::pair<int, double>{1, 0.001}, {4, 0.001}, {1, 0.0005}}) {
    SCOPED_TRACE("variant " + std::to_string(variant) + ", slot " + std::to_string(slot));
    const mwd::fw::PollSequence seq = mwd::fw::kTable1[variant - 1];
    const double frame = slot * seq.count;
    sim::ProbeModel probe(s, mwd::board::kHostBoardIdeal, sensors);
    drive(probe, mwd::board::kHostBoardIdeal, seq, slot, s.timeline_frames(frame));
    const std::vector<sim::VibPeriod>& per = probe.vibration_periods();
    ASSERT_GE(per.size(), 35u);  // the last frame may reach past the timeline's end
    ASSERT_LE(per.size(), 36u);
    for (std::size_t k = 0; k < 30; ++k) {
      EXPECT_NEAR(per[k].lat_vib_g() / 0.3, 1.0, 0.03) << "period " << k;
      EXPECT_NEAR(per[k].ax_vib_g() / 0.12, 1.0, 0.03) << "period " << k;
      // Each lateral axis carries half the lateral mean square.
      EXPECT_NEAR(std::sqrt(per[k].sum_ax2 / per[k].n_gx) / (0.3 / std::sqrt(2.0)), 1.0, 0.05) << k;
      EXPECT_NEAR(std::sqrt(per[k].sum_ay2 / per[k].n_gy) / (0.3 / std::sqrt(2.0)), 1.0, 0.05) << k;
      EXPECT_NEAR(per[k].t_end_s, static_cast<double>(k + 1), 1e-12);
      EXPECT_GT(per[k].n_gx, 100u);
    }
    for (std::size_t k = 30; k < 35; ++k) {  // the quiet segment
      EXPECT_EQ(per[k].lat_vib_g(), 0.0) << k;
      EXPECT_EQ(per[k].ax_vib_g(), 0.0) << k;
    }
  }
}

TEST(TimelineVibration, ItsSpectrumIsIn5To50HzWithoutDcAndTheAxesAreIndependent) {
  sim::Scenario s;
  s.timeline = {seg(40)};
  s.timeline[0].vib_lat_g = 0.2;
  s.timeline[0].vib_ax_g = 0.2;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  const sim::ProbeModel probe(s, mwd::board::kHostBoard, sensors);
  // 8 s at 1 kHz from t = 3 s; a DFT every 0.125 Hz up to 150 Hz, per axis.
  constexpr std::size_t kN = 8000;
  constexpr double kFs = 1000;
  std::vector<double> x[3];
  for (std::size_t n = 0; n < kN; ++n) {
    const auto v = probe.vibration_g(3.0 + static_cast<double>(n) / kFs);
    for (int ax = 0; ax < 3; ++ax) x[ax].push_back(v(ax));
  }
  for (int ax = 0; ax < 3; ++ax) {
    SCOPED_TRACE("axis " + std::to_string(ax));
    double ms = 0;
    for (double v : x[ax]) ms += v * v / kN;
    double in_band = 0, below = 0, above = 0;
    for (std::size_t k = 0; k <= 1200; ++k) {
      const double f = static_cast<double>(k) * kFs / kN;
      const double wr = std::cos(2 * kPi * f / kFs), wi = -std::sin(2 * kPi * f / kFs);
      double re = 0, im = 0, zr = 1, zi = 0;
      for (double v : x[ax]) {
        re += v * zr;
        im += v * zi;
        const double nr = zr * wr - zi * wi;
        zi = zr * wi + zi * wr;
        zr = nr;
      }
      const double p = (re * re + im * im) * (k == 0 ? 1.0 : 2.0) / kN / kN;  // one-sided power
      if (f < 4.5) {
        below += p;
      } else if (f <= 50.5) {
        in_band += p;
      } else {
        above += p;
      }
    }
    EXPECT_NEAR(ms, 0.2 * 0.2 / (ax < 2 ? 2 : 1), 0.2 * 0.2 * 0.02);
    EXPECT_NEAR((in_band + below + above) / ms, 1.0, 0.01);  // Parseval: the DFT saw all the power
    EXPECT_GT(in_band / ms, 0.99);
    EXPECT_LT(below / ms, 0.005);
    EXPECT_LT(above / ms, 0.005);
    // No DC: the mean over every second is a small fraction of the RMS.
    double worst_mean = 0;
    for (std::size_t sec = 0; sec < 8; ++sec) {
      double sum = 0;
      for (std::size_t n = sec * 1000; n < (sec + 1) * 1000; ++n) sum += x[ax][n];
      worst_mean = std::max(worst_mean, std::fabs(sum / 1000) / std::sqrt(ms));
      EXPECT_LT(std::fabs(sum / 1000) / std::sqrt(ms), 0.06) << "second " << sec;
    }
    std::printf("[vibration] axis %d: RMS %.5f g, power in 4.5-50.5 Hz %.4f %%, below %.4f %%, above %.4f %%, "
                "largest 1 s mean %.2f %% of the RMS\n",
                ax, std::sqrt(ms), 100 * in_band / ms, 100 * below / ms, 100 * above / ms, 100 * worst_mean);
  }
  // The axes are independent processes (not one signal on three axes).
  for (const auto& [i, j] : {std::pair<int, int>{0, 1}, {0, 2}, {1, 2}}) {
    double sij = 0, sii = 0, sjj = 0;
    for (std::size_t n = 0; n < kN; ++n) {
      sij += x[i][n] * x[j][n];
      sii += x[i][n] * x[i][n];
      sjj += x[j][n] * x[j][n];
    }
    EXPECT_LT(std::fabs(sij) / std::sqrt(sii * sjj), 0.3) << i << "," << j;
  }
  // Not periodic at one second (the grid is off whole hertz): a(t + 1 s) is not a(t).
  double d2 = 0, s2 = 0;
  for (std::size_t n = 0; n + 1000 < kN; ++n) {
    d2 += (x[0][n] - x[0][n + 1000]) * (x[0][n] - x[0][n + 1000]);
    s2 += x[0][n] * x[0][n];
  }
  EXPECT_GT(d2 / s2, 0.5);
}

TEST(TimelineVibration, EntersTheAccelerometersAsGMinusABeforeTheSensorErrorsAndSparesTheMagnetometers) {
  sim::Scenario s;
  s.ideal = true;  // identity calibration, no noise: the reading is g − a itself
  s.timeline = {seg(5)};
  s.timeline[0].profile = sim::Profile::kRotate;
  s.timeline[0].vib_lat_g = 0.4;
  s.timeline[0].vib_ax_g = 0.3;
  const mwd::fw::BoardConfig& board = mwd::board::kHostBoardIdeal;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  sim::ProbeModel probe(s, board, sensors);
  sim::Scenario still = s;
  still.timeline[0].vib_lat_g.reset();
  still.timeline[0].vib_ax_g.reset();
  sim::ProbeModel quiet(still, board, sensors);
  double max_a = 0;
  for (std::int64_t t_ns = 0; t_ns < 2'000'000'000; t_ns += 3'700'001) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    const auto a = probe.vibration_g(t);
    for (int c = 0; c < 6; ++c) {
      const auto mux = board.mux_address[static_cast<std::size_t>(c)];
      const auto& an = board.analog[static_cast<std::size_t>(c)];
      const double v = (probe.volts(mux, t_ns) - an.offset_v) / an.volts_per_unit;
      const double v0 = (quiet.volts(mux, t_ns) - an.offset_v) / an.volts_per_unit;
      if (c < 3) {
        EXPECT_NEAR(v, v0 - a(c), 1e-12) << "channel " << c << " t " << t;
        EXPECT_NEAR(v0, probe.true_value(static_cast<mwd::algo::Channel>(c), t), 1e-12);
        max_a = std::max(max_a, std::fabs(a(c)));
      } else {
        EXPECT_EQ(v, v0) << "magnetometer " << c;
      }
    }
  }
  EXPECT_GT(max_a, 0.3);  // the vibration was there to be seen
}

// ---------------------------------------------------------------------------------------------
// Shocks

TEST(TimelineShocks, AboveTheRangeTheySaturateTheConversionsAtTheRequestedRate) {
  // The accelerometers' range on the host board: ±2.048 g (1 V/g about 2.048 V, 0..4.096 V); the
  // shocks are just above it (2.3 g), whatever the gravity and vibration on the axis.
  const auto& acc = mwd::board::kHostBoard.analog[0];
  const double range_g = acc.offset_v / acc.volts_per_unit;
  ASSERT_NEAR(range_g, 2.048, 1e-12);
  const std::string f = write_file("tl_shock.json", R"({"timeline": [
      {"duration_s": 200, "profile": "rotate", "rps": 1, "shock_g": 2.3, "shock_rate_hz": 1, "vib_lat_g": 0.1},
      {"duration_s": 20, "profile": "static"}]})");
  const std::string truth = temp_dir() + "/tl_shock_truth.json";
  const std::string frames = temp_dir() + "/tl_shock_frames.csv";
  const RunResult r = sim_cmd("run --method none --scenario " + f + " --truth " + truth + " --frames-out " + frames);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(truth));
  const auto& tl = j.at("timeline");
  ASSERT_EQ(tl.size(), 2u);
  const int shocks = tl[0].at("shocks").get<int>();
  EXPECT_EQ(tl[1].at("shocks").get<int>(), 0);
  // Poisson: 200 expected, σ ≈ 14.
  EXPECT_NEAR(shocks, 200, 4 * std::sqrt(200.0)) << "rate";
  int per_period = 0;
  for (const auto& p : j.at("dynamics_periods")) per_period += p.at("shocks").get<int>();
  EXPECT_EQ(per_period, shocks);
  // Every accelerometer conversion during a pulse saturates, and only those: gx, gy, gz are slots
  // 0, 1, 2 of variant 1, converted at n·8 ms + k·1 ms; a pulse is [start, start + 8 ms).
  const std::vector<double> starts = j.at("shocks_s").get<std::vector<double>>();
  ASSERT_EQ(starts.size(), static_cast<std::size_t>(shocks));
  unsigned long long want = 0;
  for (std::int64_t k = 0; k < 3; ++k) {
    for (std::int64_t n = 0; n < 27500; ++n) {
      const double tc = static_cast<double>(n * 8'000'000 + k * 1'000'000) * 1e-9;
      const auto it = std::upper_bound(starts.begin(), starts.end(), tc);
      if (it != starts.begin() && tc < *(it - 1) + 0.008) ++want;
    }
  }
  EXPECT_GE(want, 3ull * starts.size() - 12);  // about 3 a shock (fewer where two overlap)
  EXPECT_EQ(summary_count(r.out, "saturated"), want) << r.out;
  const Csv csv = parse_csv(read_file(frames));
  std::size_t saturated_frames = 0;
  for (std::size_t n = 0; n < csv.rows.size(); ++n)
    if (("|" + csv.str(n, "flag_names") + "|").find("|SATURATED|") != std::string::npos) ++saturated_frames;
  EXPECT_GE(saturated_frames, static_cast<std::size_t>(shocks));  // a pulse spans one or two frames
  EXPECT_LE(saturated_frames, 2u * static_cast<std::size_t>(shocks));
  // The same timeline without shocks: nothing saturates.
  const std::string f0 = write_file("tl_noshock.json", R"({"timeline": [
      {"duration_s": 200, "profile": "rotate", "rps": 1, "shock_g": 0, "shock_rate_hz": 1, "vib_lat_g": 0.1},
      {"duration_s": 20, "profile": "static"}]})");
  const RunResult r0 = sim_cmd("run --method none --scenario " + f0);
  ASSERT_EQ(r0.exit_code, 0) << r0.err;
  EXPECT_EQ(summary_count(r0.out, "saturated"), 0ull) << r0.out;
}

TEST(TimelineShocks, APulseLastsOneFramePeriodAndTheModelSeesTheRate) {
  sim::Scenario s;
  s.timeline = {seg(500)};
  s.timeline[0].shock_g = 10;
  s.timeline[0].shock_rate_hz = 4;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  sim::ProbeModel probe(s, mwd::board::kHostBoard, sensors);
  probe.set_frame_period(6'000'000);  // 6 ms
  const std::vector<double>& t = probe.shock_starts();
  EXPECT_NEAR(static_cast<double>(t.size()), 2000, 4 * std::sqrt(2000.0));
  ASSERT_TRUE(std::is_sorted(t.begin(), t.end()));
  // Exponential gaps: mean 1/rate, and as many gaps below the median ln2/rate as above.
  double sum = 0;
  std::size_t below = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    sum += t[i] - t[i - 1];
    below += (t[i] - t[i - 1]) < std::log(2.0) / 4;
  }
  EXPECT_NEAR(sum / static_cast<double>(t.size() - 1), 0.25, 0.02);
  EXPECT_NEAR(static_cast<double>(below) / static_cast<double>(t.size() - 1), 0.5, 0.05);
  // An isolated pulse is on for [start, start + 6 ms) and off around it.
  std::size_t checked = 0;
  for (std::size_t i = 1; i + 1 < t.size(); ++i) {
    if (t[i + 1] - t[i] < 0.007 || t[i] - t[i - 1] < 0.007) continue;
    ++checked;
    EXPECT_TRUE(probe.shock_at(t[i])) << i;
    EXPECT_TRUE(probe.shock_at(t[i] + 0.0059)) << i;
    EXPECT_FALSE(probe.shock_at(t[i] + 0.0061)) << i;
    EXPECT_FALSE(probe.shock_at(t[i] - 1e-6)) << i;
  }
  EXPECT_GT(checked, 1800u);
}

// ---------------------------------------------------------------------------------------------
// The truth file, determinism, the run without a timeline

TEST(TimelineTruth, RecordsEachSegmentAndEachDynamicsPeriod) {
  const std::string truth = temp_dir() + "/tl_demo_truth.json";
  const RunResult r = sim_cmd("run --scenario " + kDemo + " --truth " + truth + " --format none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(truth));
  EXPECT_EQ(j.at("frames").get<std::uint64_t>(), 9750u);
  const auto& tl = j.at("timeline");
  ASSERT_EQ(tl.size(), 6u);
  const double starts[] = {0, 20, 32, 52, 56, 66, 78};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(tl[i].at("segment").get<std::size_t>(), i);
    EXPECT_EQ(tl[i].at("start_s").get<double>(), starts[i]);
    EXPECT_EQ(tl[i].at("end_s").get<double>(), starts[i + 1]);
    EXPECT_TRUE(tl[i].contains("flow"));
    EXPECT_TRUE(tl[i].contains("phi_start_deg"));
  }
  EXPECT_EQ(tl[0].at("profile"), "rotate");
  EXPECT_EQ(tl[0].at("rps").get<double>(), 2.0);
  EXPECT_EQ(tl[0].at("vib_lat_g").get<double>(), 0.2);
  EXPECT_EQ(tl[4].at("profile"), "sine");
  EXPECT_TRUE(tl[4].at("flow").get<bool>());
  EXPECT_FALSE(tl[5].at("flow").get<bool>());
  // 40 turns in 20 s at 120 rpm: the static segment holds 14400 degrees.
  EXPECT_NEAR(tl[1].at("phi_start_deg").get<double>(), 14400.0, 1e-6);
  const auto& per = j.at("dynamics_periods");
  ASSERT_EQ(per.size(), 78u);
  for (std::size_t k = 0; k < per.size(); ++k) {
    EXPECT_NEAR(per[k].at("t_end_s").get<double>(), static_cast<double>(k + 1), 1e-12);
    const double lat = per[k].at("lat_vib_g").get<double>();
    if (k < 20) {
      EXPECT_NEAR(lat, 0.2, 0.006) << k;
    } else {
      EXPECT_EQ(lat, 0.0) << k;
    }
    EXPECT_EQ(per[k].at("ax_vib_g").get<double>(), 0.0);
    EXPECT_EQ(per[k].at("shocks").get<int>(), 0);
  }
  // The periods are the run's dynamics periods (--dynamics-period-s, the directional module's).
  const RunResult r2 = sim_cmd("run --scenario " + kDemo + " --dynamics-period-s 2 --truth " + truth + " --format none");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const nlohmann::json j2 = nlohmann::json::parse(read_file(truth));
  EXPECT_EQ(j2.at("dynamics_period_s").get<double>(), 2.0);
  const auto& per2 = j2.at("dynamics_periods");
  ASSERT_EQ(per2.size(), 39u);
  EXPECT_NEAR(per2[9].at("t_end_s").get<double>(), 20.0, 1e-12);
  EXPECT_NEAR(per2[9].at("lat_vib_g").get<double>(), 0.2, 0.006);
  EXPECT_EQ(per2[10].at("lat_vib_g").get<double>(), 0.0);
}

TEST(TimelineDeterminism, TheSameScenarioGivesTheSameRunBitForBitAndTheSeedChangesIt) {
  const std::string f = write_file("tl_det.json", R"({"seed": 5, "timeline": [
      {"duration_s": 3, "profile": "rotate", "rps": 2, "vib_lat_g": 0.2, "vib_ax_g": 0.1, "shock_g": 8, "shock_rate_hz": 3},
      {"duration_s": 1, "profile": "sine", "amp_deg": 5}]})");
  auto samples = [&](const std::string& extra, const std::string& name) {
    const std::string out = temp_dir() + "/" + name;
    const RunResult r = sim_cmd("run --scenario " + f + " " + extra + " --samples " + out + " --format none");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_file(out);
  };
  const std::string a = samples("", "tl_det_a.csv"), b = samples("", "tl_det_b.csv");
  ASSERT_GT(a.size(), 10000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, samples("--seed 6", "tl_det_c.csv"));
}

TEST(TimelineUnchanged, ARunWithoutATimelineIsTodaysAndAOneSegmentTimelineEqualsIt) {
  // A one-segment timeline without vibration is the plain run: the same samples and frames, bit for
  // bit (the formula, the noise stream and the sensor draw are untouched by the timeline).
  for (const std::string motion : {"\"profile\": \"sine\", \"amp_deg\": 30, \"freq_hz\": 2",
                                   "\"profile\": \"rotate\", \"rps\": 1.7", "\"profile\": \"two_sine\"",
                                   "\"profile\": \"stick_slip\", \"rps\": 1.5, \"freq_hz\": 0.5"}) {
    SCOPED_TRACE(motion);
    const std::string plain = write_file("tl_plain.json", "{\"phi0_deg\": 33, \"frames\": 500, " + motion + "}");
    const std::string one = write_file("tl_one.json", "{\"phi0_deg\": 33, \"timeline\": [{\"duration_s\": 4, " + motion + "}]}");
    const std::string d = temp_dir() + "/";
    const RunResult rp = sim_cmd("run --scenario " + plain + " --samples " + d + "p.csv --frames-out " + d + "pf.csv --truth " +
                                 d + "pt.json");
    const RunResult r1 = sim_cmd("run --scenario " + one + " --samples " + d + "o.csv --frames-out " + d + "of.csv --truth " +
                                 d + "ot.json");
    ASSERT_EQ(rp.exit_code, 0) << rp.err;
    ASSERT_EQ(r1.exit_code, 0) << r1.err;
    EXPECT_EQ(parse_csv(read_file(d + "pf.csv")).rows.size(), 500u);
    EXPECT_EQ(read_file(d + "p.csv"), read_file(d + "o.csv"));
    EXPECT_EQ(read_file(d + "pf.csv"), read_file(d + "of.csv"));
    // The plain run's truth has no timeline keys; the timeline's has them.
    const nlohmann::json pt = nlohmann::json::parse(read_file(d + "pt.json"));
    const nlohmann::json ot = nlohmann::json::parse(read_file(d + "ot.json"));
    EXPECT_FALSE(pt.contains("timeline"));
    EXPECT_FALSE(pt.contains("dynamics_periods"));
    EXPECT_TRUE(ot.contains("timeline"));
    EXPECT_EQ(ot.at("dynamics_periods").size(), 4u);
  }
  // The model without a timeline: no accounting, no shocks, no flow, no vibration.
  sim::Scenario s;
  const sim::SensorModel sensors = sim::make_sensor_model(s);
  sim::ProbeModel probe(s, mwd::board::kHostBoard, sensors);
  drive(probe, mwd::board::kHostBoard, mwd::fw::kTable1[0], 0.001, 200);
  EXPECT_TRUE(probe.vibration_periods().empty());
  EXPECT_TRUE(probe.shock_starts().empty());
  EXPECT_FALSE(probe.has_flow());
  EXPECT_EQ(probe.vibration_g(0.3).norm(), 0.0);
}
