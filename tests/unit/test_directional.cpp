// The directional module (firmware/include/mwd/fw/directional.hpp) on synthetic frames: motion
// state, survey acquisition and its counters, dynamics records, shocks, the survey store and its
// numbering, configuration checks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "mwd/algo/static_solution.hpp"
#include "mwd/fw/can/command.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/pipeline.hpp"

namespace algo = mwd::algo;
namespace fw = mwd::fw;

namespace {

constexpr double kD2R = 0.017453292519943295769;
constexpr std::int64_t kFrameNs = 8'000'000, kSlotNs = 1'000'000;

struct Sink {
  std::vector<fw::SurveyRecord> surveys;
  std::vector<fw::DynamicsRecord> periods;
  void survey(const fw::SurveyRecord& s) { surveys.push_back(s); }
  void dynamics(const fw::DynamicsRecord& d) { periods.push_back(d); }
};

/// A probe without sensor errors: toolface phi(t) (rad), inclination 45°, azimuth 120°, dip 60°,
/// B 50 000 nT; per-frame extras: lateral acceleration, saturation, flags, flow.
struct Rig {
  std::function<double(double)> phi = [](double) { return 0.3; };
  std::function<double(double)> ax = [](double) { return 0.0; };  ///< lateral acceleration along x (g)
  std::function<bool(std::uint32_t)> saturated = [](std::uint32_t) { return false; };
  std::function<std::uint32_t(std::uint32_t)> flags = [](std::uint32_t) { return 0u; };
  std::function<fw::Flow(std::uint32_t)> flow = [](std::uint32_t) { return fw::Flow::kNoInput; };
  fw::DirectionalConfig dc{};
  fw::PipelineConfig pc{};
  Sink out;
  fw::SurveyCounters counters{};
  std::vector<fw::MotionState> states;
  const fw::SurveyRecord* latest = nullptr;

  void run(std::uint32_t frames) {
    pc.method = fw::Method::kAuto;
    pc.expected_mask = 0x3F;  // six sensor channels
    fw::Pipeline<double> pipe(pc);
    fw::Directional<double, 4, 60> dir(dc, pc);
    for (std::uint32_t n = 0; n < frames; ++n) {
      algo::FrameSamples<double> f;
      for (int k = 0; k < 6; ++k) {
        const std::int64_t t = static_cast<std::int64_t>(n) * kFrameNs + k * kSlotNs;
        const double ts = 1e-9 * static_cast<double>(t);
        algo::Vec3<double> g, m;
        algo::forward_model(45 * kD2R, 120 * kD2R, phi(ts), 60 * kD2R, g, m);
        const double v = k < 3 ? g[k] - (k == 0 ? ax(ts) : 0.0) : m[k - 3] * 50000.0;
        f.value[static_cast<std::size_t>(k)] = v;
        f.t_ns[static_cast<std::size_t>(k)] = t;
        f.present = static_cast<std::uint8_t>(f.present | (1u << k));
      }
      f.seq = n;
      f.flags = flags(n);
      if (saturated(n)) f.flags |= algo::kFlagSaturated;
      dir.push_samples(f, flow(n), saturated(n), f.t_ns[0]);
      pipe.push(f, [&](const fw::FrameResult& r) {
        dir.on_result(r, pipe.last_solution(), out);
        states.push_back(dir.state());
      });
    }
    counters = dir.counters();
    static fw::SurveyRecord keep;
    latest = dir.survey(0);
    if (latest) {
      keep = *latest;
      latest = &keep;
    }
  }
};

double rpm_to_rad_s(double rpm) { return rpm * 2 * M_PI / 60; }

}  // namespace

