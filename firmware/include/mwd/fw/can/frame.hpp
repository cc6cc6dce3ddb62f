// The CAN frame as the firmware names it (the type is the HAL's, mwd/hal/can_frame.hpp: a CanBus
// carries it) and the bit-level helpers every packer and unpacker shares.
//
// Signals are little-endian (Intel, DBC `@1`): a signal of `len` bits starting at bit `start` takes
// bit (start % 8) of byte (start / 8) as its least significant bit and runs towards higher bit and
// byte numbers. Header-only, constexpr, no heap, no exceptions (it runs on the probe's MCU).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "mwd/fw/crc.hpp"
#include "mwd/hal/can_frame.hpp"

namespace mwd::fw::can {

using Frame = hal::CanFrame;
inline constexpr std::uint32_t kExtIdMask = hal::kCanExtIdMask;  ///< 29-bit identifier
inline constexpr std::uint32_t kStdIdMask = hal::kCanStdIdMask;  ///< 11-bit identifier
inline constexpr std::uint8_t kMaxDlc = hal::kCanMaxDlc;

/// The eight data bytes as one little-endian 64-bit word (bytes past `dlc` read as 0).
constexpr std::uint64_t load_le(const Frame& f) {
  std::uint64_t w = 0;
  const std::size_t n = f.dlc <= kMaxDlc ? f.dlc : kMaxDlc;
  // cppcheck-suppress knownConditionTrueFalse ; false positive: cppcheck 2.10 folds this constexpr function for dlc = 0 only
  for (std::size_t i = 0; i < n; ++i) w |= static_cast<std::uint64_t>(f.data[i]) << (8u * i);
  return w;
}

constexpr std::uint64_t low_mask(unsigned len) {
  return len >= 64 ? ~0ull : ((1ull << len) - 1u);
}

/// Raw (unsigned, not sign-extended) value of the Intel signal at [start, start+len).
constexpr std::uint64_t get_bits(const Frame& f, unsigned start, unsigned len) {
  if (len == 0 || start >= 64) return 0;
  return (load_le(f) >> start) & low_mask(len);
}

/// Writes the low `len` bits of `raw` at [start, start+len); other bits untouched.
constexpr void set_bits(Frame& f, unsigned start, unsigned len, std::uint64_t raw) {
  for (unsigned k = 0; k < len && start + k < 64; ++k) {
    const unsigned bit = start + k;
    const auto byte = static_cast<std::size_t>(bit / 8u);
    const auto mask = static_cast<std::uint8_t>(1u << (bit % 8u));
    if ((raw >> k) & 1u) {
      f.data[byte] = static_cast<std::uint8_t>(f.data[byte] | mask);
    } else {
      f.data[byte] = static_cast<std::uint8_t>(f.data[byte] & static_cast<std::uint8_t>(~mask));
    }
  }
}

/// Two's-complement sign extension of a `len`-bit raw value.
constexpr std::int64_t sign_extend(std::uint64_t raw, unsigned len) {
  if (len == 0 || len >= 64) return static_cast<std::int64_t>(raw);
  const std::uint64_t sign = 1ull << (len - 1u);
  return static_cast<std::int64_t>((raw ^ sign)) - static_cast<std::int64_t>(sign);
}

// ---- End-to-end protection (AUTOSAR E2E profile 1 style) --------------------------------------
// Byte 0 of every message is CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over the 16-bit
// data id (low byte first, then high byte) followed by data bytes 1..dlc-1. The data id is the
// low 16 bits of the CAN id, so it covers the message function and the node id: a frame copied
// onto another id (another message, another probe) fails its CRC. Bits 8..11 (low nibble of byte
// 1) are a 4-bit rolling counter, +1 per transmission of that message by that node, 15 → 0.

constexpr std::uint16_t data_id(std::uint32_t can_id) {
  return static_cast<std::uint16_t>(can_id & 0xFFFFu);
}

namespace detail {
/// CRC-8/SAE-J1850 four bits at a time: kCrc8Nibble[n] is the register after shifting the nibble n
/// out of its top (the bit loop of crc8_j1850 four times), 16 B of table for a quarter of its work.
struct Crc8Nibbles {
  std::uint8_t t[16];
};
constexpr Crc8Nibbles make_crc8_nibbles() {
  Crc8Nibbles n{};
  for (unsigned i = 0; i < 16; ++i) {
    unsigned c = i << 4;
    for (int b = 0; b < 4; ++b) c = (c & 0x80u) ? ((c << 1) ^ 0x1Du) & 0xFFu : (c << 1) & 0xFFu;
    n.t[i] = static_cast<std::uint8_t>(c);
  }
  return n;
}
inline constexpr Crc8Nibbles kCrc8Nibble = make_crc8_nibbles();

constexpr unsigned crc8_byte(unsigned c, std::uint8_t byte) {
  c ^= byte;
  c = ((c << 4) & 0xFFu) ^ kCrc8Nibble.t[c >> 4];
  return ((c << 4) & 0xFFu) ^ kCrc8Nibble.t[c >> 4];
}
}  // namespace detail

/// The E2E CRC of a frame: crc8_j1850 over the data id (low byte first) and data bytes 1..dlc−1.
constexpr std::uint8_t e2e_crc(const Frame& f) {
  const std::uint16_t did = data_id(f.id);
  unsigned c = detail::crc8_byte(0xFFu, static_cast<std::uint8_t>(did & 0xFFu));
  c = detail::crc8_byte(c, static_cast<std::uint8_t>(did >> 8));
  const std::size_t dlc = f.dlc <= kMaxDlc ? f.dlc : kMaxDlc;
  // cppcheck-suppress knownConditionTrueFalse ; false positive: cppcheck 2.10 folds this constexpr function for dlc = 0 only
  for (std::size_t i = 1; i < dlc; ++i) c = detail::crc8_byte(c, f.data[i]);
  return static_cast<std::uint8_t>(c ^ 0xFFu);
}

namespace detail {
/// e2e_crc against the bit loop over the same bytes, for a frame at compile time.
constexpr bool e2e_crc_is_the_bit_loop(const Frame& f) {
  std::array<std::uint8_t, 2 + kMaxDlc> buf{};
  buf[0] = static_cast<std::uint8_t>(data_id(f.id) & 0xFFu);
  buf[1] = static_cast<std::uint8_t>(data_id(f.id) >> 8);
  std::size_t n = 2;
  for (std::size_t i = 1; i < f.dlc && i < kMaxDlc; ++i) buf[n++] = f.data[i];
  return e2e_crc(f) == crc8_j1850(buf.data(), n);
}
constexpr Frame crc_test_frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t seed) {
  Frame f;
  f.id = id;
  f.dlc = dlc;
  for (std::size_t i = 0; i < kMaxDlc; ++i) f.data[i] = static_cast<std::uint8_t>(seed * (i + 1) * 37u + i);
  return f;
}
static_assert(e2e_crc_is_the_bit_loop(crc_test_frame(0x18D00035u, 8, 1)));
static_assert(e2e_crc_is_the_bit_loop(crc_test_frame(0x18D000F0u, 8, 0xA5)));
static_assert(e2e_crc_is_the_bit_loop(crc_test_frame(0x18D0019Fu, 8, 0xFF)));
static_assert(e2e_crc_is_the_bit_loop(crc_test_frame(0x123u, 3, 7)));
static_assert(e2e_crc_is_the_bit_loop(crc_test_frame(0x7FFu, 0, 0)));
}  // namespace detail

