// Phase smoother (`smooth`; `auto` at slow slots): the toolface φ(t) estimated conversion by
// conversion with a motion model (an iterated extended Kalman filter), smoothed over a fixed lag
// (Rauch–Tung–Striebel), then each frame's pairs de-rotated to its gx instant as the conversion
// tracker does.
//
// Why. The tracker (conversion_track.hpp) fits a polynomial over six frames. With slow converters
// (5–10 ms slots, frames of 30–80 ms) six frames span more than a period of the torsion and no
// polynomial of a useful degree follows it. A motion model pools the conversions of neighbouring
// frames without a window shape: its state carries the phase and its derivatives, and each
// conversion updates it at its own instant.
//
// The model (DOMAIN.md §3, dynamic.hpp's header). Z = −x + i·y of a triad turns with φ(t):
//     gx = −a cos φ,  gy = a sin φ,      a = sin θ (g)
//     mx = −(Sr cos φ − Si sin φ),  my = Sr sin φ + Si cos φ   (m in units of the reference B)
// State: φ and its first NK−1 derivatives (white noise of spectral density q on the NK-th), and
// the amplitudes a, Sr, Si (slow random walks). Time runs in units of kTau (10 ms) so that the
// states' variances are of a similar size. Each transverse conversion is one scalar update,
// iterated (kIterations) because a sinusoid's linearisation error grows with the innovation; gz
// and mz do not depend on φ. NK = 6 (φ to its fifth derivative, white noise on the sixth): a
// torsion is smooth, and the higher order pools conversions over more frames than NK = 4 (white
// snap) does at the same tracking error (mwd-bench dynamic, slots of 10 ms, sine 45° at 2 Hz:
// toolface 1.7× the simultaneous ADC's RMS with NK = 6, 4.0× with NK = 4, inclination 1.0× and
// 1.17×); at 5 Hz and 5 ms both orders are near 2× (the torsion turns the tool by up to 35°
// between two conversions); NK = 5 is between the two.
//
// Which q. The motion decides it: a steady rotation or a slow torsion wants q near 0 (the rate is
// then pooled over many frames), torsion at 5 Hz wants q ~1e-6. A bank of NB filters with q a
// decade apart (1e-13 … 1e-6) runs on the same conversions; each frame is smoothed by the filter
// whose recent innovations are the most likely (an exponential mean of −log S − ν²/S over
// kScoreConv conversions): a multiple-model estimator with a hard choice. A filter whose q is
// too large for the slot loses its track (it is then never the most likely); the bank's choice
// is within 1.5× of the best single q except at sine 45° 2 Hz, 10 ms (1.7× against 1.2×).
//
// The smoother. After frame n + kAhead has been filtered, the RTS pass of the chosen filter runs
// back from its newest conversion to frame n's and gives φ at each of frame n's conversions;
// δc = φ(t_c) − φ(t_gx) and both pairs are de-rotated exactly (derotate_pair). Latency: kAhead
// frames, as the tracker. A track starts on its second frame (the rate between the first two
// frames' raw phases); its first frame is smoothed from the track's edge and carries WARMUP.
//
// Unusable frames pass through uncorrected and restart the smoother; a non-finite state or a
// degenerate pair gives the frame uncorrected with kFlagCorrection.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "mwd/algo/dynamic.hpp"
#include "mwd/algo/scalar.hpp"

namespace mwd::algo {

struct SmootherConfig {
  double sigma_g = 1e-4;            ///< accelerometer noise per conversion (g)
  double sigma_m = 30.0 / 50000.0;  ///< magnetometer noise per conversion (× reference B)
  /// The bank's spectral densities of the driving noise (rad²/τ^(2NK−1)), one per filter.
  std::array<double, 8> q_kin = {1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6};
  double q_amp = 1e-10;  ///< amplitudes' random walk (per τ)
  /// The frame's toolface is the smoothed φ(t*) (both pairs turned together to it), not the
  /// gravity pair's own phase: it pools the neighbouring conversions (mwd-bench dynamic).
  bool pooled_toolface = true;
};

template <class T, int NK = 6, int NB = 8>
class PhaseSmoother {
 public:
  static constexpr int kAhead = 2;      ///< frames after the target: the latency, frames
  static constexpr int kN = NK + 3;     ///< state size
  static constexpr double kTau = 0.01;  ///< the model's time unit (s)
  using Vec = Eigen::Matrix<T, kN, 1>;
  using Mat = Eigen::Matrix<T, kN, kN>;

