// Codes → calibrated physical samples: the board's transfer functions, the calibration
// (ratiometric, temperature polynomials, misalignment), and the per-channel fault checks that need
// the codes or the history (stuck codes, spikes). What leaves here is what a sample log holds.
#pragma once

#include <array>
#include <cmath>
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
  /// A spike is a calibrated component outside the physical envelope: no component of g can
  /// exceed G-total, none of m B-total, whatever the pose or the rotation (skew between channels
  /// moves values inside the envelope, never out of it). Margin for noise and QC tolerance.
  double spike_margin = 1.1;
  double g_ref = 1.0;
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
      const double gain = lsb_v / board.analog[i].volts_per_unit;
      // The per-code gain as gain·2^k times 2^−k, k the largest in [0, 32] with the full scale
      // code_max·gain·2^k ≤ 2²⁹. A power of two scales exactly, so float and double get the bits of
      // code·gain; fixed point holds gain·2^k to full relative precision (a 16-bit converter's
      // 3.8e-5 g/code alone would be 6e-6 relative in Q31.32), 2^−k exactly, and the full scale
      // stays inside its fast product (code·gain·2^k < 2²⁹): two products instead of a division.
      const double full = std::fabs(gain) * static_cast<double>(board.code_max);
      double scaled = gain, un = 1.0;  // gain·2^k and 2^−k (doubling and halving are exact)
      for (int kk = 0; kk < 32 && full > 0.0 && full * 2.0 <= 0x1p29 * un; ++kk) {  // full·2^(k+1) ≤ 2²⁹
        scaled *= 2.0;
        un *= 0.5;
      }
      gain_scaled_[i] = static_cast<T>(scaled);
      unscale_[i] = static_cast<T>(un);
      offset_[i] = static_cast<T>(-board.analog[i].offset_v / board.analog[i].volts_per_unit);
    }
    spike_g_ = static_cast<T>(cfg.spike_margin * cfg.g_ref);
    spike_m_nT_ = static_cast<T>(cfg.spike_margin * cfg.b_ref_nT);
  }

  void process(const RawFrame& r, CalibratedFrame<T>& out) {
    // Every field of out is written below (no reset first: it is on the MCU's per-frame path).
    algo::FrameSamples<T>& s = out.s;
    s.seq = r.seq;
    s.present = r.present;
    s.t_ns = r.t_ns;
    out.ch_flags = r.ch_flags;
    std::uint32_t frame_flags = r.flags;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const bool has = (r.present >> i) & 1u;
      const T code = static_cast<T>(r.code[i]);
      s.value[i] = has ? (code * gain_scaled_[i]) * unscale_[i] + offset_[i] : T(0);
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
    algo::Vec3<T> g(s[Channel::gx], s[Channel::gy], s[Channel::gz]);
    algo::Vec3<T> m(s[Channel::mx], s[Channel::my], s[Channel::mz]);
    const std::uint32_t cal_flags = algo::apply_calibration<T>(cal_, g, m, s[Channel::temp], s.has(Channel::temp),
                                                                s[Channel::vsup], s.has(Channel::vsup));
    frame_flags |= cal_flags;
    if (!calibrated_) frame_flags |= algo::kFlagUncalibrated;
    for (int k = 0; k < 3; ++k) {
      s.value[static_cast<std::size_t>(k)] = g[k];
      s.value[3 + static_cast<std::size_t>(k)] = m[k];
    }
    // Spikes: a component outside the envelope (per channel).
    for (std::size_t i = 0; i < 6; ++i) {
      if (!((r.present >> i) & 1u)) continue;
      const T lim = i < 3 ? spike_g_ : spike_m_nT_;
      if (s.value[i] > lim || s.value[i] < -lim) out.ch_flags[i] |= algo::kFlagSpike;
    }
    std::uint32_t all = frame_flags;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      if (!((r.present >> i) & 1u)) continue;
      out.ch_flags[i] |= frame_flags;
      all |= out.ch_flags[i];
    }
    s.flags = all;
  }

 private:
  const BoardConfig& board_;
  algo::Calibration<T> cal_;
  bool calibrated_;
  std::array<T, algo::kNumChannels> gain_scaled_{}, unscale_{}, offset_{};
  std::array<std::int32_t, algo::kNumChannels> last_code_{};
  std::array<std::uint16_t, algo::kNumChannels> same_count_{};
  std::array<bool, algo::kNumChannels> have_last_{};
  T spike_g_{}, spike_m_nT_{};
};

}  // namespace mwd::fw
