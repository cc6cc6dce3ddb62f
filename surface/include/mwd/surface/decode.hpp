// The surface decoder's frame checks: which message a frame is, and what is wrong with it.
//
// Status of a frame (the first that applies):
//   unknown id   not one of the probe protocol's ids (messages.hpp)
//   length       not a classic data frame of the message's DLC (remote, CAN FD, wrong DLC)
//   crc          E2E CRC-8 wrong
//   stale        timestamp earlier than the newest frame already seen of the same message and
//                node (a frame from the past: merged or replayed log)
//   repeat       same rolling counter as the previous frame of that message and node
//   counter gap  counter neither +1 nor a repeat: frames lost (or reordered) in between
//   ok
// The first frame of a message and node is ok if it passes the length and CRC checks. Only ok and
// counter-gap frames move the per-stream state (newest timestamp, last counter) on. State is a
// fixed array of kNumMsgs × 16 nodes: memory does not grow with the input.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/fw/can/messages.hpp"
#include "mwd/surface/candump.hpp"

namespace mwd::surface {

enum class Status : std::uint8_t { kOk, kCrc, kCounterGap, kRepeat, kLength, kUnknownId, kStale };
inline constexpr std::size_t kNumStatus = 7;
inline constexpr const char* kStatusNames[kNumStatus] = {"ok",     "crc",        "counter gap", "repeat",
                                                         "length", "unknown id", "stale"};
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
  std::uint64_t lines = 0, frames = 0, malformed = 0, lost = 0;
  std::array<std::uint64_t, kNumStatus> by_status{};
};

class Decoder {
 public:
  Decoded decode(const CandumpRecord& r);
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

}  // namespace mwd::surface
