#include "mwd/hal/linux/gpiod.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace mwd::hal::linux_hal {
namespace {

Status errno_status(int e) {
  switch (e) {
    case EBUSY: return Status::kBusy;
    case ENOENT:
    case ENODEV:
    case EINVAL: return Status::kInvalid;
    default: return Status::kIoError;
  }
}

}  // namespace

GpioChip::~GpioChip() { close(); }

void GpioChip::close() {
  if (chip_) gpiod_chip_close(chip_);
  chip_ = nullptr;
}

Status GpioChip::open(const std::string& id) {
  close();
  if (id.empty()) {
    error_ = "gpio: empty chip name";
    return Status::kInvalid;
  }
  chip_ = gpiod_chip_open_lookup(id.c_str());
  if (!chip_) {
    gpiod_chip_iter* it = gpiod_chip_iter_new();
    if (it) {
      gpiod_chip* c = nullptr;
      while ((c = gpiod_chip_iter_next_noclose(it)) != nullptr) {
        const char* l = gpiod_chip_label(c);
        if (l && id == l) {
          chip_ = c;
          break;
        }
        gpiod_chip_close(c);
      }
      gpiod_chip_iter_free_noclose(it);
    }
  }
  if (!chip_) {
    error_ = "gpio: no chip named or labelled '" + id + "'";
    return Status::kInvalid;
  }
  error_.clear();
  return Status::kOk;
}

std::string GpioChip::name() const { return chip_ ? gpiod_chip_name(chip_) : ""; }
std::string GpioChip::label() const { return chip_ ? gpiod_chip_label(chip_) : ""; }
unsigned GpioChip::num_lines() const { return chip_ ? gpiod_chip_num_lines(chip_) : 0u; }

// ---- output ----------------------------------------------------------------------------------

GpiodOutput::~GpiodOutput() { release(); }

void GpiodOutput::release() {
  if (line_) gpiod_line_release(line_);
  line_ = nullptr;
}

Status GpiodOutput::request(GpioChip& chip, unsigned offset, const char* consumer, bool initial,
                            bool active_low) {
  release();
  if (!chip.raw() || offset >= chip.num_lines()) {
    error_ = "gpio: no line " + std::to_string(offset) + " on chip '" + chip.name() + "'";
    return Status::kInvalid;
  }
  gpiod_line* l = gpiod_chip_get_line(chip.raw(), offset);
  if (!l) {
    error_ = "gpio: get_line " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  const int flags = active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  if (gpiod_line_request_output_flags(l, consumer ? consumer : "mwd", flags, initial ? 1 : 0) < 0) {
    error_ = "gpio: request output " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  line_ = l;
  error_.clear();
  return Status::kOk;
}

Status GpiodOutput::set(bool level) {
  if (!line_) return Status::kInvalid;
  return gpiod_line_set_value(line_, level ? 1 : 0) == 0 ? Status::kOk : Status::kIoError;
}

// ---- level input -----------------------------------------------------------------------------

GpiodInput::~GpiodInput() { release(); }

void GpiodInput::release() {
  if (line_) gpiod_line_release(line_);
  line_ = nullptr;
}

Status GpiodInput::request(GpioChip& chip, unsigned offset, const char* consumer, bool active_low) {
  release();
  if (!chip.raw() || offset >= chip.num_lines()) {
    error_ = "gpio: no line " + std::to_string(offset) + " on chip '" + chip.name() + "'";
    return Status::kInvalid;
  }
  gpiod_line* l = gpiod_chip_get_line(chip.raw(), offset);
  if (!l) {
    error_ = "gpio: get_line " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  const int flags = active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  if (gpiod_line_request_input_flags(l, consumer ? consumer : "mwd", flags) < 0) {
    error_ = "gpio: request input " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  line_ = l;
  error_.clear();
  return Status::kOk;
}

Status GpiodInput::get(bool& level) {
  if (!line_) return Status::kInvalid;
  const int v = gpiod_line_get_value(line_);  // one GPIOHANDLE_GET_LINE_VALUES ioctl, no wait
  if (v < 0) {
    last_errno_ = errno;
    return Status::kIoError;
  }
  level = v != 0;
  return Status::kOk;
}

// ---- edge input ------------------------------------------------------------------------------

GpiodEdgeInput::~GpiodEdgeInput() { release(); }

void GpiodEdgeInput::release() {
  if (line_) gpiod_line_release(line_);
  line_ = nullptr;
}

Status GpiodEdgeInput::request(GpioChip& chip, unsigned offset, const char* consumer, bool active_low) {
  release();
  if (!chip.raw() || offset >= chip.num_lines()) {
    error_ = "gpio: no line " + std::to_string(offset) + " on chip '" + chip.name() + "'";
    return Status::kInvalid;
  }
  gpiod_line* l = gpiod_chip_get_line(chip.raw(), offset);
  if (!l) {
    error_ = "gpio: get_line " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  const int flags = active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  if (gpiod_line_request_both_edges_events_flags(l, consumer ? consumer : "mwd", flags) < 0) {
    error_ = "gpio: request edge events " + std::to_string(offset) + ": " + std::strerror(errno);
    return errno_status(errno);
  }
  line_ = l;
  error_.clear();
  return Status::kOk;
}

Status GpiodEdgeInput::wait_edge(std::int64_t timeout_ns, Edge& edge, std::int64_t& t_ns) {
  if (!line_) return Status::kInvalid;
  const std::int64_t t = timeout_ns > 0 ? timeout_ns : 0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t % 1'000'000'000);
  int r = 0;
  do {
    r = gpiod_line_event_wait(line_, &ts);  // 1 event, 0 timeout, -1 error
  } while (r < 0 && errno == EINTR);
  if (r == 0) return Status::kNoData;
  if (r < 0) return Status::kIoError;
  gpiod_line_event ev{};
  if (gpiod_line_event_read(line_, &ev) < 0) return Status::kIoError;
  edge = ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE ? Edge::kRising : Edge::kFalling;
  t_ns = static_cast<std::int64_t>(ev.ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ev.ts.tv_nsec);
  return Status::kOk;
}

Status GpiodEdgeInput::get(bool& level) {
  if (!line_) return Status::kInvalid;
  const int v = gpiod_line_get_value(line_);
  if (v < 0) return Status::kIoError;
  level = v != 0;
  return Status::kOk;
}

// ---- the probe's lines ------------------------------------------------------------------------

void ProbeGpio::close() {
  drdy_.release();
  power_.release();
  a2_.release();
  a1_.release();
  a0_.release();
  chip_.close();
}

Status ProbeGpio::open(const std::string& chip_id, const ProbeLineOffsets& off, const char* consumer) {
  close();
  Status s = chip_.open(chip_id);
  if (s != Status::kOk) {
    error_ = chip_.last_error();
    return s;
  }
  struct Out {
    GpiodOutput& line;
    unsigned offset;
    bool active_low;
  };
  const Out outs[] = {{a0_, off.a0, false}, {a1_, off.a1, false}, {a2_, off.a2, false},
                      {power_, off.power, off.power_active_low}};
  for (const Out& o : outs) {
    s = o.line.request(chip_, o.offset, consumer, false, o.active_low);
    if (s != Status::kOk) {
      error_ = o.line.last_error();
      close();
      return s;
    }
  }
  s = drdy_.request(chip_, off.data_ready, consumer);
  if (s != Status::kOk) {
    error_ = drdy_.last_error();
    close();
    return s;
  }
  error_.clear();
  return Status::kOk;
}

}  // namespace mwd::hal::linux_hal
