// ADC sources of mwd-probe-linux besides the AD7689 (hal/linux/ad7689.hpp), and the wrappers that
// put the board's GPIO lines around any hal::Adc. No heap in select()/convert().
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>

#include "mwd/hal/adc.hpp"
#include "mwd/hal/gpio.hpp"
#include "mwd/hal/linux/mux_lines.hpp"

namespace mwd::probe_linux {

/// The MCU images' code table (firmware/app/code_table.hpp: Table 1 variant 1, one code per
/// conversion, frame n at codes[n·8 + address]) played back by mux address, looped forever: the
/// code of address a in table frame n is codes[n·8 + a], so any poll variant works. The table frame
/// advances each time the sequence's first address is converted.
class LoopTableAdc final : public hal::Adc {
 public:
  LoopTableAdc(const std::uint16_t* codes, std::size_t frames, std::int32_t code_max, std::uint8_t first_address)
      : codes_(codes), frames_(frames), code_max_(code_max), first_(first_address) {}
  hal::Status select(std::uint8_t a) override {
    if (a > 7) return hal::Status::kInvalid;
    mux_ = a;
    return hal::Status::kOk;
  }
  hal::Status convert(std::int32_t& code) override {
    if (mux_ > 7 || frames_ == 0) return hal::Status::kInvalid;
    if (mux_ == first_) {
      if (started_) frame_ = (frame_ + 1) % frames_;
      started_ = true;
    }
    code = codes_[frame_ * 8 + mux_];
    return hal::Status::kOk;
  }
  std::int32_t code_max() const override { return code_max_; }
  void set_first_address(std::uint8_t a) { first_ = a; }
  std::size_t loops_frame() const { return frame_; }

 private:
  const std::uint16_t* codes_;
  std::size_t frames_;
  std::int32_t code_max_;
  std::uint8_t first_;
  std::uint8_t mux_ = 0xFF;
  std::size_t frame_ = 0;
  bool started_ = false;
};

/// Board wiring around an ADC: select() drives the external mux address lines A0..A2 first, then
/// the converter's own select. Optional:
///  - data-ready: convert() takes the conversion on the next data-ready edge (edges queued before
///    the call are discarded), kTimeout if none comes within edge_timeout_ns;
///  - mux read-back (the test VM): three already-open fds of gpio-sim's sim_gpioN/value files; at
///    every conversion the address on the lines is read back and compared with the one selected,
///    a mismatch fails the conversion (the sampler counts it as dropped).
class BoardAdc final : public hal::Adc {
 public:
  static constexpr std::size_t kTraceLen = 64;

  BoardAdc(hal::Adc& inner, hal::linux_hal::MuxLines* mux, hal::EdgeInput* drdy, std::int64_t edge_timeout_ns)
      : inner_(inner), mux_(mux), drdy_(drdy), edge_timeout_ns_(edge_timeout_ns) {}

  void set_readback(const int fds[3]) {
    for (int i = 0; i < 3; ++i) rb_fd_[i] = fds[i];
    readback_ = true;
  }

  hal::Status select(std::uint8_t a) override {
    if (mux_) {
      const hal::Status s = mux_->set(a);
      if (s != hal::Status::kOk) {
        ++mux_errors_;
        return s;
      }
    }
    selected_ = a;
    return inner_.select(a);
  }

  hal::Status convert(std::int32_t& code) override {
    if (drdy_) {
      hal::Edge e{};
      std::int64_t t = 0;
      while (drdy_->wait_edge(0, e, t) == hal::Status::kOk) ++edges_stale_;
      const hal::Status s = drdy_->wait_edge(edge_timeout_ns_, e, t);
      if (s != hal::Status::kOk) {
        ++edge_timeouts_;
        return hal::Status::kTimeout;
      }
      ++edges_;
    }
    if (readback_) {
      int a = 0;
      for (int b = 0; b < 3; ++b) {
        char c = '?';
        if (::pread(rb_fd_[b], &c, 1, 0) != 1 || (c != '0' && c != '1')) {
          ++readback_errors_;
          return hal::Status::kIoError;
        }
        a |= (c - '0') << b;
      }
      if (trace_n_ < kTraceLen) trace_[trace_n_++] = static_cast<std::uint8_t>(a);
      ++readbacks_;
      if (a != selected_) {
        ++readback_mismatches_;
        return hal::Status::kCorrupt;
      }
    }
    return inner_.convert(code);
  }
  std::int32_t code_max() const override { return inner_.code_max(); }

  std::uint64_t edges() const { return edges_; }
  std::uint64_t edges_stale() const { return edges_stale_; }
  std::uint64_t edge_timeouts() const { return edge_timeouts_; }
  std::uint64_t readbacks() const { return readbacks_; }
  std::uint64_t readback_mismatches() const { return readback_mismatches_; }
  std::uint64_t readback_errors() const { return readback_errors_; }
  std::uint64_t mux_errors() const { return mux_errors_; }
  const std::uint8_t* trace() const { return trace_; }
  std::size_t trace_len() const { return trace_n_; }

 private:
  hal::Adc& inner_;
  hal::linux_hal::MuxLines* mux_;
  hal::EdgeInput* drdy_;
  std::int64_t edge_timeout_ns_;
  int rb_fd_[3] = {-1, -1, -1};
  bool readback_ = false;
  std::uint8_t selected_ = 0xFF;
  std::uint64_t edges_ = 0, edges_stale_ = 0, edge_timeouts_ = 0;
  std::uint64_t readbacks_ = 0, readback_mismatches_ = 0, readback_errors_ = 0, mux_errors_ = 0;
  std::uint8_t trace_[kTraceLen] = {};
  std::size_t trace_n_ = 0;
};

}  // namespace mwd::probe_linux
