// The DBC file of the protocol: written from the constexpr table (mwd-decode --write-dbc), and a
// small parser of the subset of the DBC grammar we use (BO_, SG_ with multiplexing, VAL_, CM_,
// BU_), so a test can check the committed firmware/can/mwd_probe.dbc against the table.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mwd::surface {

/// The DBC text for node 0 (ids of other nodes: + node, docs/can-protocol.md).
std::string write_dbc();

struct DbcSignal {
  std::string name;
  std::string mux;  ///< "", "M" or "m<value>"
  unsigned start = 0, len = 0;
  bool little_endian = true, is_signed = false;
  double factor = 1, offset = 0, min = 0, max = 0;
  std::string unit;
  std::vector<std::string> receivers;
  std::vector<std::pair<long long, std::string>> values;
  std::string comment;
};

struct DbcMessage {
  std::uint32_t id = 0;  ///< as written: bit 31 set for a 29-bit id
  std::string name;
  unsigned dlc = 0;
  std::string transmitter;
  std::vector<DbcSignal> signals;
  std::string comment;
  long long cycle_time_ms = -1;
};

struct DbcFile {
  std::vector<std::string> nodes;
  std::vector<DbcMessage> messages;
};

/// Parses DBC text; returns "" or the first error ("line N: …").
std::string parse_dbc(const std::string& text, DbcFile& out);

}  // namespace mwd::surface
