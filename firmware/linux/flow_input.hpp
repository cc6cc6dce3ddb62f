// The flow input of mwd-probe-linux (--flow-line CHIP:OFFSET[:active-low]): a digital input line
// (a flow switch: pumps on/off) read once per frame into the fw::Flow that fw::Probe::set_flow()
// takes before the frame is processed.
//
// Contract: read() never waits (one hal::DigitalIn::get(), for libgpiod one ioctl) and never
// allocates. No line attached: Flow::kNoInput, nothing counted. A read that fails: that frame's
// flow is Flow::kNoInput and read_errors() counts it; the next frame reads again (a transient
// fault clears by itself, a chip that has gone away keeps counting), the probe runs on.
// parse_flow_line() is setup (std::string).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include "mwd/fw/directional.hpp"
#include "mwd/hal/gpio.hpp"

namespace mwd::probe_linux {

/// The names of the MWD_Dynamics Flow signal's values (DBC value table).
constexpr const char* flow_name(fw::Flow f) {
  return f == fw::Flow::kOn ? "ON" : f == fw::Flow::kOff ? "OFF" : "NO_INPUT";
}

/// --flow-line CHIP:OFFSET[:active-low]. CHIP as --gpiochip takes it (name, path, number or label;
/// it may itself hold ':', the offset is the last field before the optional ":active-low").
struct FlowLineSpec {
  std::string chip;
  unsigned offset = 0;
  bool active_low = false;
};

inline bool parse_flow_line(const std::string& arg, FlowLineSpec& out) {
  static constexpr const char kLow[] = ":active-low";
  constexpr std::size_t kLowLen = sizeof kLow - 1;
  std::string s = arg;
  bool low = false;
  if (s.size() > kLowLen && s.compare(s.size() - kLowLen, kLowLen, kLow) == 0) {
    low = true;
    s.resize(s.size() - kLowLen);
  }
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= s.size()) return false;
  const std::string num = s.substr(colon + 1);
  if (num.size() > 5 || num.find_first_not_of("0123456789") != std::string::npos) return false;
  const unsigned long v = std::strtoul(num.c_str(), nullptr, 10);
  if (v > 65535) return false;
  out.chip = s.substr(0, colon);
  out.offset = static_cast<unsigned>(v);
  out.active_low = low;
  return true;
}

class FlowInput {
 public:
  FlowInput() = default;
  explicit FlowInput(hal::DigitalIn* line) : line_(line) {}
  void attach(hal::DigitalIn* line) { line_ = line; }
  bool present() const { return line_ != nullptr; }

  fw::Flow read() {
    if (!line_) return last_ = fw::Flow::kNoInput;
    bool level = false;
    ++reads_;
    if (line_->get(level) != hal::Status::kOk) {
      ++errors_;
      failing_ = true;
      return last_ = fw::Flow::kNoInput;
    }
    failing_ = false;
    if (level) ++on_;
    else ++off_;
    return last_ = level ? fw::Flow::kOn : fw::Flow::kOff;
  }

  fw::Flow last() const { return last_; }
  bool failing() const { return failing_; }  ///< the last read failed
  std::uint64_t reads() const { return reads_; }
  std::uint64_t read_errors() const { return errors_; }
  std::uint64_t on_reads() const { return on_; }
  std::uint64_t off_reads() const { return off_; }

 private:
  hal::DigitalIn* line_ = nullptr;
  fw::Flow last_ = fw::Flow::kNoInput;
  bool failing_ = false;
  std::uint64_t reads_ = 0, errors_ = 0, on_ = 0, off_ = 0;
};

}  // namespace mwd::probe_linux
