// ConversionTracker (algo/conversion_track.hpp): exact synthetic frames, static pose, unusable
// frames, garbage inputs. Self-contained: algo headers and GoogleTest only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "mwd/algo/conversion_track.hpp"
#include "mwd/algo/dynamic.hpp"
#include "mwd/algo/static_solution.hpp"

namespace {

using mwd::algo::ConversionTracker;
using mwd::algo::CorrectedFrame;
using mwd::algo::TimedFrame;
using mwd::algo::Vec3;

constexpr double kPi = 3.14159265358979323846;
constexpr double kD2R = kPi / 180.0;
constexpr double kInc = 45 * kD2R, kAzi = 120 * kD2R, kDip = 60 * kD2R;

// Table 1 poll orders as slot indices of gx gy gz mx my mz (DOMAIN.md §3).
struct Order {
  int slot[6];  // slot of gx, gy, gz, mx, my, mz
  int count;    // slots per frame
};
constexpr Order kOrders[4] = {
    {{0, 1, 2, 3, 4, 5}, 8},  // 1: gx gy gz mx my mz vsup temp
    {{0, 1, 4, 2, 3, 5}, 8},  // 2: gx gy mx my gz mz vsup temp
    {{0, 2, 4, 1, 3, 5}, 8},  // 3: gx mx gy my gz mz vsup temp
    {{0, 2, 4, 1, 3, 5}, 6},  // 4: gx mx gy my gz mz
};

using Phi = double (*)(double);
double sine_5hz(double t) { return 17 * kD2R + 30 * kD2R * std::sin(2 * kPi * 5 * t); }
double rotate_3rps(double t) { return 17 * kD2R + 2 * kPi * 3 * t; }
double still(double /*t*/) { return 17 * kD2R; }

/// Frame n with every channel from the forward model at its own conversion instant.
TimedFrame<double> make_frame(int n, const Order& o, double slot_s, Phi phi, double inc = kInc) {
  TimedFrame<double> f;
  const std::int64_t slot_ns = static_cast<std::int64_t>(std::llround(slot_s * 1e9));
  const std::int64_t t0 = static_cast<std::int64_t>(n) * o.count * slot_ns;
  for (std::size_t c = 0; c < 6; ++c) f.t_ns[c] = t0 + o.slot[c] * slot_ns;
  f.t_ref_ns = f.t_ns[0];
  f.seq = static_cast<std::uint32_t>(n);
  for (int c = 0; c < 6; ++c) {
    Vec3<double> g, m;
    mwd::algo::forward_model<double>(inc, kAzi, phi(1e-9 * static_cast<double>(f.t_ns[static_cast<std::size_t>(c)])), kDip, g, m);
    if (c < 3) f.g[c] = g[c];
    else f.m[c - 3] = m[c - 3];
  }
  return f;
}

double wrap180(double d) {
  d = std::fmod(d, 360.0);
  if (d >= 180) d -= 360;
  if (d < -180) d += 360;
  return d;
}

struct MaxErr {
  double inc = 0, tf = 0, azi = 0;
  int frames = 0;
};

MaxErr run_track(const Order& o, double slot_s, Phi phi, int frames, bool incremental = false) {
  mwd::algo::TrackConfig<double> tcfg;
  tcfg.incremental = incremental;
  ConversionTracker<double> trk(tcfg);
  std::vector<CorrectedFrame<double>> out;
  CorrectedFrame<double> c;
  for (int n = 0; n < frames; ++n) {
    trk.push(make_frame(n, o, slot_s, phi));
    while (trk.pop(c)) out.push_back(c);
  }
  trk.finish();
  while (trk.pop(c)) out.push_back(c);
  MaxErr e;
  e.frames = static_cast<int>(out.size());
  const mwd::algo::SolverConfig<double> cfg;
  for (const auto& r : out) {
    const auto s = mwd::algo::solve_static<double>(r.g, r.m, cfg, r.flags);
    const double t = 1e-9 * static_cast<double>(r.t_ref_ns);
    e.inc = std::max(e.inc, std::fabs((s.inc_rad - kInc) / kD2R));
    e.tf = std::max(e.tf, std::fabs(wrap180((s.tf_rad - phi(t)) / kD2R)));
    e.azi = std::max(e.azi, std::fabs(wrap180((s.azi_rad - kAzi) / kD2R)));
  }
  return e;
}

// Uncorrected (method none) worst toolface error, for scale.
double none_tf(const Order& o, double slot_s, Phi phi, int frames) {
  double w = 0;
  const mwd::algo::SolverConfig<double> cfg;
  for (int n = 0; n < frames; ++n) {
    const auto f = make_frame(n, o, slot_s, phi);
    const auto s = mwd::algo::solve_static<double>(f.g, f.m, cfg);
    w = std::max(w, std::fabs(wrap180((s.tf_rad - phi(1e-9 * static_cast<double>(f.t_ref_ns))) / kD2R)));
  }
  return w;
}

TEST(ConversionTrack, ExactFramesSine5HzAllOrders) {
  for (int v = 0; v < 4; ++v) {
    const MaxErr e = run_track(kOrders[v], 0.002, sine_5hz, 200);
    SCOPED_TRACE(v + 1);
    EXPECT_EQ(e.frames, 200);
    EXPECT_GT(none_tf(kOrders[v], 0.002, sine_5hz, 200), 1.0);  // the skew is large uncorrected
    // Worst frame, including a track's first and last frames (one-sided windows).
    EXPECT_LT(e.tf, 0.04);
    EXPECT_LT(e.azi, 0.04);
    EXPECT_LT(e.inc, 0.01);
  }
}

TEST(ConversionTrack, ExactFramesSine5HzIncremental) {
  // `auto`: lean windows in the interior; a track's first and last frames in full.
  for (int v = 0; v < 4; ++v) {
    const MaxErr full = run_track(kOrders[v], 0.002, sine_5hz, 200);
    const MaxErr e = run_track(kOrders[v], 0.002, sine_5hz, 200, true);
    SCOPED_TRACE(v + 1);
    EXPECT_EQ(e.frames, 200);
    // Worst frames (a track's ends) as `track`'s (fitted lean there: azimuth up to 0.14°).
    EXPECT_LT(e.tf, 1.05 * full.tf + 1e-4);
    EXPECT_LT(e.azi, 1.05 * full.azi + 1e-4);
    EXPECT_LT(e.inc, 1.05 * full.inc + 1e-4);
  }
}

TEST(ConversionTrack, ExactFramesSine5HzInterior) {
  // Away from the ends of the track (one-sided windows) the quintic leaves far less.
  for (int v = 0; v < 4; ++v) {
    ConversionTracker<double> trk;
    CorrectedFrame<double> c;
    const mwd::algo::SolverConfig<double> cfg;
    double w = 0;
    for (int n = 0; n < 200; ++n) {
      trk.push(make_frame(n, kOrders[v], 0.002, sine_5hz));
      while (trk.pop(c)) {
        if (c.seq < 10) continue;
        const auto s = mwd::algo::solve_static<double>(c.g, c.m, cfg, c.flags);
        w = std::max(w, std::fabs(wrap180((s.tf_rad - sine_5hz(1e-9 * static_cast<double>(c.t_ref_ns))) / kD2R)));
      }
    }
    EXPECT_LT(w, 0.005) << "variant " << v + 1;
  }
}

TEST(ConversionTrack, ExactFramesRotate3rps) {
  // Constant rotation is a degree-1 phase: the fit is exact up to rounding.
  for (int v = 0; v < 4; ++v) {
    const MaxErr e = run_track(kOrders[v], 0.002, rotate_3rps, 200);
    SCOPED_TRACE(v + 1);
    EXPECT_EQ(e.frames, 200);
    EXPECT_LT(e.tf, 1e-6);
    EXPECT_LT(e.azi, 1e-6);
    EXPECT_LT(e.inc, 1e-6);
  }
}

TEST(ConversionTrack, StaticPoseUnchanged) {
  for (int v = 0; v < 4; ++v) {
    ConversionTracker<double> trk;
    CorrectedFrame<double> c;
    int n_out = 0;
    auto check = [&](const CorrectedFrame<double>& r) {
      const auto f = make_frame(static_cast<int>(r.seq), kOrders[v], 0.002, still);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(r.g[i], f.g[i], 1e-9);
        EXPECT_NEAR(r.m[i], f.m[i], 1e-9);
      }
      ++n_out;
    };
    for (int n = 0; n < 50; ++n) {
      trk.push(make_frame(n, kOrders[v], 0.002, still));
      while (trk.pop(c)) check(c);
    }
    trk.finish();
    while (trk.pop(c)) check(c);
    EXPECT_EQ(n_out, 50);
  }
}