  explicit PhaseSmoother(const SmootherConfig& c = {}) : cfg_(c) {
    static_assert(NB <= static_cast<int>(std::tuple_size<decltype(c.q_kin)>::value), "one q per filter");
  }

  void push(const TimedFrame<T>& f) {
    if (!f.usable) {
      flush();
      queue(uncorrected(f));
      return;
    }
    const int slot = (first_ + nframes_) % kFrames;
    frames_[slot] = f;
    ++nframes_;
    if (!started_) {
      if (nframes_ < 2) return;  // the rate comes from the first two frames
      start(frames_[first_], f);
      filter_frame(first_);
    }
    filter_frame(slot);
    if (!ok_) {
      flush();
      return;
    }
    if (nframes_ > kAhead) emit_oldest();
  }

  void finish() { flush(); }

  bool pop(CorrectedFrame<T>& out) { return out_.pop(out); }

  /// The filter that smoothed the last frame emitted (0 = the smallest q; for tests).
  int chosen() const { return chosen_; }

 private:
  static constexpr int kFrames = kAhead + 1;
  static constexpr int kPerFrame = 4;  // gx gy mx my
  static constexpr int kConv = kFrames * kPerFrame;
  static constexpr unsigned kQueue = 2 * kFrames + 2;
  static constexpr int kIterations = 3;
  static constexpr double kScoreConv = 24;  ///< the score's memory (conversions)

  struct Conv {
    Vec xp, xf;  ///< state before and after this conversion's update
    Mat pp, pf;
  };
  struct Filter {
    Vec x = Vec::Zero();
    Mat p = Mat::Zero();
    T q = T(0);
    double score = 0;  ///< exponential mean of the innovations' log-likelihood
    Conv conv[kConv]{};
    Vec xs[kConv]{};
  };

  /// The raw phase of a frame: the gravity pair's where it is strong, else the magnetometer's
  /// (its offset arg S is constant, so its differences are the toolface's).
  static T raw_phase(const TimedFrame<T>& f) {
    if (hypot_exceeds_(f.g.x(), f.g.y(), k<T>(0.05))) return atan2_(f.g.y(), -f.g.x());
    return atan2_(f.m.y(), -f.m.x());
  }

  static T tau(std::int64_t t1, std::int64_t t0) { return seconds<T>(t1, t0) * k<T>(1.0 / kTau); }

  /// Every filter starts at frame a's first conversion with the rate between frames a and b, each
  /// pair de-rotated to the gx instant with that rate.
  void start(const TimedFrame<T>& f, const TimedFrame<T>& next) {
    T dphi = raw_phase(next) - raw_phase(f);
    while (dphi > kPi<T>) dphi -= k<T>(2 * 3.14159265358979323846);
    while (dphi < -kPi<T>) dphi += k<T>(2 * 3.14159265358979323846);
    const T w = dphi * recip_(tau(next.t_ref_ns, f.t_ref_ns));
    const auto d = [&](std::size_t c) { return w * tau(f.t_ns[c], f.t_ns[0]); };
    T gx = T(0), gy = T(0), mx = T(0), my = T(0);
    if (!derotate_pair<T>(f.g.x(), f.g.y(), d(0), d(1), gx, gy)) {
      gx = f.g.x();
      gy = f.g.y();
    }
    if (!derotate_pair<T>(f.m.x(), f.m.y(), d(3), d(4), mx, my)) {
      mx = f.m.x();
      my = f.m.y();
    }
    const T phi = atan2_(gy, -gx);
    T s = T(0), c = T(0);
    sincos_(phi, s, c);
    for (int b = 0; b < NB; ++b) {
      Filter& fl = bank_[b];
      fl.x.setZero();
      fl.x(0) = phi;
      fl.x(1) = w;
      fl.x(NK) = hypot_(gx, gy);
      fl.x(NK + 1) = -mx * c + my * s;
      fl.x(NK + 2) = my * c + mx * s;
      fl.p.setZero();
      fl.p(0, 0) = k<T>(0.04);
      // The derivatives' prior: each order a factor 64 (a frame of 8 τ, squared) below the last,
      // so that each contributes alike over a frame. Flat priors on the high orders let the first
      // updates slip a cycle (NK = 6 lost the track even at rest).
      double pv = 0.01;
      for (int i = 1; i < NK; ++i) {
        fl.p(i, i) = k<T>(pv);
        pv *= 1.0 / 64.0;
      }
      for (int i = NK; i < kN; ++i) fl.p(i, i) = k<T>(0.0025);
      fl.q = static_cast<T>(cfg_.q_kin[static_cast<std::size_t>(b)]);
      fl.score = 0;
    }
    t_ns_ = f.t_ns[0];
    started_ = true;
    ok_ = true;
    warm_ = false;
    nconv_ = 0;
    first_conv_ = 0;
  }

