// A simulated ADC that plays back a table of codes, one per conversion, in conversion order (the
// MCU images keep it in flash; the table comes from the host simulator, host_sim/). The table
// also fixes the mux address each conversion must have been selected on: a conversion on any
// other input, or past the end of the table, fails (the sampler counts it as dropped). No heap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "mwd/hal/adc.hpp"

namespace mwd::hal::sim {

class TableAdc final : public Adc {
 public:
  /// `codes[i]` is conversion i, taken on mux address `mux_order[i % order_len]`.
  TableAdc(const std::uint16_t* codes, std::size_t n, const std::uint8_t* mux_order, std::size_t order_len,
           std::int32_t code_max)
      : codes_(codes), n_(n), order_(mux_order), order_len_(order_len), code_max_(code_max) {}

  Status select(std::uint8_t mux_address) override {
    if (mux_address > 7) return Status::kInvalid;
    mux_ = mux_address;
    return Status::kOk;
  }

  Status convert(std::int32_t& code) override {
    if (next_ >= n_ || order_len_ == 0) return Status::kNoData;
    const std::size_t i = next_++;
    if (order_[i % order_len_] != mux_) return Status::kInvalid;
    code = codes_[i];
    return Status::kOk;
  }

  std::int32_t code_max() const override { return code_max_; }

  void rewind() { next_ = 0; }
  std::size_t position() const { return next_; }

 private:
  const std::uint16_t* codes_;
  std::size_t n_;
  const std::uint8_t* order_;
  std::size_t order_len_;
  std::int32_t code_max_;
  std::size_t next_ = 0;
  std::uint8_t mux_ = 0xFF;
};

}  // namespace mwd::hal::sim
