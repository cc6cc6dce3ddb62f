// A full-duplex SPI transport to one device.
//
// Contract: transfer() asserts the device's chip select, clocks len bytes out of tx (MSB first)
// while clocking len bytes into rx, and deasserts chip select before it returns: one transfer is
// one chip-select frame. tx and rx may be the same buffer. len 0 is kInvalid. kIoError when the
// bus failed; nothing is retried. No heap, no exceptions.
#pragma once

#include <cstddef>
#include <cstdint>

#include "mwd/hal/status.hpp"

namespace mwd::hal {

class SpiTransport {
 public:
  virtual ~SpiTransport() = default;
  virtual Status transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len) = 0;
};

}  // namespace mwd::hal
