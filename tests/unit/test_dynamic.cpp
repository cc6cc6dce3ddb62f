// The dynamic corrections on exact synthetic frames: every channel from the forward model at its own
// (possibly jittered) instant, through the firmware pipeline, against the truth at the frame's
// reference instant.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/poll_sequence.hpp"

using namespace mwd;
using algo::Channel;

namespace {

constexpr double kD2R = 0.017453292519943295769, kR2D = 1.0 / kD2R;

struct Motion {
  double amp_rad, freq_hz, rate_rad_s;
  double phi(double t) const { return 0.3 + amp_rad * std::sin(2 * M_PI * freq_hz * t) + rate_rad_s * t; }
};

double angdiff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d < -180) d += 360;
  return std::fabs(d);
}

/// Frames of an ideal probe at inc 45°, azi 120°, dip 60°, B 50 000 nT; slot k of frame n at
/// n·T + k·slot + jitter.
template <class T>
std::vector<algo::FrameSamples<T>> make_frames(const fw::PollSequence& seq, double slot_s, int n_frames,
                                              const Motion& mo, double jitter_frac, unsigned seed,
                                              double inc_deg = 45.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<algo::FrameSamples<T>> out;
  for (int n = 0; n < n_frames; ++n) {
    algo::FrameSamples<T> f;
    f.seq = static_cast<std::uint32_t>(n);
    for (std::uint8_t k = 0; k < seq.count; ++k) {
      const double t = (n * seq.count + k) * slot_s + jitter_frac * slot_s * u(rng) * (k > 0 ? 1 : 0);
      algo::Vec3<double> g, m;
      algo::forward_model<double>(inc_deg * kD2R, 120 * kD2R, mo.phi(t), 60 * kD2R, g, m);
      const Channel c = seq.slot[k];
      const int i = algo::index(c);
      double v = i < 3 ? g(i) : i < 6 ? m(i - 3) * 50000.0 : (c == Channel::vsup ? 24.0 : 85.0);
      f[c] = static_cast<T>(v);
      f.t(c) = std::llround(t * 1e9);
      f.present = static_cast<std::uint8_t>(f.present | algo::bit(c));
    }
    out.push_back(f);
  }
  return out;
}

struct Err {
  double tf = 0, azi = 0, inc = 0;
  std::size_t frames = 0;
  std::uint32_t flags = 0;
};

template <class T>
Err run_pipeline(fw::Method method, const fw::PollSequence& seq, const std::vector<algo::FrameSamples<T>>& frames,
                 const Motion& mo, double inc_deg = 45.0) {
  fw::PipelineConfig pc;
  pc.method = method;
  pc.ref.btotal_nT = 50000;
  pc.ref.dip_deg = 60;
  pc.expected_mask = seq.mask();
  fw::Pipeline<T> p(pc);
  Err e;
  std::uint32_t expect_seq = 0;
  auto emit = [&](const fw::FrameResult& r) {
    EXPECT_EQ(r.seq, expect_seq++);
    EXPECT_TRUE(std::isfinite(r.tf_deg) && std::isfinite(r.azi_deg) && std::isfinite(r.inc_deg));
    e.flags |= r.flags;
    ++e.frames;
    // The first two and the last frame see a shorter fit (fewer neighbours): the edges of a record.
    if (r.seq < 2 || r.seq + 1 >= frames.size()) return;
    e.tf = std::max(e.tf, angdiff_deg(r.tf_deg, mo.phi(r.t_s()) * kR2D));
    e.azi = std::max(e.azi, angdiff_deg(r.azi_deg, 120.0));
    e.inc = std::max(e.inc, std::fabs(r.inc_deg - inc_deg));
  };
  for (const auto& f : frames) p.push(f, emit);
  p.finish(emit);
  return e;
}

}  // namespace