  void filter_frame(int slot) {
    const TimedFrame<T>& f = frames_[slot];
    std::array<std::size_t, kPerFrame> ch = {0, 1, 3, 4};
    for (std::size_t i = 1; i < ch.size(); ++i)  // in time order (the variants interleave the triads)
      for (std::size_t j = i; j > 0 && f.t_ns[ch[j]] < f.t_ns[ch[j - 1]]; --j) std::swap(ch[j], ch[j - 1]);
    for (std::size_t c : ch) {
      const T z = c == 0 ? f.g.x() : c == 1 ? f.g.y() : c == 3 ? f.m.x() : f.m.y();
      const int idx = (first_conv_ + nconv_) % kConv;
      const T dt = nconv_ == 0 ? T(0) : tau(f.t_ns[c], t_ns_);
      t_ns_ = f.t_ns[c];
      conv_t_[idx] = f.t_ns[c];
      conv_dt_[idx] = dt;
      ++nconv_;
      for (Filter& fl : bank_) update(fl, idx, c, z, dt);
    }
  }

  /// The channel's model value at state x and its gradient h.
  static T measure(std::size_t ch, const Vec& x, Vec& h) {
    T s = T(0), c = T(0);
    sincos_(x(0), s, c);
    const T a = x(NK), sr = x(NK + 1), si = x(NK + 2);
    h.setZero();
    switch (ch) {
      case 0: h(0) = a * s; h(NK) = -c; return -a * c;
      case 1: h(0) = a * c; h(NK) = s; return a * s;
      case 3: h(0) = sr * s + si * c; h(NK + 1) = -c; h(NK + 2) = s; return -(sr * c - si * s);
      default: h(0) = sr * c - si * s; h(NK + 1) = s; h(NK + 2) = c; return sr * s + si * c;
    }
  }

  void update(Filter& fl, int idx, std::size_t ch, T z, T dt) {
    Conv& cv = fl.conv[idx];
    if (dt != T(0)) predict(fl, dt);
    cv.xp = fl.x;
    cv.pp = fl.p;
    const T r = k<T>(ch < 3 ? cfg_.sigma_g * cfg_.sigma_g : cfg_.sigma_m * cfg_.sigma_m);
    const Vec x0 = fl.x;
    Vec xi = fl.x, ph, kg;
    T nu0 = T(0), s0 = T(1);
    for (int it = 0; it < kIterations; ++it) {
      Vec h;
      const T pred = measure(ch, xi, h);
      ph = fl.p * h;
      const T sinn = h.dot(ph) + r;
      kg = ph * recip_(sinn);
      const T nu = z - pred - h.dot(x0 - xi);
      if (it == 0) {
        nu0 = nu;
        s0 = sinn;
      }
      xi = x0 + kg * nu;
    }
    fl.x = xi;
    fl.p -= kg * ph.transpose();
    fl.p = (fl.p + fl.p.transpose()) * k<T>(0.5);
    cv.xf = fl.x;
    cv.pf = fl.p;
    // The innovation's log-likelihood, up to constants: −log S − ν²/S.
    const double sd = static_cast<double>(s0), nd = static_cast<double>(nu0);
    const double ll = sd > 0 ? -std::log(sd) - nd * nd / sd : -1e30;
    fl.score += (ll - fl.score) * (1.0 / kScoreConv);
    if (!isfinite_(fl.x(0)) || !isfinite_(fl.p(0, 0))) ok_ = false;
  }

