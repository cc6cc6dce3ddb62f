// Digital lines: an output (mux address lines, sensor power enable, ADC CNV), an input read by
// level (the flow switch) and an edge input (the ADC data-ready / busy line).
//
// Contract: set() drives the line to the logical level (active-high unless the backend was told
// otherwise) and returns once the request has been handed to the hardware. wait_edge() blocks at
// most timeout_ns (0: just check), returns kOk with the edge and its timestamp (CLOCK_MONOTONIC ns,
// as close to the hardware event as the backend can tell), kNoData when no edge came in time,
// kIoError when the line failed. Edges are queued by the backend: none is lost between two calls
// unless the backend's queue overflows. get() reads an input's logical level now (active-high
// unless the backend was told otherwise) without waiting: kOk with the level, kInvalid when the
// line was never requested, kIoError when the read failed (level unchanged). No heap, no exceptions.
#pragma once

#include <cstdint>

#include "mwd/hal/status.hpp"

namespace mwd::hal {

enum class Edge : std::uint8_t { kRising, kFalling };

class DigitalOut {
 public:
  virtual ~DigitalOut() = default;
  virtual Status set(bool level) = 0;
};

class DigitalIn {
 public:
  virtual ~DigitalIn() = default;
  virtual Status get(bool& level) = 0;
};

class EdgeInput {
 public:
  virtual ~EdgeInput() = default;
  virtual Status wait_edge(std::int64_t timeout_ns, Edge& edge, std::int64_t& t_ns) = 0;
};

}  // namespace mwd::hal
