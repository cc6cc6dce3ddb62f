// The phase smoother (algo/phase_smoother.hpp) on exact model frames: slow slots, torsion and
// rotation, noise, restarts.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <random>
#include <vector>

#include "mwd/algo/phase_smoother.hpp"

namespace {

using mwd::algo::CorrectedFrame;
using mwd::algo::PhaseSmoother;
using mwd::algo::TimedFrame;

constexpr double kDeg = M_PI / 180.0;

struct Model {
  double inc = 45 * kDeg, dip = 60 * kDeg, azi = 120 * kDeg;
  std::function<double(double)> phi;
  double slot_s = 0.005;
  int slots[6] = {0, 1, 2, 3, 4, 5};  // gx gy gz mx my mz (Table 1 variant 1)
  int frame_slots = 8;
  double noise_g = 0, noise_m = 0;

  std::complex<double> m0() const {
    return {std::sin(dip) * std::sin(inc) - std::cos(dip) * std::cos(azi) * std::cos(inc), -std::cos(dip) * std::sin(azi)};
  }
  /// Frame k as the multiplexed ADC sees it (simultaneous: every channel at the gx instant).
  TimedFrame<double> frame(int k, std::mt19937& rng, bool simultaneous = false) const {
    std::normal_distribution<double> nd(0, 1);
    TimedFrame<double> f;
    const double t0 = k * frame_slots * slot_s;
    for (std::size_t c = 0; c < 6; ++c)
      f.t_ns[c] = std::llround((t0 + (simultaneous ? 0 : slots[c]) * slot_s) * 1e9);
    f.t_ref_ns = f.t_ns[0];
    const auto zg = [&](std::size_t c) { return std::sin(inc) * std::exp(std::complex<double>(0, phi(static_cast<double>(f.t_ns[c]) * 1e-9))); };
    const auto zm = [&](std::size_t c) { return m0() * std::exp(std::complex<double>(0, phi(static_cast<double>(f.t_ns[c]) * 1e-9))); };
    f.g = {-zg(0).real() + noise_g * nd(rng), zg(1).imag() + noise_g * nd(rng), std::cos(inc)};
    f.m = {-zm(3).real() + noise_m * nd(rng), zm(4).imag() + noise_m * nd(rng), 0.5};
    f.seq = static_cast<std::uint32_t>(k);
    return f;
  }
};

double tf_error_deg(const CorrectedFrame<double>& c, const Model& m) {
  const double tf = std::atan2(c.g.y(), -c.g.x());
  return std::remainder(tf - m.phi(static_cast<double>(c.t_ref_ns) * 1e-9), 2 * M_PI) / kDeg;
}

struct SmoothRun {
  std::vector<CorrectedFrame<double>> out;
  double rms_tf_deg = 0;  ///< over the frames without WARMUP or CORRECTION
};

SmoothRun run(const Model& m, int frames, const std::function<void(TimedFrame<double>&)>& tweak = {}) {
  PhaseSmoother<double> sm;
  std::mt19937 rng(7);
  SmoothRun r;
  auto drain = [&] {
    CorrectedFrame<double> c;
    while (sm.pop(c)) r.out.push_back(c);
  };
  for (int k = 0; k < frames; ++k) {
    TimedFrame<double> f = m.frame(k, rng);
    if (tweak) tweak(f);
    sm.push(f);
    drain();
  }
  sm.finish();
  drain();
  double se = 0;
  int n = 0;
  for (const auto& c : r.out) {
    if (c.flags & (mwd::algo::kFlagWarmup | mwd::algo::kFlagCorrection)) continue;
    const double e = tf_error_deg(c, m);
    se += e * e;
    ++n;
  }
  r.rms_tf_deg = n ? std::sqrt(se / n) : 1e9;
  return r;
}

Model sine_45_5hz() {
  Model m;
  m.phi = [](double t) { return 17 * kDeg + 45 * kDeg * std::sin(2 * M_PI * 5 * t); };
  return m;
}

TEST(PhaseSmoother, NoiseFreeTorsionAtSlowSlotsIsCorrected) {
  const Model m = sine_45_5hz();
  const SmoothRun r = run(m, 150);
  ASSERT_EQ(r.out.size(), 150u);
  // Uncorrected, the gy conversion 5 ms after gx sees the tool up to 7° further on.
  std::mt19937 rng(7);
  double se = 0;
  for (int k = 0; k < 150; ++k) {
    CorrectedFrame<double> c = mwd::algo::uncorrected(m.frame(k, rng));
    se += std::pow(tf_error_deg(c, m), 2);
  }
  const double none_rms = std::sqrt(se / 150);
  EXPECT_GT(none_rms, 1.0);
  EXPECT_LT(r.rms_tf_deg, 0.01 * none_rms);  // a 99 % cut
  EXPECT_LT(r.rms_tf_deg, 0.005);
}

TEST(PhaseSmoother, OnlyTheTracksFirstFrameCarriesWarmup) {
  const SmoothRun r = run(sine_45_5hz(), 40);
  ASSERT_EQ(r.out.size(), 40u);
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    EXPECT_EQ(r.out[i].seq, i);
    EXPECT_EQ((r.out[i].flags & mwd::algo::kFlagWarmup) != 0, i == 0) << i;
    EXPECT_FALSE(r.out[i].flags & mwd::algo::kFlagCorrection) << i;
  }
}

