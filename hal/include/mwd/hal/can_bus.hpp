// A CAN controller as the firmware sees it: non-blocking send, receive with a timeout, bus state.
//
// Contract:
//   send()    never blocks. kOk: the frame was handed to the controller/driver queue. kBusy: the
//             queue is full right now (the caller keeps the frame, e.g. in fw::can::TxQueue, and
//             retries). kInvalid: the frame itself is malformed (id beyond 11/29 bits, dlc > 8).
//             kIoError: the bus is down or the controller failed (see state()).
//   receive() waits at most timeout_ns (<= 0: just check) for one data frame that passes the
//             backend's receive filters; kNoData when none came. Error indications are never
//             returned as frames: they update state().
//   state()   the controller's view of the bus; a backend may use the call to attempt recovery.
// No heap, no exceptions.
#pragma once

#include <cstdint>

#include "mwd/hal/can_frame.hpp"
#include "mwd/hal/status.hpp"

namespace mwd::hal {

enum class BusState : std::uint8_t {
  kOk,            ///< error-active (warning levels included): frames flow
  kErrorPassive,  ///< error counters >= 128: still sending, but something is wrong on the bus
  kBusOff,        ///< the controller left the bus (TEC > 255) until it is restarted
  kDown,          ///< the interface is down, gone or was never opened
};

constexpr const char* to_string(BusState s) {
  switch (s) {
    case BusState::kOk: return "ok";
    case BusState::kErrorPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
    case BusState::kDown: return "down";
  }
  return "?";
}

class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual Status send(const CanFrame& f) = 0;
  virtual Status receive(CanFrame& f, std::int64_t timeout_ns) = 0;
  virtual BusState state() = 0;
};

}  // namespace mwd::hal
