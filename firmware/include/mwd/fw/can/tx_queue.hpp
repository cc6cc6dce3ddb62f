// The CAN transmit queue: fixed capacity, never blocks the producer (the sampling loop).
//
// Priority = the message's function code (messages.hpp): lower is more urgent, as on the bus.
// pop() returns the most urgent frame, oldest first within a priority. push() on a full queue
// drops the oldest frame of the least urgent priority present, counting the drop; if the new
// frame is itself less urgent than everything queued, the new frame is the one dropped.
// O(N) scans over N ≤ a few dozen entries; no heap, no locks (single producer and consumer in the
// same context; an ISR-driven consumer needs a critical section around pop()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "mwd/fw/can/frame.hpp"

namespace mwd::fw::can {

template <std::size_t N>
class TxQueue {
  static_assert(N >= 1 && N <= 255);

 public:
  /// Queues a frame. Returns false if a frame (this one or an older, less urgent one) was dropped.
  bool push(const Frame& f, std::uint8_t prio) {
    ++pushed_;
    if (size_ < N) {
      insert(f, prio);
      return true;
    }
    std::size_t victim = N;
    for (std::size_t i = 0; i < N; ++i) {
      if (victim == N || e_[i].prio > e_[victim].prio ||
          (e_[i].prio == e_[victim].prio && older(e_[i].seq, e_[victim].seq)))
        victim = i;
    }
    ++dropped_;
    if (prio > e_[victim].prio) return false;  // the newcomer is the least urgent: drop it
    e_[victim].used = false;
    --size_;
    insert(f, prio);
    return false;
  }

  /// The most urgent queued frame (oldest first within a priority); false if empty.
  bool pop(Frame& out) {
    std::size_t best = N;
    for (std::size_t i = 0; i < N; ++i) {
      if (!e_[i].used) continue;
      if (best == N || e_[i].prio < e_[best].prio ||
          (e_[i].prio == e_[best].prio && older(e_[i].seq, e_[best].seq)))
        best = i;
    }
    if (best == N) return false;
    out = e_[best].f;
    e_[best].used = false;
    --size_;
    return true;
  }

  std::size_t size() const { return size_; }
  static constexpr std::size_t capacity() { return N; }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t pushed() const { return pushed_; }

 private:
  struct Entry {
    Frame f;
    std::uint32_t seq = 0;
    std::uint8_t prio = 0;
    bool used = false;
  };

  /// Wrap-safe "a was queued before b" (sequence numbers within 2^31 of each other).
  static bool older(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) < 0; }

  void insert(const Frame& f, std::uint8_t prio) {
    for (Entry& e : e_) {
      if (!e.used) {
        e.f = f;
        e.prio = prio;
        e.seq = next_seq_++;
        e.used = true;
        ++size_;
        return;
      }
    }
  }

  std::array<Entry, N> e_{};
  std::size_t size_ = 0;
  std::uint32_t next_seq_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t pushed_ = 0;
};

}  // namespace mwd::fw::can
