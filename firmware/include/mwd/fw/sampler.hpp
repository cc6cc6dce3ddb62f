// The ADC sampling loop: runs a poll sequence slot by slot on a fixed schedule through the HAL,
// timestamps every conversion, and hands whole frames to a ring buffer.
//
// Schedule: slot k of frame n is converted at t0 + (n·count + k)·slot_ns, t0 = the first
// conversion. The mux is switched to the next slot's input right after a conversion, so the input
// settles during the rest of the slot. A conversion later than its deadline + the board's late
// tolerance is flagged LATE (it keeps its true timestamp); a conversion that fails is a dropped
// channel (absent from the frame); a code at either rail is SATURATED; a full ring is an overrun,
// and the next frame that gets through carries OVERRUN. A consumer that runs in the same loop (the
// MCU images) can also report that it missed a frame's deadline (note_deadline_miss()): counted
// and flagged the same way, since with a sampler on its own interrupt that is where frames get
// lost. Clock jumps: a jump forward (or a stall)
// of more than a frame makes the late conversion LATE and restarts the schedule from now (counted
// as a resync); a jump backwards (impossible on a monotonic clock, so a fault of the clock: a
// timer reset, a bad 64-bit extension) is seen before the wait, which would otherwise sleep the
// jump out: the frame is flagged TIME_ORDER, the schedule restarts from now and it is counted.
// Nothing here allocates.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/hal/adc.hpp"
#include "mwd/hal/clock.hpp"

namespace mwd::fw {

/// One frame of raw conversions. Arrays are indexed by channel (algo::index), not by slot.
struct RawFrame {
  std::array<std::int32_t, algo::kNumChannels> code{};
  std::array<std::int64_t, algo::kNumChannels> t_ns{};
  std::array<std::uint32_t, algo::kNumChannels> ch_flags{};  ///< LATE, SATURATED per channel
  std::uint8_t present = 0;
  std::uint32_t flags = 0;  ///< frame-level: OVERRUN
  std::uint32_t seq = 0;
};

struct SamplerCounters {
  std::uint64_t frames = 0;       ///< frames completed (pushed or not)
  std::uint64_t conversions = 0;  ///< successful conversions
  std::uint64_t late = 0;         ///< conversions past deadline + tolerance
  std::uint64_t dropped = 0;      ///< conversions that failed
  std::uint64_t saturated = 0;    ///< codes at a rail
  std::uint64_t overruns = 0;     ///< frames lost because the ring was full
  std::uint64_t resyncs = 0;      ///< schedule restarted after falling a whole frame behind
  std::uint64_t clock_jumps = 0;  ///< schedule restarted after the clock went backwards
};

template <std::size_t N>
class Sampler {
 public:
  Sampler(hal::Adc& adc, hal::Clock& clock, const BoardConfig& board, const PollSequence& seq, std::int64_t slot_ns,
          RingBuffer<RawFrame, N>& ring)
      : adc_(adc), clock_(clock), board_(board), seq_(seq), slot_ns_(slot_ns), ring_(ring) {}

  /// Selects the first input and fixes t0 one slot from now (the first input settles meanwhile).
  void start() {
    select_slot(0);
    deadline_ns_ = clock_.now_ns() + slot_ns_;
    started_ = true;
  }

  /// Polls one whole frame and pushes it to the ring.
  void run_frame() {
    if (!started_) start();
    RawFrame f;
    f.seq = next_seq_++;
    if (overrun_pending_) f.flags |= algo::kFlagOverrun;
    const std::int64_t frame_ns = slot_ns_ * seq_.count;
    for (std::uint8_t k = 0; k < seq_.count; ++k) {
      const auto c = static_cast<std::size_t>(algo::index(seq_.slot[k]));
      // On a monotonic clock the next deadline is never more than one slot ahead of now (it is the
      // previous deadline, at most the previous conversion's instant, plus a slot).
      const std::int64_t before = clock_.now_ns();
      if (deadline_ns_ - before > slot_ns_) {
        deadline_ns_ = before + slot_ns_;
        f.flags |= algo::kFlagTimeOrder;
        ++counters_.clock_jumps;
      }
      clock_.wait_until_ns(deadline_ns_);
      const std::int64_t t = clock_.now_ns();
      if (t > deadline_ns_ + board_.late_tolerance_ns) {
        f.ch_flags[c] |= algo::kFlagLate;
        ++counters_.late;
      }
      std::int32_t code = 0;
      const bool selected_ok = select_ok_;
      if (selected_ok && adc_.convert(code) == hal::Status::kOk) {
        f.code[c] = code;
        f.t_ns[c] = t;
        f.present = static_cast<std::uint8_t>(f.present | (1u << c));
        ++counters_.conversions;
        if (code <= 0 || code >= adc_.code_max()) {
          f.ch_flags[c] |= algo::kFlagSaturated;
          ++counters_.saturated;
        }
      } else {
        ++counters_.dropped;
      }
      select_slot(static_cast<std::uint8_t>((k + 1) % seq_.count));
      deadline_ns_ += slot_ns_;
      // Fallen a whole frame behind (a stall): restart the schedule from now rather than
      // converting a burst of late slots back to back.
      const std::int64_t now = clock_.now_ns();
      if (now > deadline_ns_ + frame_ns) {
        deadline_ns_ = now + slot_ns_;
        ++counters_.resyncs;
      }
    }
    ++counters_.frames;
    if (ring_.push(f)) {
      overrun_pending_ = false;
    } else {
      overrun_pending_ = true;
      ++counters_.overruns;
    }
  }

  /// The consumer finished a frame's work past its deadline: the next frame carries OVERRUN and
  /// the miss counts as an overrun.
  void note_deadline_miss() {
    overrun_pending_ = true;
    ++counters_.overruns;
  }

  const SamplerCounters& counters() const { return counters_; }
  const PollSequence& sequence() const { return seq_; }
  std::int64_t slot_ns() const { return slot_ns_; }

 private:
  void select_slot(std::uint8_t k) {
    const auto c = static_cast<std::size_t>(algo::index(seq_.slot[k]));
    select_ok_ = adc_.select(board_.mux_address[c]) == hal::Status::kOk;
  }

  hal::Adc& adc_;
  hal::Clock& clock_;
  const BoardConfig& board_;
  PollSequence seq_;
  std::int64_t slot_ns_;
  RingBuffer<RawFrame, N>& ring_;
  SamplerCounters counters_{};
  std::int64_t deadline_ns_ = 0;
  std::uint32_t next_seq_ = 0;
  bool started_ = false;
  bool select_ok_ = false;
  bool overrun_pending_ = false;
};

}  // namespace mwd::fw
