// The ADC sampling loop: runs a poll sequence slot by slot on a fixed schedule through the HAL,
// timestamps every conversion, and hands whole frames to a ring buffer.
//
// Schedule: slot k of frame n is converted at t0 + (n·count + k)·slot_ns, t0 = the first
// conversion. The mux is switched to the next slot's input right after a conversion, so the input
// settles during the rest of the slot. A conversion later than its deadline + the board's late
// tolerance is flagged LATE (it keeps its true timestamp); a conversion that fails is a dropped
// channel (absent from the frame); a code at either rail is SATURATED; a full ring is an overrun,
// and the next frame that gets through carries OVERRUN. run_frame() waits on the clock for each
// slot; poll() never waits and is for a sampler driven by a timer interrupt (the MCU images). A
// consumer that missed a frame's deadline counts it here as an overrun (count_deadline_miss()) and
// flags the next frame it takes itself: an interrupt-driven sampler is frames ahead of it. Clock
// jumps: a jump forward (or a stall)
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

  /// Polls one whole frame and pushes it to the ring (waits on the clock for each slot).
  void run_frame() {
    if (!started_) start();
    for (std::uint8_t k = 0; k < seq_.count; ++k) {
      begin_frame();
      check_jump(clock_.now_ns());
      clock_.wait_until_ns(deadline_ns_);
      convert_slot();
    }
  }

  /// Never waits: converts the current slot if its deadline is at most `lead_ns` away (for a
  /// sampler driven by a periodic timer interrupt: called on every tick, with lead_ns half the
  /// tick, so that a slot falls on the tick nearest its deadline). The first call only starts the
  /// schedule. True if a frame was completed (pushed to the ring, or lost to a full ring). The same
  /// schedule, flags and counters as run_frame().
  bool poll(std::int64_t lead_ns = 0) {
    if (!started_) {
      start();
      return false;
    }
    begin_frame();
    const std::int64_t now = clock_.now_ns();
    check_jump(now);
    if (now + lead_ns < deadline_ns_) return false;
    return convert_slot();
  }

  /// The consumer finished a frame's work past its deadline: counted as an overrun (the consumer
  /// flags the next frame it takes; this sampler may be frames ahead of it).
  void count_deadline_miss() { ++counters_.overruns; }

  const SamplerCounters& counters() const { return counters_; }
  /// The deadline of the next slot.
  std::int64_t deadline_ns() const { return deadline_ns_; }
  const PollSequence& sequence() const { return seq_; }
  std::int64_t slot_ns() const { return slot_ns_; }

 private:
  /// At a frame's first slot: a new frame (its seq, OVERRUN if one is pending).
  void begin_frame() {
    if (in_frame_) return;
    cur_ = RawFrame{};
    cur_.seq = next_seq_++;
    if (overrun_pending_) cur_.flags |= algo::kFlagOverrun;
    in_frame_ = true;
  }

  /// On a monotonic clock the next deadline is never more than one slot ahead of now (it is the
  /// previous deadline, at most the previous conversion's instant, plus a slot).
  void check_jump(std::int64_t now) {
    if (deadline_ns_ - now > slot_ns_) {
      deadline_ns_ = now + slot_ns_;
      cur_.flags |= algo::kFlagTimeOrder;
      ++counters_.clock_jumps;
    }
  }

  /// Converts slot slot_ of the current frame now; true if that completed the frame.
  bool convert_slot() {
    const std::uint8_t k = slot_;
    const auto c = static_cast<std::size_t>(algo::index(seq_.slot[k]));
    const std::int64_t t = clock_.now_ns();
    if (t > deadline_ns_ + board_.late_tolerance_ns) {
      cur_.ch_flags[c] |= algo::kFlagLate;
      ++counters_.late;
    }
    std::int32_t code = 0;
    const bool selected_ok = select_ok_;
    if (selected_ok && adc_.convert(code) == hal::Status::kOk) {
      cur_.code[c] = code;
      cur_.t_ns[c] = t;
      cur_.present = static_cast<std::uint8_t>(cur_.present | (1u << c));
      ++counters_.conversions;
      if (code <= 0 || code >= adc_.code_max()) {
        cur_.ch_flags[c] |= algo::kFlagSaturated;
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
    if (now > deadline_ns_ + slot_ns_ * seq_.count) {
      deadline_ns_ = now + slot_ns_;
      ++counters_.resyncs;
    }
    slot_ = static_cast<std::uint8_t>(k + 1);
    if (slot_ < seq_.count) return false;
    slot_ = 0;
    in_frame_ = false;
    ++counters_.frames;
    if (ring_.push(cur_)) {
      overrun_pending_ = false;
    } else {
      overrun_pending_ = true;
      ++counters_.overruns;
    }
    return true;
  }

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
  RawFrame cur_{};         ///< the frame being converted
  std::uint8_t slot_ = 0;  ///< its next slot
  bool in_frame_ = false;  ///< cur_ begun (its seq taken)
};

}  // namespace mwd::fw
