// CRCs of the probe: CRC-32/IEEE (calibration blob) and CRC-8/SAE-J1850 (AUTOSAR E2E profile 1).
// Both constexpr, no heap; CRC-32 runs from a 1 KiB table built at compile time (bitwise, without
// the table, where MWD_CRC32_BITWISE is defined: the MCU images, which check one 300-byte blob at
// boot; the same CRC, 1 KiB less flash), CRC-8 bitwise.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace mwd::fw {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : (c >> 1);
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

/// CRC-32/IEEE 802.3 (zlib, PNG): reflected polynomial 0xEDB88320, initial value ~0, final xor ~0.
/// `init` is the CRC of the data before this chunk (0 for none), so that
/// crc32_ieee(b, nb, crc32_ieee(a, na)) == crc32_ieee(a‖b). Check value: "123456789" → 0xCBF43926.
constexpr std::uint32_t crc32_ieee_table(const std::uint8_t* data, std::size_t len,
                                         std::uint32_t init = 0) {
  std::uint32_t c = ~init;
  for (std::size_t i = 0; i < len; ++i) c = detail::kCrc32Table[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return ~c;
}

/// The same CRC a bit at a time: a table entry is these eight steps on the byte (make_crc32_table),
/// so both give the same value for every input (tests/unit/test_calibration.cpp compares them).
constexpr std::uint32_t crc32_ieee_bitwise(const std::uint8_t* data, std::size_t len,
                                           std::uint32_t init = 0) {
  std::uint32_t c = ~init;
  for (std::size_t i = 0; i < len; ++i) {
    c ^= data[i];
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : (c >> 1);
  }
  return ~c;
}

constexpr std::uint32_t crc32_ieee(const std::uint8_t* data, std::size_t len, std::uint32_t init = 0) {
#if defined(MWD_CRC32_BITWISE)
  return crc32_ieee_bitwise(data, len, init);
#else
  return crc32_ieee_table(data, len, init);
#endif
}

/// CRC-8/SAE-J1850 as in AUTOSAR E2E profile 1: polynomial 0x1D (not reflected), initial value 0xFF,
/// final xor 0xFF. Check value: "123456789" → 0x4B.
constexpr std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t len) {
  unsigned c = 0xFFu;
  for (std::size_t i = 0; i < len; ++i) {
    c ^= data[i];
    for (int b = 0; b < 8; ++b) c = (c & 0x80u) ? ((c << 1) ^ 0x1Du) & 0xFFu : (c << 1) & 0xFFu;
  }
  return static_cast<std::uint8_t>(c ^ 0xFFu);
}

}  // namespace mwd::fw