constexpr std::uint8_t e2e_counter(const Frame& f) {
  return static_cast<std::uint8_t>(f.data[1] & 0x0Fu);
}

/// Writes the counter (low nibble of byte 1) and then the CRC (byte 0). Call after the signals.
constexpr void e2e_protect(Frame& f, std::uint8_t counter) {
  f.data[1] = static_cast<std::uint8_t>((f.data[1] & 0xF0u) | (counter & 0x0Fu));
  f.data[0] = e2e_crc(f);
}

constexpr bool e2e_crc_ok(const Frame& f) {
  return f.dlc >= 2 && f.data[0] == e2e_crc(f);
}

// ---- Bit timing ------------------------------------------------------------------------------
/// Worst-case length on the wire of a classic CAN data frame, in bits, including the maximum
/// number of stuff bits and the 3-bit interframe space (Davis, Burns, Bril & Lukkien 2007):
/// g = 34 (11-bit id) or 54 (29-bit id) bits from SOF to the end of the control field are
/// stuffable together with the 8·dlc data bits and the 15-bit CRC; one stuff bit can follow every
/// 4 bits after the first, so at most ⌊(g + 8·dlc − 1)/4⌋; then 13 bits that are never stuffed
/// (CRC delimiter, ACK slot + delimiter, 7-bit EOF, 3-bit IFS).
/// Extended, 8 bytes: 54 + 64 + 29 + 13 = 160 bits; standard, 8 bytes: 135 bits.
constexpr unsigned frame_bits_worst(std::uint8_t dlc, bool extended) {
  const unsigned g = extended ? 54u : 34u;
  const unsigned stuffable = g + 8u * dlc;
  return stuffable + (stuffable - 1u) / 4u + 13u;
}

/// Length without stuff bits (the best case), for reference.
constexpr unsigned frame_bits_unstuffed(std::uint8_t dlc, bool extended) {
  return (extended ? 54u : 34u) + 8u * dlc + 13u;
}

static_assert(frame_bits_worst(8, true) == 160);
static_assert(frame_bits_worst(8, false) == 135);
static_assert(frame_bits_worst(0, false) == 55);

}  // namespace mwd::fw::can