  /// F = the Taylor matrix of the kinematic states, dt^(j−i)/(j−i)!.
  static Mat transition(T dt) {
    Mat f = Mat::Identity();
    for (int i = 0; i < NK; ++i) {
      T term = T(1);
      for (int j = i + 1; j < NK; ++j) {
        term = term * dt * k<T>(1.0 / (j - i));
        f(i, j) = term;
      }
    }
    return f;
  }

  void predict(Filter& fl, T dt) const {
    const Mat f = transition(dt);
    fl.x = f * fl.x;
    fl.p = f * fl.p * f.transpose();
    // White noise on the NK-th derivative: Q_ij = q dt^e / (e (NK−1−i)! (NK−1−j)!), e = 2NK−1−i−j.
    for (int i = 0; i < NK; ++i)
      for (int j = 0; j < NK; ++j) {
        const int e = 2 * NK - 1 - i - j;
        T v = fl.q;
        for (int n = 0; n < e; ++n) v = v * dt;
        double den = e;
        for (int n = 2; n <= NK - 1 - i; ++n) den *= n;
        for (int n = 2; n <= NK - 1 - j; ++n) den *= n;
        fl.p(i, j) += v * k<T>(1.0 / den);
      }
    for (int i = NK; i < kN; ++i) fl.p(i, i) += k<T>(cfg_.q_amp) * dt;
  }

  /// X with A·X = B for a symmetric positive definite A (LDLᵀ; a non-positive pivot is floored).
  static Mat solve_spd(const Mat& a, const Mat& b) {
    Mat l = Mat::Identity();
    Vec d, dinv;
    for (int j = 0; j < kN; ++j) {
      T dj = a(j, j);
      for (int q = 0; q < j; ++q) dj -= l(j, q) * l(j, q) * d(q);
      if (!(dj > T(0))) dj = k<T>(1e-30);
      d(j) = dj;
      dinv(j) = recip_(dj);
      for (int i = j + 1; i < kN; ++i) {
        T v = a(i, j);
        for (int q = 0; q < j; ++q) v -= l(i, q) * l(j, q) * d(q);
        l(i, j) = v * dinv(j);
      }
    }
    Mat x = b;
    for (int c = 0; c < kN; ++c) {
      for (int i = 0; i < kN; ++i)
        for (int q = 0; q < i; ++q) x(i, c) -= l(i, q) * x(q, c);
      for (int i = 0; i < kN; ++i) x(i, c) *= dinv(i);
      for (int i = kN - 1; i >= 0; --i)
        for (int q = i + 1; q < kN; ++q) x(i, c) -= l(q, i) * x(q, c);
    }
    return x;
  }

  /// The RTS pass of filter fl from the newest conversion back to the oldest stored.
  void smooth(Filter& fl) const {
    const int n = nconv_;
    const auto last = static_cast<std::size_t>((first_conv_ + n - 1) % kConv);
    fl.xs[last] = fl.conv[last].xf;
    for (int j = n - 2; j >= 0; --j) {
      const auto i = static_cast<std::size_t>((first_conv_ + j) % kConv);
      const auto i1 = static_cast<std::size_t>((first_conv_ + j + 1) % kConv);
      const Mat f = transition(conv_dt_[i1]);
      // C = Pf Fᵀ Pp⁻¹, i.e. Pp Cᵀ = F Pf.
      const Mat ct = solve_spd(fl.conv[i1].pp, f * fl.conv[i].pf);
      fl.xs[i] = fl.conv[i].xf + ct.transpose() * (fl.xs[i1] - fl.conv[i1].xp);
    }
  }

  int best_filter() const {
    int b = 0;
    for (int i = 1; i < NB; ++i)
      if (bank_[i].score > bank_[b].score) b = i;
    return b;
  }

