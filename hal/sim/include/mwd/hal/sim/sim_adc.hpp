// Simulated HAL backends: a clock the simulation owns and a multiplexed ADC that turns the
// voltages of an analogue source into codes at the instant of each conversion.
#pragma once

#include <cmath>
#include <cstdint>

#include "mwd/hal/adc.hpp"
#include "mwd/hal/clock.hpp"

namespace mwd::hal::sim {

/// What can go wrong with one conversion (decided by the analogue source's fault schedule).
struct ConversionFault {
  bool drop = false;      ///< the conversion fails (no data-ready): Status::kTimeout
  bool saturate = false;  ///< the code pins at full scale
  bool hold = false;      ///< the converter returns the previous code of this input (stuck)
};

/// The analogue world behind the mux: volts at an input at an instant, and the fault schedule.
class AnalogSource {
 public:
  virtual ~AnalogSource() = default;

 protected:
  // An interface: copied or moved only as part of a derived object (no slicing through the base).
  AnalogSource() = default;
  AnalogSource(const AnalogSource&) = default;
  AnalogSource& operator=(const AnalogSource&) = default;
  AnalogSource(AnalogSource&&) = default;
  AnalogSource& operator=(AnalogSource&&) = default;

 public:
  virtual double volts(std::uint8_t mux, std::int64_t t_ns) = 0;
  virtual ConversionFault fault(std::uint8_t mux, std::int64_t t_ns) = 0;
  /// Extra delay before the CPU wakes for a deadline (a late conversion), given the selected input.
  virtual std::int64_t wake_delay_ns(std::uint8_t mux, std::int64_t deadline_ns) = 0;
};

class SimClock final : public Clock {
 public:
  explicit SimClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  std::int64_t now_ns() override { return now_; }
  void wait_until_ns(std::int64_t deadline_ns) override {
    std::int64_t t = deadline_ns;
    if (source_) t += source_->wake_delay_ns(*mux_, deadline_ns);
    if (t > now_) now_ = t;
  }
  void advance_ns(std::int64_t dt) { now_ += dt; }
  /// Late wake-ups come from the source's schedule for the input currently selected.
  void attach(AnalogSource* src, const std::uint8_t* selected_mux) {
    source_ = src;
    mux_ = selected_mux;
  }

 private:
  std::int64_t now_;
  AnalogSource* source_ = nullptr;
  const std::uint8_t* mux_ = nullptr;
};

class SimAdc final : public Adc {
 public:
  SimAdc(SimClock& clock, AnalogSource& src, double vref_v, std::int32_t code_max, std::int64_t conversion_ns)
      : clock_(clock), src_(src), vref_v_(vref_v), code_max_(code_max), conversion_ns_(conversion_ns) {
    clock_.attach(&src_, &mux_);
  }

  Status select(std::uint8_t mux) override {
    if (mux > 7) return Status::kInvalid;
    mux_ = mux;
    return Status::kOk;
  }

  Status convert(std::int32_t& code) override {
    const std::int64_t t = clock_.now_ns();
    const ConversionFault f = src_.fault(mux_, t);
    clock_.advance_ns(conversion_ns_);
    if (f.drop) return Status::kTimeout;
    std::int32_t c = 0;
    if (f.hold && have_[mux_]) {
      c = last_[mux_];
    } else if (f.saturate) {
      c = code_max_;
    } else {
      const double x = std::nearbyint(src_.volts(mux_, t) / vref_v_ * static_cast<double>(code_max_));
      c = !(x > 0.0) ? 0 : x >= static_cast<double>(code_max_) ? code_max_ : static_cast<std::int32_t>(x);
    }
    last_[mux_] = c;
    have_[mux_] = true;
    code = c;
    return Status::kOk;
  }

  std::int32_t code_max() const override { return code_max_; }
  std::uint8_t selected() const { return mux_; }

 private:
  SimClock& clock_;
  AnalogSource& src_;
  double vref_v_;
  std::int32_t code_max_;
  std::int64_t conversion_ns_;
  std::uint8_t mux_ = 0;
  std::int32_t last_[8] = {};
  bool have_[8] = {};
};

}  // namespace mwd::hal::sim
