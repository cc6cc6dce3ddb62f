// Fixed-capacity single-producer/single-consumer ring. No heap. push() on a full ring refuses the
// item and counts the overrun; the caller decides what to flag.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace mwd::fw {

template <class Item, std::size_t N>
class RingBuffer {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  bool push(const Item& it) {
    if (head_ - tail_ == N) {
      ++overruns_;
      return false;
    }
    buf_[head_ & (N - 1)] = it;
    ++head_;
    return true;
  }
  bool pop(Item& out) {
    if (head_ == tail_) return false;
    out = buf_[tail_ & (N - 1)];
    ++tail_;
    return true;
  }
  std::size_t size() const { return static_cast<std::size_t>(head_ - tail_); }
  static constexpr std::size_t capacity() { return N; }
  std::uint64_t overruns() const { return overruns_; }

 private:
  std::array<Item, N> buf_{};
  std::uint64_t head_ = 0, tail_ = 0;
  std::uint64_t overruns_ = 0;
};

}  // namespace mwd::fw
