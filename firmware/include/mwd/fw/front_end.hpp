// Codes → calibrated physical samples: the board's transfer functions, the calibration
// (ratiometric, temperature polynomials, misalignment), and the per-channel fault checks that need
// the codes or the history (stuck codes, spikes). What leaves here is what a sample log holds.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "mwd/algo/calibration.hpp"
#include "mwd/algo/channels.hpp"
#include "mwd/algo/fixed.hpp"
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
  /// A spike is a calibrated component outside the physical envelope. No component of m can
  /// exceed B-total, whatever the pose or the rotation (skew between channels moves values inside
  /// the envelope, never out of it). The accelerometers measure specific force: vibration and
  /// shocks take a component anywhere within the sensor's range, which is no fault, so their
  /// envelope is the accelerometer channel's range (what the ADC can represent) itself.
  /// Margin for noise and QC tolerance.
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
      if constexpr (kQ32) {
        // The integer form of the two products (code_value): 2^−k's exponent and the largest
        // |code| whose product with gain·2^k stays below 2⁶² (every code of the converter).
        int k = 0;
        while (k < 32 && (unscale_[i].raw() >> (32 - k)) == 0) ++k;
        shift_[i] = k;
        const std::uint64_t g = T::mag(gain_scaled_[i].raw());
        const std::uint64_t lim = g == 0 ? 0x7FFFFFFFull : ((1ull << 62) - 1) / g;
        code_lim_[i] = static_cast<std::uint32_t>(lim > 0x7FFFFFFFull ? 0x7FFFFFFFull : lim);
      }
      offset_[i] = static_cast<T>(-board.analog[i].offset_v / board.analog[i].volts_per_unit);
    }
    double range_g = cfg.g_ref;
    for (std::size_t i = 0; i < 3; ++i) {
      const ChannelAnalog& a = board.analog[i];
      const double lo = (0.0 - a.offset_v) / a.volts_per_unit, hi = (board.vref_v - a.offset_v) / a.volts_per_unit;
      const double r = (lo < 0 ? -lo : lo) > (hi < 0 ? -hi : hi) ? (lo < 0 ? -lo : lo) : (hi < 0 ? -hi : hi);
      if (r > range_g) range_g = r;
    }
    spike_g_ = static_cast<T>(cfg.spike_margin * range_g);
    spike_m_nT_ = static_cast<T>(cfg.spike_margin * cfg.b_ref_nT);
  }

  /// Channel i's code in its units: (code·gain·2^k)·2^−k + offset, in T's arithmetic.
  T code_value(std::size_t i, std::int32_t code) const {
    if constexpr (kQ32) {
      // Q31.32: code·(gain·2^k) is exact in integers (a code has no fraction bits) and the product
      // with 2^−k is a shift rounded to nearest, ties away from zero: the bits of the two Q31.32
      // products (test FrontEnd.Q32CodeValueIsTheProducts) for a third of their instructions on the
      // M0. Codes beyond code_lim_ (none of the converter's) take the products.
      const std::uint32_t c = code < 0 ? 0u - static_cast<std::uint32_t>(code) : static_cast<std::uint32_t>(code);
      const std::int64_t g = gain_scaled_[i].raw();
      if (c <= code_lim_[i]) {
        const std::uint64_t ug = T::mag(g);
        // |code·g| < 2⁶², so c·hi32(g) < 2³⁰: one 32-bit product for the high word.
        std::uint64_t p = algo::fixed::detail::mul32x32(c, static_cast<std::uint32_t>(ug)) +
                          (static_cast<std::uint64_t>(c * static_cast<std::uint32_t>(ug >> 32)) << 32);
        const int k = shift_[i];
        if (k > 0) {  // p >> k rounded, by 32-bit words (k ≤ 32; a 64-bit shift by a variable count
                      // is a library call on the M0)
          p += 1u << (k - 1);
          const auto hi = static_cast<std::uint32_t>(p >> 32), lo = static_cast<std::uint32_t>(p);
          p = k >= 32 ? hi : (static_cast<std::uint64_t>(hi >> k) << 32) | ((lo >> k) | (hi << (32 - k)));
        }
        const auto v = static_cast<std::int64_t>(p);
        return T::from_raw((code < 0) != (g < 0) ? -v : v) + offset_[i];
      }
    }
    return code_value_products(i, code);
  }
  /// The same as the products in T (code_value's reference).
  T code_value_products(std::size_t i, std::int32_t code) const {
    return (static_cast<T>(code) * gain_scaled_[i]) * unscale_[i] + offset_[i];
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
      s.value[i] = has ? code_value(i, r.code[i]) : T(0);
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
  static constexpr bool kQ32 = std::is_same_v<T, algo::fixed::Q32>;
  std::array<T, algo::kNumChannels> gain_scaled_{}, unscale_{}, offset_{};
  std::array<int, algo::kNumChannels> shift_{};               ///< Q31.32: k of 2^−k
  std::array<std::uint32_t, algo::kNumChannels> code_lim_{};  ///< Q31.32: the integer form's |code| bound
  std::array<std::int32_t, algo::kNumChannels> last_code_{};
  std::array<std::uint16_t, algo::kNumChannels> same_count_{};
  std::array<bool, algo::kNumChannels> have_last_{};
  T spike_g_{}, spike_m_nT_{};
};

}  // namespace mwd::fw
