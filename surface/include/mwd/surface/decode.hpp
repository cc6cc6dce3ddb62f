// The surface decoder's frame checks: which message a frame is, and what is wrong with it.
//
// Status of a frame (the first that applies):
//   unknown id   not one of the probe protocol's ids (messages.hpp)
//   length       not a classic data frame of the message's DLC (remote, CAN FD, wrong DLC)
//   crc          E2E CRC-8 wrong
//   stale        timestamp earlier than the newest frame already seen of the same message and
//                node (a frame from the past: merged or replayed log)
//   time jump    a lone timestamp far ahead of the bus (TimeJudge): its stream's time is not
//                moved to it (so the frames after it are not stale); its counter is taken
//   repeat       same rolling counter as the previous frame of that message and node
//   counter gap  counter neither +1 nor a repeat: frames lost (or reordered) in between
//   ok
// The first frame of a message and node is ok if it passes the length and CRC checks. Only ok and
// counter-gap frames move the per-stream state (newest timestamp, last counter) on; a time-jump
// frame moves only the counter. State is a fixed array of kNumMsgs × 16 nodes: memory does not
// grow with the input.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/fw/can/messages.hpp"
#include "mwd/surface/candump.hpp"

namespace mwd::surface {

enum class Status : std::uint8_t { kOk, kCrc, kCounterGap, kRepeat, kLength, kUnknownId, kStale, kTimeJump };
inline constexpr std::size_t kNumStatus = 8;
inline constexpr const char* kStatusNames[kNumStatus] = {"ok",     "crc",        "counter gap", "repeat",
                                                         "length", "unknown id", "stale",       "time jump"};
inline const char* to_string(Status s) {
  return kStatusNames[static_cast<std::size_t>(s)];
}

struct Decoded {
  const fw::can::MessageDef* msg = nullptr;  ///< nullptr: unknown id
  std::uint8_t node = 0;
  Status status = Status::kUnknownId;
  std::uint8_t lost = 0;     ///< for a counter gap: frames missing by the counter
  bool has_signals = false;  ///< the signals can be decoded (known id, full length)
};

struct DecodeStats {
  std::uint64_t lines = 0, frames = 0, malformed = 0, lost = 0, error_frames = 0;
  std::array<std::uint64_t, kNumStatus> by_status{};
};

class Decoder {
 public:
  /// `time_jump`: TimeJudge found r's timestamp a lone jump ahead of the bus.
  Decoded decode(const CandumpRecord& r, bool time_jump = false);
  const DecodeStats& stats() const { return stats_; }
  DecodeStats& stats() { return stats_; }

 private:
  struct Stream {
    std::int64_t last_t_us = 0;
    std::uint8_t last_counter = 0;
    bool seen = false;
  };
  std::array<Stream, fw::can::kNumMsgs * 16> streams_{};
  DecodeStats stats_{};
};

/// The bus clock, robust to a lone timestamp outlier. A frame more than kJumpUs ahead of the
/// newest time seen so far is held back until the next frame tells what it is: if that one falls
/// back to before the held frame by more than kJumpUs, the held frame was a lone outlier (flagged
/// a time jump, the clock stays); otherwise the bus really moved on (a gap in the log, a restart)
/// and the held frame is an ordinary one. Frames come out in their input order, at most one frame
/// late, and only after a jump. Frames behind the clock are judged per stream (stale) by the
/// Decoder. `emit(record, time_jump)` is called for each frame.
class TimeJudge {
 public:
  static constexpr std::int64_t kJumpUs = 1000000;

  template <class Emit>
  void feed(const CandumpRecord& r, Emit&& emit) {
    if (held_) {
      held_ = false;
      const bool outlier = r.t_us < held_rec_.t_us - kJumpUs;
      if (!outlier) now_ = held_rec_.t_us;
      emit(held_rec_, outlier);
    }
    if (started_ && r.t_us > now_ + kJumpUs) {
      held_rec_ = r;
      held_ = true;
      return;
    }
    if (!started_ || r.t_us > now_) now_ = r.t_us;
    started_ = true;
    emit(r, false);
  }

  /// End of input (or a pause of a live bus): a held frame has nothing against it: ordinary.
  template <class Emit>
  void finish(Emit&& emit) {
    if (!held_) return;
    held_ = false;
    now_ = held_rec_.t_us;
    emit(held_rec_, false);
  }

  bool holding() const { return held_; }

 private:
  CandumpRecord held_rec_{};
  std::int64_t now_ = 0;
  bool started_ = false, held_ = false;
};

}  // namespace mwd::surface
