// The one status vocabulary of the HAL and the firmware. "Not supported" is distinct from "failed".
#pragma once

#include <cstdint>

namespace mwd::hal {

enum class [[nodiscard]] Status : std::uint8_t {
  kOk = 0,
  kTimeout,       ///< the device did not answer in time (e.g. a conversion never completed)
  kBusy,          ///< try again later (queue full, device busy)
  kInvalid,       ///< bad argument or configuration; nothing was changed
  kNotSupported,  ///< this backend cannot do that at all
  kIoError,       ///< the transport failed
  kCorrupt,       ///< data failed its integrity check
  kNoData,        ///< nothing available (non-blocking read)
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kTimeout: return "timeout";
    case Status::kBusy: return "busy";
    case Status::kInvalid: return "invalid";
    case Status::kNotSupported: return "not supported";
    case Status::kIoError: return "I/O error";
    case Status::kCorrupt: return "corrupt";
    case Status::kNoData: return "no data";
  }
  return "?";
}

}  // namespace mwd::hal