TEST(ConversionTrack, UnusableFramePassesThroughInOrder) {
  ConversionTracker<double> trk;
  CorrectedFrame<double> c;
  std::vector<CorrectedFrame<double>> out;
  const int kFrames = 40, kBad = 17;
  TimedFrame<double> bad_in;
  for (int n = 0; n < kFrames; ++n) {
    TimedFrame<double> f = make_frame(n, kOrders[0], 0.002, sine_5hz);
    if (n == kBad) {
      f.usable = false;
      f.g = Vec3<double>(0.1, 0.2, 0.3);
      f.flags = 1u << 17;
      bad_in = f;
    }
    trk.push(f);
    while (trk.pop(c)) out.push_back(c);
  }
  trk.finish();
  while (trk.pop(c)) out.push_back(c);
  ASSERT_EQ(static_cast<int>(out.size()), kFrames);
  for (int n = 0; n < kFrames; ++n) EXPECT_EQ(out[static_cast<std::size_t>(n)].seq, static_cast<std::uint32_t>(n));
  const auto& b = out[kBad];
  EXPECT_EQ(b.g, bad_in.g);
  EXPECT_EQ(b.m, bad_in.m);
  EXPECT_EQ(b.flags, bad_in.flags);
  EXPECT_EQ(b.t_ref_ns, bad_in.t_ref_ns);
  // The frames around the gap are still corrected (the track restarts after it).
  const mwd::algo::SolverConfig<double> cfg;
  for (int n : {kBad - 1, kBad + 1, kBad + 5}) {
    const auto& r = out[static_cast<std::size_t>(n)];
    const auto s = mwd::algo::solve_static<double>(r.g, r.m, cfg, r.flags);
    EXPECT_LT(std::fabs(wrap180((s.tf_rad - sine_5hz(1e-9 * static_cast<double>(r.t_ref_ns))) / kD2R)), 0.1) << n;
  }
}