TEST(Resample, JitteredSlotsAllVariantsSine5Hz) {
  const Motion mo{30 * kD2R, 5.0, 0.0};
  for (int v = 0; v < 4; ++v) {
    const auto& seq = fw::kTable1[v];
    const auto frames = make_frames<double>(seq, 0.001, 400, mo, 0.3, 11u + static_cast<unsigned>(v));
    const Err none = run_pipeline(fw::Method::kNone, seq, frames, mo);
    const Err res = run_pipeline(fw::Method::kAuto, seq, frames, mo);
    EXPECT_EQ(res.frames, frames.size());
    // The uncorrected skew is degrees; the correction, using the jittered timestamps, leaves less
    // than 2 % of it in the worst frame.
    EXPECT_GT(none.tf, 1.0) << "variant " << v + 1;
    EXPECT_LT(res.tf, 0.02 * none.tf) << "variant " << v + 1;
    EXPECT_LT(res.azi, 0.02 * none.azi) << "variant " << v + 1;
    EXPECT_LT(res.inc, 0.02 * none.inc) << "variant " << v + 1;
    std::printf("variant %d, sine 30 deg 5 Hz, 1 ms slots +-30%% jitter: worst tf %.4f (none %.3f), azi %.4f (none %.3f)\n",
                v + 1, res.tf, none.tf, res.azi, none.azi);
  }
}

TEST(Resample, RotationFasterThanHalfATurnPerFrameIsFollowed) {
  // 10 rev/s with 5 ms slots: 2.5 rad of rotation per 40 ms frame (unwrapped by the predicted rate).
  const Motion mo{0.0, 0.0, 2 * M_PI * 10.0};
  const auto& seq = fw::kTable1[0];
  const auto frames = make_frames<double>(seq, 0.005, 200, mo, 0.0, 3u);
  const Err res = run_pipeline(fw::Method::kAuto, seq, frames, mo);
  EXPECT_LT(res.tf, 0.01);
  EXPECT_LT(res.azi, 0.01);
}

TEST(Resample, StaticPoseIsUnchanged) {
  const Motion mo{0.0, 0.0, 0.0};
  for (int v = 0; v < 4; ++v) {
    const auto& seq = fw::kTable1[v];
    const auto frames = make_frames<double>(seq, 0.001, 50, mo, 0.0, 5u);
    const Err res = run_pipeline(fw::Method::kAuto, seq, frames, mo);
    EXPECT_LT(res.tf, 1e-9);
    EXPECT_LT(res.azi, 1e-9);
    EXPECT_LT(res.inc, 1e-9);
    EXPECT_EQ(res.flags, 0u);
  }
}

TEST(Resample, FloatMatchesDouble) {
  const Motion mo{30 * kD2R, 2.0, 0.0};
  const auto& seq = fw::kTable1[2];
  const auto fd = make_frames<double>(seq, 0.001, 300, mo, 0.1, 9u);
  const auto ff = make_frames<float>(seq, 0.001, 300, mo, 0.1, 9u);
  const Err d = run_pipeline(fw::Method::kAuto, seq, fd, mo);
  const Err f = run_pipeline(fw::Method::kAuto, seq, ff, mo);
  EXPECT_LT(d.tf, 0.005);
  EXPECT_LT(f.tf, 0.02);
  EXPECT_LT(f.azi, 0.02);
}

TEST(Resample, UnusableFramePassesThroughAndTheTrackRestarts) {
  const Motion mo{30 * kD2R, 2.0, 0.0};
  const auto& seq = fw::kTable1[0];
  auto frames = make_frames<double>(seq, 0.001, 60, mo, 0.0, 4u);
  frames[30].present = static_cast<std::uint8_t>(frames[30].present & ~algo::bit(Channel::my));  // dropped my
  frames[31].flags |= algo::kFlagSaturated;
  fw::PipelineConfig pc;
  pc.ref.dip_deg = 60;
  pc.expected_mask = seq.mask();
  fw::Pipeline<double> p(pc);
  std::vector<fw::FrameResult> out;
  auto emit = [&](const fw::FrameResult& r) { out.push_back(r); };
  for (const auto& f : frames) p.push(f, emit);
  p.finish(emit);
  ASSERT_EQ(out.size(), frames.size());
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].seq, i);
  EXPECT_TRUE(out[30].flags & algo::kFlagMissing);
  EXPECT_TRUE(out[30].flags & algo::kFlagMInvalid);
  EXPECT_TRUE(out[31].flags & algo::kFlagSaturated);
  // Frames well after the gap are corrected again.
  for (std::size_t i = 34; i < 59; ++i) EXPECT_LT(angdiff_deg(out[i].tf_deg, mo.phi(out[i].t_s()) * kR2D), 0.01) << i;
}