TEST(PhaseSmoother, RotationWithNoiseReachesTheSimultaneousSamplingLimit) {
  Model m;
  m.phi = [](double t) { return 17 * kDeg + 2 * M_PI * 3 * t; };  // 3 rev/s: 27° between gx and gy
  m.noise_g = 1e-4;
  m.noise_m = 30.0 / 50000.0;
  const SmoothRun r = run(m, 300);
  // The same noise on a simultaneous-sampling ADC, frame by frame.
  std::mt19937 rng(7);
  double se = 0;
  for (int k = 0; k < 300; ++k) se += std::pow(tf_error_deg(mwd::algo::uncorrected(m.frame(k, rng, true)), m), 2);
  const double limit = std::sqrt(se / 300);
  EXPECT_GT(limit, 0.004);
  EXPECT_LT(r.rms_tf_deg, 1.1 * limit);
}

TEST(PhaseSmoother, UnusableFramePassesThroughAndTheTrackRestarts) {
  const Model m = sine_45_5hz();
  const SmoothRun r = run(m, 60, [](TimedFrame<double>& f) {
    if (f.seq == 30) f.usable = false;
  });
  ASSERT_EQ(r.out.size(), 60u);
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    EXPECT_EQ(r.out[i].seq, i);
    EXPECT_TRUE(std::isfinite(r.out[i].g.x()) && std::isfinite(r.out[i].m.y()));
  }
  // Frame 30 as measured; 31 starts the next track.
  std::mt19937 rng(7);
  TimedFrame<double> f30;
  for (int k = 0; k <= 30; ++k) f30 = m.frame(k, rng);
  EXPECT_EQ(r.out[30].g.y(), f30.g.y());
  EXPECT_TRUE(r.out[31].flags & mwd::algo::kFlagWarmup);
  EXPECT_FALSE(r.out[32].flags & mwd::algo::kFlagWarmup);
  double se = 0;
  int n = 0;
  for (const auto& c : r.out)
    if (c.seq != 30 && !(c.flags & mwd::algo::kFlagWarmup)) {
      se += std::pow(tf_error_deg(c, m), 2);
      ++n;
    }
  EXPECT_LT(std::sqrt(se / n), 0.03);  // both tracks corrected (the edges at the break are the worst)
}

TEST(PhaseSmoother, ALoneFrameIsFlaggedNotGuessed) {
  PhaseSmoother<double> sm;
  std::mt19937 rng(7);
  const Model m = sine_45_5hz();
  sm.push(m.frame(0, rng));
  sm.finish();
  CorrectedFrame<double> c;
  ASSERT_TRUE(sm.pop(c));
  EXPECT_TRUE(c.flags & mwd::algo::kFlagCorrection);
  EXPECT_FALSE(sm.pop(c));
}

}  // namespace