TEST(ConversionTrack, OutputCountEqualsInputForShortTracks) {
  for (int frames = 1; frames <= 8; ++frames) {
    ConversionTracker<double> trk;
    CorrectedFrame<double> c;
    int n_out = 0;
    for (int n = 0; n < frames; ++n) {
      trk.push(make_frame(n, kOrders[2], 0.002, sine_5hz));
      while (trk.pop(c)) ++n_out;
    }
    trk.finish();
    while (trk.pop(c)) ++n_out;
    EXPECT_EQ(n_out, frames);
  }
}

TEST(ConversionTrack, GarbageNeverNonFinite) {
  ConversionTracker<double> trk;
  CorrectedFrame<double> c;
  std::uint64_t s = 12345;
  auto rnd = [&] {  // xorshift, deterministic
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return static_cast<double>(s % 2000001) / 1000000.0 - 1.0;
  };
  const double specials[] = {0.0, 1e300, -1e300, 1e-300, 4.0, -4.0};
  int n_out = 0, n_in = 0;
  auto all_finite = [](const CorrectedFrame<double>& r) {
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(r.g[i]) || !std::isfinite(r.m[i])) return false;
    return true;
  };
  for (int n = 0; n < 3000; ++n) {
    TimedFrame<double> f = make_frame(n, kOrders[n % 4], 0.002, sine_5hz);
    const int kind = n % 7;
    for (int i = 0; i < 3; ++i) {
      if (kind == 0) {
        f.g[i] = rnd() * 5;
        f.m[i] = rnd() * 5;
      } else if (kind == 1) {
        f.g[i] = specials[static_cast<std::size_t>(n / 7 + i) % 6];
        f.m[i] = specials[static_cast<std::size_t>(n / 7 + 2 * i) % 6];
      } else if (kind == 2) {
        f.g[i] = 0;  // all zero
        f.m[i] = 0;
      }
    }
    if (kind == 3) {
      // Non-finite values, flagged unusable as the pipeline does.
      f.g[1] = std::numeric_limits<double>::quiet_NaN();
      f.m[0] = std::numeric_limits<double>::infinity();
      f.usable = false;
    }
    if (kind == 4) {
      // Timestamps collapsed or reversed.
      f.t_ns = {f.t_ref_ns, f.t_ref_ns, f.t_ref_ns, f.t_ref_ns, f.t_ref_ns, f.t_ref_ns};
      if (n % 2) f.t_ref_ns -= 10000000;
    }
    trk.push(f);
    ++n_in;
    while (trk.pop(c)) {
      ++n_out;
      if (c.seq % 7 != 3) {
        EXPECT_TRUE(all_finite(c)) << c.seq;
      }
    }
  }
  trk.finish();
  while (trk.pop(c)) ++n_out;
  EXPECT_EQ(n_out, n_in);
}

