// A multiplexed ADC: one converter behind an analogue multiplexer.
//
// Contract: select() switches the mux; the input then needs the board's settling time before a
// conversion is valid (the sampler schedules that). convert() samples the selected input at the
// instant of the call (sample-and-hold), converts it and returns the code; it may take the
// board's conversion time. Codes are unipolar, 0 .. code_max(); 0 and code_max() are the rails.
#pragma once

#include <cstdint>

#include "mwd/hal/status.hpp"

namespace mwd::hal {

class Adc {
 public:
  virtual ~Adc() = default;

 protected:
  // An interface: copied or moved only as part of a derived object (no slicing through the base).
  Adc() = default;
  Adc(const Adc&) = default;
  Adc& operator=(const Adc&) = default;
  Adc(Adc&&) = default;
  Adc& operator=(Adc&&) = default;

 public:
  virtual Status select(std::uint8_t mux_address) = 0;
  virtual Status convert(std::int32_t& code) = 0;
  virtual std::int32_t code_max() const = 0;
};

}  // namespace mwd::hal