  void emit_oldest() {
    chosen_ = best_filter();
    smooth(bank_[chosen_]);
    emit_frame(first_, bank_[chosen_]);
    drop_oldest();
  }

  void drop_oldest() {
    first_ = (first_ + 1) % kFrames;
    --nframes_;
    first_conv_ = (first_conv_ + kPerFrame) % kConv;
    nconv_ -= kPerFrame;
  }

  void emit_frame(int slot, const Filter& fl) {
    const TimedFrame<T>& f = frames_[slot];
    // The frame's conversions are the oldest kPerFrame stored: φ at each channel's instant.
    std::array<T, 6> phi{};
    for (int j = 0; j < kPerFrame; ++j) {
      const auto i = static_cast<std::size_t>((first_conv_ + j) % kConv);
      for (std::size_t c : {std::size_t{0}, std::size_t{1}, std::size_t{3}, std::size_t{4}})
        if (f.t_ns[c] == conv_t_[i]) phi[c] = fl.xs[i](0);
    }
    CorrectedFrame<T> out = uncorrected(f);
    // A track's first frame is smoothed from the track's edge: its first conversions are pinned
    // by the model's extrapolation more than by data (noise-free ~0.3° at sine 45° 5 Hz, 5 ms).
    if (!warm_) out.flags |= kFlagWarmup;
    warm_ = true;
    T gx = T(0), gy = T(0), mx = T(0), my = T(0);
    bool dok = derotate_pair<T>(f.g.x(), f.g.y(), T(0), phi[1] - phi[0], gx, gy);
    dok = derotate_pair<T>(f.m.x(), f.m.y(), phi[3] - phi[0], phi[4] - phi[0], mx, my) && dok;
    if (!dok || !isfinite_(gx) || !isfinite_(gy) || !isfinite_(mx) || !isfinite_(my)) {
      out.flags |= kFlagCorrection;
    } else {
      if (cfg_.pooled_toolface) {
        // Both pairs turned together so that the gravity pair's phase is the smoothed φ(t*)
        // (their relative angle, hence inclination and azimuth, unchanged).
        const T rot = phi[0] - atan2_(gy, -gx);
        T sr = T(0), cr = T(0);
        sincos_(rot, sr, cr);
        const T gx2 = gx * cr + gy * sr, gy2 = -gx * sr + gy * cr;
        const T mx2 = mx * cr + my * sr, my2 = -mx * sr + my * cr;
        gx = gx2;
        gy = gy2;
        mx = mx2;
        my = my2;
      }
      out.g.x() = gx;
      out.g.y() = gy;
      out.m.x() = mx;
      out.m.y() = my;
    }
    queue(out);
  }

  void flush() {
    if (nframes_ > 0 && ok_ && started_ && nconv_ > 0) {
      chosen_ = best_filter();
      smooth(bank_[chosen_]);
      while (nframes_ > 0) {
        emit_frame(first_, bank_[chosen_]);
        drop_oldest();
      }
    } else {
      while (nframes_ > 0) {  // a lone frame (no rate yet) or a failed filter
        CorrectedFrame<T> c = uncorrected(frames_[first_]);
        c.flags |= kFlagCorrection;
        queue(c);
        first_ = (first_ + 1) % kFrames;
        --nframes_;
      }
    }
    nframes_ = 0;
    nconv_ = 0;
    first_conv_ = 0;
    first_ = 0;
    started_ = false;
  }

  void queue(const CorrectedFrame<T>& c) { out_.push(c); }

  SmootherConfig cfg_;
  TimedFrame<T> frames_[kFrames]{};
  int first_ = 0, nframes_ = 0;
  Filter bank_[static_cast<std::size_t>(NB)]{};
  std::int64_t conv_t_[kConv]{};
  T conv_dt_[kConv]{};
  int first_conv_ = 0, nconv_ = 0;
  std::int64_t t_ns_ = 0;
  int chosen_ = 0;
  bool started_ = false, ok_ = true, warm_ = false;
  FrameQueue<T, kQueue> out_{};
};

}  // namespace mwd::algo