TEST(ConversionTrack, FloatCloseToDouble) {
  ConversionTracker<double> td;
  ConversionTracker<float> tf;
  CorrectedFrame<double> cd;
  CorrectedFrame<float> cf;
  const mwd::algo::SolverConfig<double> cfgd;
  const mwd::algo::SolverConfig<float> cfgf;
  double w = 0;
  std::vector<CorrectedFrame<double>> outd;
  for (int n = 0; n < 300; ++n) {
    const TimedFrame<double> f = make_frame(n, kOrders[0], 0.002, sine_5hz);
    TimedFrame<float> ff;
    ff.g = f.g.cast<float>();
    ff.m = f.m.cast<float>();
    ff.t_ns = f.t_ns;
    ff.t_ref_ns = f.t_ref_ns;
    ff.seq = f.seq;
    td.push(f);
    tf.push(ff);
    while (td.pop(cd)) outd.push_back(cd);
    while (tf.pop(cf)) {
      ASSERT_LT(cf.seq, outd.size());
      const auto sd = mwd::algo::solve_static<double>(outd[cf.seq].g, outd[cf.seq].m, cfgd);
      const auto sf = mwd::algo::solve_static<float>(cf.g, cf.m, cfgf);
      w = std::max(w, std::fabs(wrap180((static_cast<double>(sf.tf_rad) - sd.tf_rad) / kD2R)));
    }
  }
  EXPECT_LT(w, 0.002);
}

// Incremental mode (`auto`) against the full Gauss–Newton (`track`), with ISCWSA-size noise: the
// gravity toolface's error at each frame (RMS over the track, and the worst of its first and last
// four frames). A full window of kept measurements is fitted lean (at 45° the magnetometer's
// (σg/σm)²·|S|² is ≈ 4 % of the gravity's |a|²: the primary pair's well-conditioned conversions
// only); a track's first windows (linearised anew after its cold start) and its last ones (short)
// take every conversion.
struct NoisyErr {
  double rms = 0, ends = 0;
  std::vector<double> tf;  ///< the gravity toolface of every frame, deg
};
NoisyErr noisy_tf_err(double inc, bool incremental, const Order& o) {
  mwd::algo::TrackConfig<double> tcfg;
  tcfg.incremental = incremental;
  ConversionTracker<double> trk(tcfg);
  std::mt19937 rng(7);
  std::normal_distribution<double> ng(0.0, 1e-4), nm(0.0, 30.0 / 50000.0);
  constexpr int kFrames = 200;
  const mwd::algo::SolverConfig<double> cfg;
  CorrectedFrame<double> c;
  NoisyErr e;
  int n_sum = 0;
  auto take = [&](const CorrectedFrame<double>& r) {
    const auto s = mwd::algo::solve_static<double>(r.g, r.m, cfg, r.flags);
    const double d = wrap180((s.gtf_rad - sine_5hz(1e-9 * static_cast<double>(r.t_ref_ns))) / kD2R);
    e.rms += d * d;
    e.tf.push_back(s.gtf_rad / kD2R);
    ++n_sum;
    if (r.seq < 4 || r.seq >= kFrames - 4) e.ends = std::max(e.ends, std::fabs(d));
  };
  for (int n = 0; n < kFrames; ++n) {
    TimedFrame<double> f = make_frame(n, o, 0.001, sine_5hz, inc);
    for (int ch = 0; ch < 3; ++ch) f.g[ch] += ng(rng);
    for (int ch = 0; ch < 3; ++ch) f.m[ch] += nm(rng);
    trk.push(f);
    while (trk.pop(c)) take(c);
  }
  trk.finish();
  while (trk.pop(c)) take(c);
  e.rms = std::sqrt(e.rms / n_sum);
  return e;
}

TEST(ConversionTrack, IncrementalAsGoodAsFullWithNoise) {
  for (int v = 0; v < 4; ++v) {
    for (const double inc_deg : {45.0, 6.0}) {
      const NoisyErr full = noisy_tf_err(inc_deg * kD2R, false, kOrders[v]);
      const NoisyErr incr = noisy_tf_err(inc_deg * kD2R, true, kOrders[v]);
      SCOPED_TRACE(testing::Message() << "variant " << v + 1 << ", inclination " << inc_deg);
      ASSERT_EQ(full.tf.size(), incr.tf.size());
      EXPECT_GT(full.rms, 0.0);
      EXPECT_LT(incr.rms, 1.03 * full.rms);
      // A track's ends (short windows, taken in full; noise-free in ExactFramesSine5HzIncremental).
      EXPECT_LT(incr.ends, 1.2 * full.ends + 0.002);
      // Frame by frame, at 6° (the magnetometer carries ≈ 40 % of the information: the window
      // stays full): within linearisation differences of `track`; lean, 0.015–0.035° apart.
      if (inc_deg < 10) {
        double diff = 0;
        for (std::size_t i = 10; i + 10 < full.tf.size(); ++i) diff = std::max(diff, std::fabs(wrap180(full.tf[i] - incr.tf[i])));
        EXPECT_LT(diff, 0.008);
      }
    }
  }
}

}  // namespace