TEST(Directional, SteadyRotationGivesItsRpmAndRotating) {
  Rig rig;
  const double w = rpm_to_rad_s(120);
  rig.phi = [&](double t) { return 0.2 + w * t; };
  rig.run(1500);  // 12 s
  ASSERT_GE(rig.out.periods.size(), 11u);
  for (std::size_t k = 1; k < rig.out.periods.size(); ++k) {
    const fw::DynamicsRecord& d = rig.out.periods[k];
    EXPECT_NEAR(d.rpm, 120.0, 0.01) << k;
    EXPECT_NEAR(d.rpm_min, 120.0, 0.05) << k;
    EXPECT_NEAR(d.rpm_max, 120.0, 0.05) << k;
    EXPECT_EQ(d.state, fw::MotionState::kRotating) << k;
    EXPECT_LT(d.stick_slip, 0.01) << k;
    EXPECT_LT(d.lat_vib_g, 2e-4) << k << ": noise-free: what remains of the magnetometers' skew";
    EXPECT_LT(d.ax_vib_g, 1e-6) << k;
    EXPECT_EQ(d.t_end_ns, static_cast<std::int64_t>(k + 1) * 1'000'000'000) << k;
  }
  EXPECT_TRUE(rig.out.surveys.empty());
}

TEST(Directional, NegativeRotationIsNegativeRpm) {
  Rig rig;
  const double w = rpm_to_rad_s(-45);
  rig.phi = [&](double t) { return w * t; };
  rig.run(500);
  ASSERT_GE(rig.out.periods.size(), 3u);
  EXPECT_NEAR(rig.out.periods[2].rpm, -45.0, 0.01);
  EXPECT_EQ(rig.out.periods[2].state, fw::MotionState::kRotating);
}

TEST(Directional, StickSlipWindowExtremesAndIndex) {
  Rig rig;
  // Rate w(1 - cos Wt): between 0 and 2w, mean w; W = 2π·0.5 Hz.
  const double w = rpm_to_rad_s(100), W = 2 * M_PI * 0.5;
  rig.phi = [&](double t) { return w * t - (w / W) * std::sin(W * t); };
  rig.run(1875);  // 15 s
  const fw::DynamicsRecord& d = rig.out.periods.back();
  EXPECT_NEAR(d.rpm_min, 0.0, 2.0);
  EXPECT_NEAR(d.rpm_max, 200.0, 2.0);
  EXPECT_NEAR(d.stick_slip, 1.0, 0.03);  // (200 − 0) / (2·100)
  EXPECT_EQ(d.state, fw::MotionState::kRotating);
}

TEST(Directional, OneSurveyPerQuietPeriodAfterSettleAndAverage) {
  Rig rig;
  rig.run(1250);  // 10 s at rest
  ASSERT_EQ(rig.out.surveys.size(), 1u);
  const fw::SurveyRecord& s = rig.out.surveys[0];
  EXPECT_EQ(s.number, 1u);
  // The first STATIC frame is the second result (a rate needs two frames): settle from 8 ms.
  EXPECT_GE(s.t_start_ns, 5'000'000'000 + kFrameNs);
  EXPECT_LT(s.t_start_ns, 5'000'000'000 + 3 * kFrameNs);
  EXPECT_GE(s.t_end_ns - s.t_start_ns, 2'000'000'000 - 2 * kFrameNs);
  EXPECT_LT(s.t_end_ns - s.t_start_ns, 2'000'000'000);
  EXPECT_EQ(s.frames, 250u);
  EXPECT_NEAR(s.inc_deg, 45.0, 1e-9);
  EXPECT_NEAR(s.azi_deg, 120.0, 1e-9);
  EXPECT_NEAR(s.tf_deg, 0.3 / kD2R, 1e-9);
  EXPECT_NEAR(s.gtotal_g, 1.0, 1e-12);
  EXPECT_NEAR(s.btotal_nT, 50000.0, 1e-6);
  EXPECT_NEAR(s.dip_deg, 60.0, 1e-9);
  EXPECT_EQ(s.tf_type, algo::ToolfaceType::kGravity);
  EXPECT_EQ(s.flags, 0u);
  EXPECT_LT(s.inc_sd_deg, 1e-9);
  EXPECT_EQ(rig.counters.taken, 1u);
  for (std::size_t k = 0; k < rig.out.periods.size(); ++k)
    EXPECT_EQ(rig.out.periods[k].state, fw::MotionState::kStatic) << k;
}

TEST(Directional, ShortQuietPeriodGivesNoSurveyAndIsCounted) {
  Rig rig;
  const double w = rpm_to_rad_s(60);
  // Rotating, 4 s at rest (shorter than 5 s settle + 2 s average), rotating, 8 s at rest.
  rig.phi = [&](double t) {
    if (t < 2) return w * t;
    if (t < 6) return w * 2;
    if (t < 8) return w * 2 + w * (t - 6);
    return w * 4;
  };
  rig.run(2500);  // 20 s
  ASSERT_EQ(rig.out.surveys.size(), 1u);
  EXPECT_EQ(rig.counters.short_periods, 1u);
  EXPECT_EQ(rig.counters.moved, 0u);
  EXPECT_GE(rig.out.surveys[0].t_start_ns, 13'000'000'000);  // 8 s + 5 s settle
}

TEST(Directional, MotionWhileAveragingIsCountedMoved) {
  Rig rig;
  const double w = rpm_to_rad_s(60);
  rig.phi = [&](double t) { return t < 6 ? 0.0 : w * (t - 6); };  // rest 6 s (inside the average), then turn
  rig.run(1000);
  EXPECT_TRUE(rig.out.surveys.empty());
  EXPECT_EQ(rig.counters.moved, 1u);
}

TEST(Directional, SensorFaultInTheQuietPeriodGivesNoSurvey) {
  Rig rig;
  rig.flags = [](std::uint32_t n) { return n == 700 ? static_cast<std::uint32_t>(algo::kFlagSpike) : 0u; };
  rig.run(1250);
  EXPECT_TRUE(rig.out.surveys.empty());
  EXPECT_EQ(rig.counters.faulted, 1u);
}

TEST(Directional, FlowOnRulesOutStatic) {
  Rig rig;
  rig.flow = [](std::uint32_t) { return fw::Flow::kOn; };
  rig.run(1250);
  EXPECT_TRUE(rig.out.surveys.empty());
  for (const auto& d : rig.out.periods) {
    EXPECT_EQ(d.state, fw::MotionState::kSliding);
    EXPECT_EQ(d.flow, fw::Flow::kOn);
  }
  Rig off;
  off.flow = [](std::uint32_t) { return fw::Flow::kOff; };
  off.run(1250);
  EXPECT_EQ(off.out.surveys.size(), 1u);
}

TEST(Directional, SlowCreepWhileAveragingRaisesStability) {
  Rig rig;
  // 0.3 rpm creep: below the STATIC thresholds, 3.6 degrees of toolface over the 2 s average.
  const double w = rpm_to_rad_s(0.3);
  rig.phi = [&](double t) { return w * t; };
  rig.run(1250);
  ASSERT_EQ(rig.out.surveys.size(), 1u);
  EXPECT_NE(rig.out.surveys[0].flags & algo::kFlagStability, 0u);
  EXPECT_NEAR(rig.out.surveys[0].tf_sd_deg, 3.6 / std::sqrt(12.0), 0.1);
  Rig still;
  still.run(1250);
  ASSERT_EQ(still.out.surveys.size(), 1u);
  EXPECT_EQ(still.out.surveys[0].flags & algo::kFlagStability, 0u);
}

TEST(Directional, LateralVibrationIsMeasured) {
  Rig rig;
  const double w = rpm_to_rad_s(120);
  rig.phi = [&](double t) { return w * t; };
  // 0.2 g at 20 Hz along x: RMS 0.1414 g of the lateral vector.
  rig.ax = [](double t) { return 0.2 * std::sin(2 * M_PI * 20 * t); };
  rig.run(1000);
  ASSERT_GE(rig.out.periods.size(), 5u);
  for (std::size_t k = 1; k < rig.out.periods.size(); ++k) {
    EXPECT_NEAR(rig.out.periods[k].lat_vib_g, 0.2 / std::sqrt(2.0), 0.2 / std::sqrt(2.0) * 0.2) << k;
    EXPECT_LT(rig.out.periods[k].ax_vib_g, 0.01) << k;
  }
}

TEST(Directional, ShocksCountOneEventPerRun) {
  Rig rig;
  // Runs of saturated frames: 100..102 (one event), 104 (8 ms later: same event), 120 (~130 ms
  // after: a new one), 300 (another period).
  rig.saturated = [](std::uint32_t n) { return (n >= 100 && n <= 102) || n == 104 || n == 120 || n == 300; };
  rig.run(500);
  ASSERT_GE(rig.out.periods.size(), 3u);
  EXPECT_EQ(rig.out.periods[0].shocks, 2u);
  EXPECT_EQ(rig.out.periods[1].shocks, 0u);
  EXPECT_EQ(rig.out.periods[2].shocks, 1u);
}

TEST(Directional, SurveyStoreKeepsTheLastAndNumbersFromOne) {
  fw::PipelineConfig pc;
  pc.method = fw::Method::kAuto;
  pc.expected_mask = 0x3F;
  fw::DirectionalConfig dc;
  dc.settle_s = 0.1;
  dc.average_s = 0.1;
  fw::Directional<double, 4, 60> dir(dc, pc);
  fw::Pipeline<double> pipe(pc);
  Sink out;
  // Alternate 1 s at rest and 0.5 s turning, six times: six surveys, four kept.
  for (std::uint32_t n = 0; n < 6 * 190; ++n) {
    const double ts = 0.008 * n;
    const double phase = std::fmod(ts, 1.52);
    const double phi = phase < 1.0 ? 0.0 : rpm_to_rad_s(60) * (phase - 1.0);
    algo::FrameSamples<double> f;
    algo::Vec3<double> g, m;
    algo::forward_model(45 * kD2R, 120 * kD2R, phi, 60 * kD2R, g, m);
    for (int k = 0; k < 6; ++k) {
      f.value[static_cast<std::size_t>(k)] = k < 3 ? g[k] : 50000.0 * m[k - 3];
      f.t_ns[static_cast<std::size_t>(k)] = static_cast<std::int64_t>(n) * kFrameNs + k * kSlotNs;
    }
    f.present = 0x3F;
    f.seq = n;
    dir.push_samples(f, fw::Flow::kNoInput);
    pipe.push(f, [&](const fw::FrameResult& r) { dir.on_result(r, pipe.last_solution(), out); });
  }
  ASSERT_EQ(out.surveys.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(out.surveys[i].number, i + 1);
  EXPECT_EQ(dir.surveys_kept(), 4u);
  ASSERT_NE(dir.survey(0), nullptr);
  EXPECT_EQ(dir.survey(0)->number, 6u);
  EXPECT_EQ(dir.survey(3), &*dir.survey(3));
  ASSERT_NE(dir.survey(3), nullptr);
  EXPECT_EQ(dir.survey(3)->t_start_ns, out.surveys[2].t_start_ns);
  EXPECT_EQ(dir.survey(2), nullptr) << "not kept any more";
  EXPECT_EQ(dir.survey(7), nullptr) << "never taken";
}

TEST(Directional, SurveyRangeOfTheCommandWraps) {
  fw::can::SurveyRange r{5, 4};
  EXPECT_TRUE(r.has(0));
  EXPECT_TRUE(r.has(5));
  EXPECT_TRUE(r.has(2));
  EXPECT_FALSE(r.has(1));
  EXPECT_FALSE(r.has(6));
  fw::can::SurveyRange w{2, 4};  // 65534, 65535, 1, 2 kept (0 is never a number)
  EXPECT_TRUE(w.has(65535));
  EXPECT_TRUE(w.has(65534));
  EXPECT_FALSE(w.has(65533));
  EXPECT_FALSE(fw::can::SurveyRange{}.has(0)) << "no survey yet: 0 (the latest) is refused too";
}

TEST(Directional, ConfigurationOutOfRangeIsRefused) {
  const fw::DirectionalConfig ok;
  EXPECT_EQ(fw::validate(ok, 60), nullptr);
  auto bad = [](auto edit) {
    fw::DirectionalConfig c;
    edit(c);
    return fw::validate(c, 60) != nullptr;
  };
  EXPECT_TRUE(bad([](auto& c) { c.settle_s = -1; }));
  EXPECT_TRUE(bad([](auto& c) { c.settle_s = NAN; }));
  EXPECT_TRUE(bad([](auto& c) { c.average_s = 0; }));
  EXPECT_TRUE(bad([](auto& c) { c.average_s = 30; }));
  EXPECT_TRUE(bad([](auto& c) { c.dynamics_period_s = 0.01; }));
  EXPECT_TRUE(bad([](auto& c) { c.ss_window_s = 2.5; }));   // not a whole number of 1 s periods
  EXPECT_TRUE(bad([](auto& c) { c.ss_window_s = 0.5; }));   // shorter than a period
  EXPECT_TRUE(bad([](auto& c) { c.ss_window_s = 61; }));    // more periods than kept
  EXPECT_TRUE(bad([](auto& c) { c.vib_smooth_frames = 24; }));
  fw::DirectionalConfig m0;
  m0.ss_window_s = 20;
  EXPECT_NE(fw::validate(m0, 10), nullptr) << "a board keeping 10 periods refuses a 20-period window";
}
