// The external analogue multiplexer's address: three DigitalOut lines A0 (LSB), A1, A2 carrying a
// 3-bit address 0..7 (Table 1 slots A0..A7 = addresses 0..7; address 5 = A2 A1 A0 = 1 0 1).
//
// Contract: set(a) writes A0, A1, A2 in that order (three separate writes: the mux passes through
// intermediate addresses for a few µs, which the board's settling time covers); kInvalid for
// a > 7 (nothing written); the first failing line's Status otherwise, the address then unknown.
// No heap.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/hal/gpio.hpp"

namespace mwd::hal::linux_hal {

class MuxLines {
 public:
  MuxLines(DigitalOut& a0, DigitalOut& a1, DigitalOut& a2) : line_{&a0, &a1, &a2} {}

  Status set(std::uint8_t address) {
    if (address > 7) return Status::kInvalid;
    valid_ = false;
    for (unsigned b = 0; b < 3; ++b) {
      const Status s = line_[b]->set(((static_cast<unsigned>(address) >> b) & 1u) != 0u);
      if (s != Status::kOk) return s;
    }
    address_ = address;
    valid_ = true;
    return Status::kOk;
  }
  /// The last address written completely, or -1.
  int address() const { return valid_ ? address_ : -1; }

 private:
  std::array<DigitalOut*, 3> line_;
  std::uint8_t address_ = 0;
  bool valid_ = false;
};

}  // namespace mwd::hal::linux_hal
