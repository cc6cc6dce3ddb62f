// GPIO through libgpiod v1.6 (the character device, /dev/gpiochipN): a chip opened by name, path,
// number or label; output lines as hal::DigitalOut; an input line read by level as
// hal::DigitalIn; an input line requested for both edges as hal::EdgeInput.
//
// Contract: GpioChip::open() and the request_*() calls are setup (they may allocate; kInvalid for
// a chip/line that does not exist, kBusy for a line another consumer holds, kIoError otherwise,
// with the reason in last_error()). set(), get() and wait_edge() are sampling-path calls: one
// ioctl / poll+read each, no heap; get() never waits (GPIOHANDLE_GET_LINE_VALUES, kIoError with
// errno kept in last_errno() when it fails, e.g. ENODEV once the chip has gone away). Edge timestamps are the kernel's event stamps (CLOCK_MONOTONIC on
// Linux ≥ 5.7, the same time base as LinuxClock). A GpioChip must outlive its lines; lines are
// released when their object is destroyed.
#pragma once

#include <cstdint>
#include <string>

#include "mwd/hal/gpio.hpp"
#include "mwd/hal/linux/mux_lines.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace mwd::hal::linux_hal {

class GpioChip {
 public:
  GpioChip() = default;
  ~GpioChip();
  GpioChip(const GpioChip&) = delete;
  GpioChip& operator=(const GpioChip&) = delete;

  /// `id`: "gpiochip0", "/dev/gpiochip0", "0" or a chip label ("mwd-sim"): gpiod_chip_open_lookup
  /// first, then every chip's label.
  Status open(const std::string& id);
  void close();
  bool is_open() const { return chip_ != nullptr; }
  std::string name() const;   ///< "gpiochipN"
  std::string label() const;
  unsigned num_lines() const;
  gpiod_chip* raw() const { return chip_; }
  const std::string& last_error() const { return error_; }

 private:
  gpiod_chip* chip_ = nullptr;
  std::string error_;
};

class GpiodOutput final : public DigitalOut {
 public:
  GpiodOutput() = default;
  ~GpiodOutput() override;
  GpiodOutput(const GpiodOutput&) = delete;
  GpiodOutput& operator=(const GpiodOutput&) = delete;

  Status request(GpioChip& chip, unsigned offset, const char* consumer, bool initial = false,
                 bool active_low = false);
  void release();
  Status set(bool level) override;
  const std::string& last_error() const { return error_; }

 private:
  gpiod_line* line_ = nullptr;
  std::string error_;
};

class GpiodInput final : public DigitalIn {
 public:
  GpiodInput() = default;
  ~GpiodInput() override;
  GpiodInput(const GpiodInput&) = delete;
  GpiodInput& operator=(const GpiodInput&) = delete;

  /// An input line, no edge events; `active_low`: get() reports the inverted level (the kernel's
  /// GPIOHANDLE_REQUEST_ACTIVE_LOW), e.g. a switch that pulls the line to ground when closed.
  Status request(GpioChip& chip, unsigned offset, const char* consumer, bool active_low = false);
  void release();
  bool is_requested() const { return line_ != nullptr; }
  Status get(bool& level) override;
  /// errno of the last failed get() (0 if none failed yet).
  int last_errno() const { return last_errno_; }
  const std::string& last_error() const { return error_; }

 private:
  gpiod_line* line_ = nullptr;
  int last_errno_ = 0;
  std::string error_;
};

class GpiodEdgeInput final : public EdgeInput {
 public:
  GpiodEdgeInput() = default;
  ~GpiodEdgeInput() override;
  GpiodEdgeInput(const GpiodEdgeInput&) = delete;
  GpiodEdgeInput& operator=(const GpiodEdgeInput&) = delete;

  Status request(GpioChip& chip, unsigned offset, const char* consumer, bool active_low = false);
  void release();
  Status wait_edge(std::int64_t timeout_ns, Edge& edge, std::int64_t& t_ns) override;
  /// Current level (for tests and diagnostics).
  Status get(bool& level);
  const std::string& last_error() const { return error_; }

 private:
  gpiod_line* line_ = nullptr;
  std::string error_;
};

/// The probe's lines on one chip: mux address A0..A2, sensor power enable, ADC data-ready.
struct ProbeLineOffsets {
  unsigned a0 = 0, a1 = 1, a2 = 2;
  unsigned power = 3;
  unsigned data_ready = 4;
  bool power_active_low = false;
};

/// Setup in one call: opens the chip (name, path, number or label), requests the four outputs
/// (all low / power off) and the data-ready line for both edges. On failure everything requested
/// so far is released and last_error() says which line.
class ProbeGpio {
 public:
  Status open(const std::string& chip_id, const ProbeLineOffsets& off = {}, const char* consumer = "mwd-probe");
  void close();
  GpioChip& chip() { return chip_; }
  MuxLines& mux() { return mux_; }
  DigitalOut& power() { return power_; }
  EdgeInput& data_ready() { return drdy_; }
  const std::string& last_error() const { return error_; }

 private:
  GpioChip chip_;
  GpiodOutput a0_, a1_, a2_, power_;
  GpiodEdgeInput drdy_;
  MuxLines mux_{a0_, a1_, a2_};
  std::string error_;
};

}  // namespace mwd::hal::linux_hal
