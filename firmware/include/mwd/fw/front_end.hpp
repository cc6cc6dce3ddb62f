// Codes → calibrated physical samples: the board's transfer functions, the calibration
// (ratiometric, temperature polynomials, misalignment), and the per-channel fault checks that need
// the codes or the history (stuck codes, spikes). What leaves here is what a sample log holds.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/calibration.hpp"
#include "mwd/algo/channels.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/fw/sampler.hpp"

namespace mwd::fw {

template <class T>
struct CalibratedFrame {
  algo::FrameSamples<T> s;  ///< values in g, nT, V, °C; s.flags = OR of everything below
  std::array<std::uint32_t, algo::kNumChannels> ch_flags{};  ///< per channel, incl. frame-level ones
};

struct FrontEndConfig {
  /// |g| jumping by more than this between frames is a spike (a real tool cannot do it: |g| is
  /// 1 g whatever the pose; skew from rotation changes it by < 0.05 g at 5 ms slots and 3 rev/s).
  double spike_g = 0.1;
  /// The same for |m|, relative to the reference B-total.
  double spike_rel = 0.1;
  double b_ref_nT = 50000.0;
};

template <class T>
class FrontEnd {
 public:
  /// `calibrated` = false: `cal` is the identity fallback and every frame is flagged UNCALIBRATED.
  FrontEnd(const BoardConfig& board, const algo::Calibration<T>& cal, bool calibrated, const FrontEndConfig& cfg = {})
      : board_(board), cal_(cal), calibrated_(calibrated) {
    const double lsb_v = board.vref_v / static_cast<double>(board.code_max);
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      gain_[i] = static_cast<T>(lsb_v / board.analog[i].volts_per_unit);
      offset_[i] = static_cast<T>(-board.analog[i].offset_v / board.analog[i].volts_per_unit);
    }
    spike_g_ = static_cast<T>(cfg.spike_g);
    spike_m_nT_ = static_cast<T>(cfg.spike_rel * cfg.b_ref_nT);
  }

  void process(const RawFrame& r, CalibratedFrame<T>& out) {
    out = CalibratedFrame<T>{};
    algo::FrameSamples<T>& s = out.s;
    s.seq = r.seq;
    s.present = r.present;
    s.t_ns = r.t_ns;
    out.ch_flags = r.ch_flags;
    std::uint32_t frame_flags = r.flags;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const bool has = (r.present >> i) & 1u;
      s.value[i] = has ? static_cast<T>(r.code[i]) * gain_[i] + offset_[i] : T(0);
      // Stuck: the identical code frame after frame.
      if (board_.stuck_frames > 0 && has) {
        if (r.code[i] == last_code_[i] && have_last_[i]) {
          if (same_count_[i] < 0xFFFF) ++same_count_[i];
        } else {
          same_count_[i] = 0;
        }
        last_code_[i] = r.code[i];
        have_last_[i] = true;
        if (same_count_[i] + 1 >= board_.stuck_frames) out.ch_flags[i] |= algo::kFlagStuck;
      }
    }
    using algo::Channel;
    const bool g_ok = (r.present & 0x07) == 0x07, m_ok = (r.present & 0x38) == 0x38;
    algo::Vec3<T> g(s[Channel::gx], s[Channel::gy], s[Channel::gz]);
    algo::Vec3<T> m(s[Channel::mx], s[Channel::my], s[Channel::mz]);
    const std::uint32_t cal_flags = algo::apply_calibration<T>(cal_, g, m, s[Channel::temp], s.has(Channel::temp),
                                                                s[Channel::vsup], s.has(Channel::vsup));
    frame_flags |= cal_flags;
    if (!calibrated_) frame_flags |= algo::kFlagUncalibrated;
    for (int k = 0; k < 3; ++k) {
      s.value[static_cast<std::size_t>(k)] = g[k];
      s.value[static_cast<std::size_t>(3 + k)] = m[k];
    }
    // Spikes: the triad's norm jumping between frames, against the last frame that was not one.
    if (g_ok) check_spike(g.norm(), spike_g_, gnorm_, g_spikes_, 0, out, frame_flags);
    if (m_ok) check_spike(m.norm(), spike_m_nT_, mnorm_, m_spikes_, 3, out, frame_flags);
    std::uint32_t all = frame_flags;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      if (!((r.present >> i) & 1u)) continue;
      out.ch_flags[i] |= frame_flags;
      all |= out.ch_flags[i];
    }
    s.flags = all;
  }

 private:
  void check_spike(T norm, T limit, T& last, std::uint8_t& run, std::size_t first, CalibratedFrame<T>& out,
                   std::uint32_t& frame_flags) {
    bool spike = false;
    if (have_norm_[first / 3]) {
      const T d = norm - last;
      spike = d > limit || -d > limit;
    }
    if (spike && run < 3) {
      ++run;
      for (std::size_t k = first; k < first + 3; ++k) out.ch_flags[k] |= algo::kFlagSpike;
      (void)frame_flags;
      return;
    }
    // Accepted: it becomes the baseline (after 3 spikes running, a step is taken as real).
    run = 0;
    last = norm;
    have_norm_[first / 3] = true;
  }

  const BoardConfig& board_;
  algo::Calibration<T> cal_;
  bool calibrated_;
  std::array<T, algo::kNumChannels> gain_{}, offset_{};
  std::array<std::int32_t, algo::kNumChannels> last_code_{};
  std::array<std::uint16_t, algo::kNumChannels> same_count_{};
  std::array<bool, algo::kNumChannels> have_last_{};
  T spike_g_{}, spike_m_nT_{};
  T gnorm_{}, mnorm_{};
  std::array<bool, 2> have_norm_{};
  std::uint8_t g_spikes_ = 0, m_spikes_ = 0;
};

}  // namespace mwd::fw
