// Parser of can-utils candump log lines (`candump -l` files and `candump -L` output):
//   (1700000000.123456) can0 18D00030#0102030405060708
//   (1700000000.123456) can0 123#            (no data)
//   (1700000000.123456) can0 123#R           (remote frame, optional DLC digit: 123#R8)
//   (1700000000.123456) can0 123##1DEADBEEF  (CAN FD: flags nibble, up to 64 bytes)
//   (1700000000.123456) can0 20000080#0000000000000000  (error frame: CAN_ERR_FLAG, bit 29, set)
// An id of 3 hex digits is an 11-bit id, of 8 hex digits a 29-bit id; 8 digits with bit 29 set
// (0x20000000..0x3FFFFFFF) are an error frame, as candump prints them (id = the error class bits). Data bytes
// are hex pairs, optionally separated by '.'. Strict: anything else is malformed, with a reason. Never reads
// past the line it is given; no allocation.
#pragma once

#include <cstdint>
#include <string_view>

#include "mwd/fw/can/frame.hpp"

namespace mwd::surface {

struct CandumpRecord {
  std::int64_t t_us = 0;  ///< timestamp in microseconds since the epoch of the log
  char iface[17] = {};    ///< interface name, NUL-terminated (IFNAMSIZ = 16)
  fw::can::Frame frame;   ///< for classic data frames; dlc = data length
  bool rtr = false;       ///< remote frame (no data)
  bool fd = false;        ///< CAN FD frame (only its length is kept: fd_len)
  std::uint8_t fd_len = 0;
  bool error = false;  ///< CAN error frame (frame.id: the error class bits, data: the details)
};

enum class LineKind : std::uint8_t { kFrame, kBlank, kMalformed, kErrorFrame };

/// Parses one line (without its '\n'; a trailing '\r' is allowed). On kMalformed, `why` says why.
LineKind parse_candump_line(std::string_view line, CandumpRecord& out, const char*& why);

/// Formats a record as a candump -l line (no newline) into buf; returns the length.
std::size_t format_candump_line(const CandumpRecord& r, char* buf, std::size_t cap);

}  // namespace mwd::surface