TEST(Resample, LoneFrameIsFlagged) {
  const Motion mo{0.0, 0.0, 1.0};
  const auto& seq = fw::kTable1[0];
  const auto frames = make_frames<double>(seq, 0.001, 1, mo, 0.0, 1u);
  const Err e = run_pipeline(fw::Method::kAuto, seq, frames, mo);
  EXPECT_EQ(e.frames, 1u);
  EXPECT_TRUE(e.flags & algo::kFlagCorrection);
}

TEST(Resample, NearVerticalUsesTheMagneticPhase) {
  // At 1° inclination the gravity phase is weak; the track follows the magnetic one.
  const Motion mo{20 * kD2R, 2.0, 0.0};
  const auto& seq = fw::kTable1[0];
  const auto frames = make_frames<double>(seq, 0.002, 300, mo, 0.0, 2u, 1.0);
  const Err none = run_pipeline(fw::Method::kNone, seq, frames, mo, 1.0);
  const Err res = run_pipeline(fw::Method::kAuto, seq, frames, mo, 1.0);
  EXPECT_LT(res.inc, 0.001);
  EXPECT_LT(res.azi, 0.05 * none.azi + 1e-6);
}

TEST(Seed, MagnetometerMultiplesComeFromTheTiming) {
  // Variant 1 with 1 ms slots: kx = 3, ky = 4 (in units of the gx→gy rotation μ).
  algo::TimedFrame<double> f;
  for (int i = 0; i < 6; ++i) f.t_ns[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(i) * 1000000;
  const double mu = 0.01, phi = 0.6;
  algo::Vec3<double> g0, m0;
  algo::forward_model<double>(0.8, 1.0, phi, 1.0, g0, m0);
  f.g = g0;
  f.g.y() = std::sin(phi + mu) * std::sin(0.8);  // gy one slot later
  f.m = m0;
  f.m.x() = 0.3;
  f.m.y() = -0.4;
  algo::SeedConfig<double> cfg;
  const auto c = algo::correct_seed<double>(f, cfg);
  // The verified μ is close to the true one, and the magnetometer got 3μ and 4μ (to the stepping).
  const double mu_est = (c.g.y() - f.g.y()) / f.g.x();
  EXPECT_NEAR(mu_est, mu, 2e-4);
  const double kx_mu = (f.m.x() - c.m.x()) / f.m.y();
  const double ky_mu = (c.m.y() - f.m.y()) / f.m.x();
  EXPECT_NEAR(ky_mu / kx_mu, 4.0 / 3.0, 1e-9);
}

TEST(Seed, SingularToolfaceIsFlaggedNotCorrected) {
  algo::TimedFrame<double> f;
  for (int i = 0; i < 6; ++i) f.t_ns[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(i) * 1000000;
  algo::Vec3<double> g, m;
  algo::forward_model<double>(0.8, 1.0, 0.001, 1.0, g, m);  // toolface ~0: gy ~ 0
  f.g = g;
  f.m = m;
  const auto c = algo::correct_seed<double>(f, algo::SeedConfig<double>{});
  EXPECT_TRUE(c.flags & algo::kFlagCorrection);
  EXPECT_EQ(c.g, f.g);
  EXPECT_EQ(c.m, f.m);
}

TEST(Derotate, ExactForAnyRotation) {
  for (double dx : {0.0, 0.1, -0.3}) {
    for (double dy : {0.0, 0.3, 0.6}) {
      const std::complex<double> z(0.4, -0.7);  // Z* = u + iv, x* = −u, y* = v
      const double x = -(z * std::polar(1.0, dx)).real(), y = (z * std::polar(1.0, dy)).imag();
      double xr = 0, yr = 0;
      ASSERT_TRUE(algo::derotate_pair<double>(x, y, dx, dy, xr, yr));
      EXPECT_NEAR(xr, -0.4, 1e-12);
      EXPECT_NEAR(yr, -0.7, 1e-12);
    }
  }
  double xr = 0, yr = 0;
  EXPECT_FALSE(algo::derotate_pair<double>(0.1, 0.2, 0.0, 1.6, xr, yr));  // 92° apart: degenerate
}

// Q31.32 seconds from ns in integers (no double detour on the M0): within 1 LSB of the exactly
// rounded d·2³²/10⁹ (__int128 reference), exact where the integer fraction's error cannot matter,
// and the double path beyond ±2³¹ ns.
TEST(SecondsOfNs, FixedIsTheRoundedExactValue) {
  using mwd::algo::Q32;
  auto exact = [](std::int64_t d) {
    __extension__ typedef __int128 i128;
    const i128 n = static_cast<i128>(d < 0 ? -d : d) * (i128{1} << 32);
    const auto q = static_cast<std::int64_t>((n + 500000000) / 1000000000);  // ties away from zero
    return d < 0 ? -q : q;
  };
  std::mt19937_64 rng(99);
  long off_by_one = 0, n = 0;
  for (int i = 0; i < 2000000; ++i) {
    const auto d = static_cast<std::int64_t>(rng() % 4294967295ull) - 2147483647;
    const std::int64_t got = mwd::algo::seconds_of_ns<Q32>(d).raw(), want = exact(d);
    ASSERT_LE(std::llabs(got - want), 1) << d;
    off_by_one += got != want;
    ++n;
  }
  EXPECT_LT(off_by_one, n / 10);  // 1 LSB = 2.3e-10 s; ties within 0.15 LSB at most
  for (std::int64_t d : {0LL, 1LL, -1LL, 1000LL, 1000000LL, 1000000000LL, -1000000000LL, 2147483647LL, -2147483647LL}) {
    EXPECT_LE(std::llabs(mwd::algo::seconds_of_ns<Q32>(d).raw() - exact(d)), 1) << d;
  }
  EXPECT_EQ(mwd::algo::seconds_of_ns<Q32>(1000000000LL).raw(), std::int64_t{1} << 32);  // 1 s
  EXPECT_EQ(mwd::algo::seconds_of_ns<Q32>(-1000000000LL).raw(), -(std::int64_t{1} << 32));
  // Beyond ±2³¹ ns: the double path (same value, rounded once more).
  for (std::int64_t d : {2147483648LL, -2147483648LL, 10000000000LL, -123456789012LL}) {
    EXPECT_LE(std::llabs(mwd::algo::seconds_of_ns<Q32>(d).raw() - exact(d)), 2) << d;
  }
  // Saturation far out (2³¹ s): the rail, not a wrapped value.
  EXPECT_FALSE(isfinite(mwd::algo::seconds_of_ns<Q32>(std::int64_t{1} << 62)));
}

// The methods' output ring: frames come out in the order they went in, across many wraps of a
// ring whose size is not a power of two, and an overfull ring drops its oldest frame.
TEST(FrameQueue, KeepsOrderAcrossWrapsAndDropsTheOldestWhenFull) {
  algo::FrameQueue<double, 3> q;
  algo::CorrectedFrame<double> c, out;
  std::uint32_t next_in = 0, next_out = 0;
  std::mt19937_64 rng(7);
  for (int step = 0; step < 1000; ++step) {
    const int pushes = static_cast<int>(rng() % 4);  // 0..3: never more than the ring holds
    for (int k = 0; k < pushes && next_in - next_out < 3; ++k) {
      c.seq = next_in++;
      q.push(c);
    }
    const int pops = static_cast<int>(rng() % 4);
    for (int k = 0; k < pops; ++k) {
      if (next_out == next_in) {
        EXPECT_FALSE(q.pop(out));
        break;
      }
      ASSERT_TRUE(q.pop(out));
      EXPECT_EQ(out.seq, next_out);
      ++next_out;
    }
  }
  while (q.pop(out)) EXPECT_EQ(out.seq, next_out++);
  EXPECT_EQ(next_out, next_in);
  EXPECT_GT(next_in, 1000u);  // the ring wrapped many times

  // Four frames into a ring of three: 1, 2, 3 come out (0 was dropped), then nothing.
  for (std::uint32_t s = 0; s < 4; ++s) {
    c.seq = s;
    q.push(c);
  }
  for (std::uint32_t s = 1; s < 4; ++s) {
    ASSERT_TRUE(q.pop(out));
    EXPECT_EQ(out.seq, s);
  }
  EXPECT_FALSE(q.pop(out));
}
