#include "mwd/surface/candump.hpp"

#include <array>
#include <cstdio>
#include <cstring>

namespace mwd::surface {

namespace {

/// Hex digit values by character (-1: not a hex digit): a table, the parser's hottest lookup.
constexpr auto kHexVal = [] {
  std::array<std::int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int c = '0'; c <= '9'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - '0');
  for (int c = 'A'; c <= 'F'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'A' + 10);
  for (int c = 'a'; c <= 'f'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'a' + 10);
  return t;
}();

int hexval(char c) {
  return kHexVal[static_cast<unsigned char>(c)];
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

/// CAN_ERR_FLAG (linux/can.h): candump -L prints an error frame's id with it, as 8 hex digits.
constexpr std::uint32_t kErrFlag = 0x20000000u;

LineKind parse_line(std::string_view line, CandumpRecord& out, const char*& why);

}  // namespace

LineKind parse_candump_line(std::string_view line, CandumpRecord& out, const char*& why) {
  const LineKind k = parse_line(line, out, why);
  return k == LineKind::kFrame && out.error ? LineKind::kErrorFrame : k;
}

namespace {

LineKind parse_line(std::string_view line, CandumpRecord& out, const char*& why) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  std::size_t p = 0;
  while (p < line.size() && (line[p] == ' ' || line[p] == '\t')) ++p;
  if (p == line.size()) return LineKind::kBlank;
  why = nullptr;
  out = CandumpRecord{};
  // (seconds.fraction)
  if (line[p] != '(') return why = "expected '(' timestamp", LineKind::kMalformed;
  ++p;
  std::int64_t sec = 0;
  int nd = 0;
  while (p < line.size() && is_digit(line[p])) {
    if (++nd > 12) return why = "timestamp too large", LineKind::kMalformed;
    sec = sec * 10 + (line[p++] - '0');
  }
  if (nd == 0 || p >= line.size() || line[p] != '.')
    return why = "timestamp must be seconds.fraction", LineKind::kMalformed;
  ++p;
  std::int64_t us = 0;
  int nf = 0;
  while (p < line.size() && is_digit(line[p])) {
    if (nf < 6) us = us * 10 + (line[p] - '0');
    ++nf;
    ++p;
    if (nf > 9) return why = "timestamp fraction too long", LineKind::kMalformed;
  }
  if (nf == 0) return why = "timestamp fraction missing", LineKind::kMalformed;
  for (int k = nf; k < 6; ++k) us *= 10;
  if (p >= line.size() || line[p] != ')') return why = "expected ')' after timestamp", LineKind::kMalformed;
  ++p;
  out.t_us = sec * 1000000 + us;
  // interface
  if (p >= line.size() || line[p] != ' ') return why = "expected ' ' after timestamp", LineKind::kMalformed;
  while (p < line.size() && line[p] == ' ') ++p;
  std::size_t ni = 0;
  while (p < line.size() && line[p] != ' ') {
    const char c = line[p++];
    if (ni >= 16) return why = "interface name longer than 16", LineKind::kMalformed;
    if (static_cast<unsigned char>(c) <= ' ' || static_cast<unsigned char>(c) >= 0x7F || c == '"' ||
        c == '\\')
      return why = "bad character in interface name", LineKind::kMalformed;
    out.iface[ni++] = c;
  }
  out.iface[ni] = '\0';
  if (ni == 0 || p >= line.size()) return why = "expected interface and frame", LineKind::kMalformed;
  while (p < line.size() && line[p] == ' ') ++p;
  // id#data
  std::uint32_t id = 0;
  std::size_t nid = 0;
  while (p < line.size() && line[p] != '#') {
    const int h = hexval(line[p++]);
    if (h < 0) return why = "bad hex digit in CAN id", LineKind::kMalformed;
    if (++nid > 8) return why = "CAN id longer than 8 hex digits", LineKind::kMalformed;
    id = (id << 4) | static_cast<std::uint32_t>(h);
  }
  if (p >= line.size()) return why = "expected '#' after CAN id", LineKind::kMalformed;
  ++p;  // '#'
  if (nid == 3) {
    if (id > fw::can::kStdIdMask) return why = "11-bit id above 0x7FF", LineKind::kMalformed;
    out.frame.extended = false;
  } else if (nid == 8) {
    if ((id & ~fw::can::kExtIdMask) == kErrFlag) {
      out.error = true;
      id &= fw::can::kExtIdMask;
    } else if (id > fw::can::kExtIdMask) {
      return why = "29-bit id above 0x1FFFFFFF", LineKind::kMalformed;
    }
    out.frame.extended = true;
  } else {
    return why = "CAN id must have 3 or 8 hex digits", LineKind::kMalformed;
  }
  out.frame.id = id;
  if (p < line.size() && line[p] == 'R') {  // remote frame
    ++p;
    out.rtr = true;
    if (p < line.size()) {
      if (!is_digit(line[p]) || line[p] > '8' || p + 1 != line.size())
        return why = "bad remote frame DLC", LineKind::kMalformed;
      out.frame.dlc = static_cast<std::uint8_t>(line[p] - '0');
    }
    return LineKind::kFrame;
  }
  if (p < line.size() && line[p] == '#') {  // CAN FD: ##<flags><data>
    ++p;
    if (p >= line.size() || hexval(line[p]) < 0) return why = "CAN FD flags missing", LineKind::kMalformed;
    ++p;
    out.fd = true;
    std::size_t n = 0;
    while (p < line.size()) {
      if (line[p] == '.') {
        ++p;
        continue;
      }
      if (p + 1 >= line.size() || hexval(line[p]) < 0 || hexval(line[p + 1]) < 0)
        return why = "bad hex byte in CAN FD data", LineKind::kMalformed;
      if (++n > 64) return why = "CAN FD data longer than 64 bytes", LineKind::kMalformed;
      p += 2;
    }
    out.fd_len = static_cast<std::uint8_t>(n);
    return LineKind::kFrame;
  }
  std::uint8_t n = 0;
  while (p < line.size()) {
    if (line[p] == '.') {
      ++p;
      continue;
    }
    if (p + 1 >= line.size()) return why = "odd number of hex digits in data", LineKind::kMalformed;
    const int hi = hexval(line[p]), lo = hexval(line[p + 1]);
    if (hi < 0 || lo < 0) return why = "bad hex digit in data", LineKind::kMalformed;
    if (n >= fw::can::kMaxDlc)
      return why = "more than 8 data bytes in a classic CAN frame", LineKind::kMalformed;
    out.frame.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    p += 2;
  }
  out.frame.dlc = n;
  return LineKind::kFrame;
}

}  // namespace

std::size_t format_candump_line(const CandumpRecord& r, char* buf, std::size_t cap) {
  static const char* hx = "0123456789ABCDEF";
  int n = std::snprintf(buf, cap, r.frame.extended ? "(%lld.%06lld) %s %08X#" : "(%lld.%06lld) %s %03X#",
                        static_cast<long long>(r.t_us / 1000000), static_cast<long long>(r.t_us % 1000000),
                        r.iface[0] ? r.iface : "can0", static_cast<unsigned>(r.frame.id));
  if (n < 0) return 0;
  auto len = static_cast<std::size_t>(n);
  if (len >= cap) return cap ? cap - 1 : 0;
  if (r.rtr) {
    if (len + 1 < cap) buf[len++] = 'R';
  } else {
    for (std::size_t i = 0; i < r.frame.dlc && i < fw::can::kMaxDlc && len + 2 < cap; ++i) {
      buf[len++] = hx[r.frame.data[i] >> 4];
      buf[len++] = hx[r.frame.data[i] & 0xF];
    }
  }
  if (len < cap) buf[len] = '\0';
  return len;
}

}  // namespace mwd::surface
