// The calibration blob: what the probe keeps in flash. Fixed size, little-endian regardless of the
// host, every number IEEE-754 binary32, closed by a CRC-32. Layout (byte offsets; docs/calibration.md):
//
//     0   4  magic "MWDC"
//     4   2  u16 version (1)
//     6   2  u16 payload length (288)
//     8   4  u32 serial
//    12   4  f32 temp_ref_c
//    16   4  f32 temp_min_c
//    20   4  f32 temp_max_c
//    24   1  u8  ratiometric (0 or 1)
//    25   3  pad (0)
//    28   4  f32 vsup_nominal_v
//    32  48  f32 accel bias   [axis x,y,z][c0..c3]  (g)
//    80  48  f32 accel scale  [axis x,y,z][c0..c3]
//   128  36  f32 accel misalignment, 3×3 row-major
//   164  48  f32 mag bias     [axis x,y,z][c0..c3]  (nT)
//   212  48  f32 mag scale    [axis x,y,z][c0..c3]
//   260  36  f32 mag misalignment, 3×3 row-major
//   296   4  u32 CRC-32/IEEE of bytes 0..295
//   300      end
//
// A refused blob (anything but kOk) leaves the output untouched; the firmware then runs on the
// identity calibration and flags every frame UNCALIBRATED.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "mwd/algo/calibration.hpp"
#include "mwd/fw/crc.hpp"

namespace mwd::fw {

inline constexpr std::uint8_t kCalibBlobMagic[4] = {'M', 'W', 'D', 'C'};
inline constexpr std::uint16_t kCalibBlobVersion = 1;
inline constexpr std::size_t kCalibBlobHeaderSize = 8;
/// serial, 3 temperatures, ratiometric + pad, vsup, and per triad 12 bias + 12 scale + 9 misalignment.
inline constexpr std::size_t kCalibBlobPayloadSize = 4 + 3 * 4 + 4 + 4 + 2 * (12 + 12 + 9) * 4;
inline constexpr std::size_t kCalibBlobSize = kCalibBlobHeaderSize + kCalibBlobPayloadSize + 4;
static_assert(kCalibBlobPayloadSize == 288 && kCalibBlobSize == 300, "blob layout changed: update the docs");
/// The largest blob file a host tool reads: a flash sector's dump (the blob, then the sector's rest).
inline constexpr std::size_t kCalibBlobMaxFile = 4096;

enum class BlobStatus : std::uint8_t { kOk, kTooShort, kBadMagic, kBadVersion, kBadLength, kBadCrc, kBadValue };

inline const char* to_string(BlobStatus s) {
  switch (s) {
    case BlobStatus::kOk: return "ok";
    case BlobStatus::kTooShort: return "too short";
    case BlobStatus::kBadMagic: return "bad magic";
    case BlobStatus::kBadVersion: return "unsupported version";
    case BlobStatus::kBadLength: return "bad payload length";
    case BlobStatus::kBadCrc: return "bad CRC";
    case BlobStatus::kBadValue: return "bad value";
  }
  return "?";
}

namespace detail {

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4, "binary32 float required");

/// Little-endian writer into a buffer known to be large enough.
class BlobWriter {
 public:
  explicit BlobWriter(std::uint8_t* p) : p_(p) {}
  void u8(std::uint8_t v) { p_[n_++] = v; }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu));
  }
  void f32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
  std::size_t size() const { return n_; }

 private:
  std::uint8_t* p_;
  std::size_t n_ = 0;
};

/// Little-endian reader from a buffer known to be large enough.
class BlobReader {
 public:
  BlobReader(const std::uint8_t* p, std::size_t at) : p_(p), n_(at) {}
  std::uint8_t u8() { return p_[n_++]; }
  std::uint16_t u16() {
    const unsigned lo = u8();
    const unsigned hi = u8();
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(u8()) << (8 * i);
    return v;
  }
  float f32() {
    const std::uint32_t bits = u32();
    float v = 0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

template <class T>
void write_triad(BlobWriter& w, const algo::TriadCal<T>& t) {
  for (const auto& p : t.bias)
    for (const T& c : p.c) w.f32(static_cast<float>(c));
  for (const auto& p : t.scale)
    for (const T& c : p.c) w.f32(static_cast<float>(c));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) w.f32(static_cast<float>(t.misalignment(i, j)));
}

inline void read_triad(BlobReader& r, algo::TriadCal<float>& t) {
  for (auto& p : t.bias)
    for (float& c : p.c) c = r.f32();
  for (auto& p : t.scale)
    for (float& c : p.c) c = r.f32();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t.misalignment(i, j) = r.f32();
}

inline std::uint16_t load_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(static_cast<unsigned>(p[0]) | (static_cast<unsigned>(p[1]) << 8));
}

}  // namespace detail

/// Writes `cal` as a blob of kCalibBlobSize bytes into buf. Returns the bytes written, or 0 if cap is
/// smaller than kCalibBlobSize. Every number is rounded to binary32; nothing is checked (a calibration
/// failing algo::check_calibration gives a blob that deserialize_calibration refuses as kBadValue).
template <class T>
std::size_t serialize_calibration(const algo::Calibration<T>& cal, std::uint8_t* buf, std::size_t cap) {
  if (buf == nullptr || cap < kCalibBlobSize) return 0;
  detail::BlobWriter w(buf);
  for (std::uint8_t b : kCalibBlobMagic) w.u8(b);
  w.u16(kCalibBlobVersion);
  w.u16(static_cast<std::uint16_t>(kCalibBlobPayloadSize));
  w.u32(cal.serial);
  w.f32(static_cast<float>(cal.temp_ref_c));
  w.f32(static_cast<float>(cal.temp_min_c));
  w.f32(static_cast<float>(cal.temp_max_c));
  w.u8(cal.ratiometric ? 1 : 0);
  w.u8(0);
  w.u8(0);
  w.u8(0);
  w.f32(static_cast<float>(cal.vsup_nominal_v));
  detail::write_triad(w, cal.accel);
  detail::write_triad(w, cal.mag);
  w.u32(crc32_ieee(buf, w.size()));
  return w.size();
}

/// Reads a blob. Checks, in this order: at least the 8-byte header (kTooShort), magic (kBadMagic),
/// version (kBadVersion), payload length (kBadLength), the whole blob present (kTooShort), CRC
/// (kBadCrc), then the values (kBadValue: ratiometric not 0/1, pad not 0, or algo::check_calibration
/// failing). Bytes after the blob (len > kCalibBlobSize, e.g. the rest of a flash sector) are ignored.
/// On anything but kOk, `out` is left untouched. On kBadValue, `issue` (if given) names the value:
/// check_calibration's key path, or "ratiometric" / "padding" for the flag byte and the 3 after it.
template <class T>
BlobStatus deserialize_calibration(const std::uint8_t* buf, std::size_t len, algo::Calibration<T>& out,
                                   algo::CalibrationIssue* issue = nullptr) {
  if (buf == nullptr || len < kCalibBlobHeaderSize) return BlobStatus::kTooShort;
  if (std::memcmp(buf, kCalibBlobMagic, sizeof kCalibBlobMagic) != 0) return BlobStatus::kBadMagic;
  if (detail::load_u16(buf + 4) != kCalibBlobVersion) return BlobStatus::kBadVersion;
  if (detail::load_u16(buf + 6) != kCalibBlobPayloadSize) return BlobStatus::kBadLength;
  if (len < kCalibBlobSize) return BlobStatus::kTooShort;
  constexpr std::size_t kCrcAt = kCalibBlobSize - 4;
  detail::BlobReader crc_reader(buf, kCrcAt);
  if (crc_reader.u32() != crc32_ieee(buf, kCrcAt)) return BlobStatus::kBadCrc;

  detail::BlobReader r(buf, kCalibBlobHeaderSize);
  algo::Calibration<float> c;
  c.serial = r.u32();
  c.temp_ref_c = r.f32();
  c.temp_min_c = r.f32();
  c.temp_max_c = r.f32();
  const std::uint8_t ratiometric = r.u8();
  const std::uint8_t pad0 = r.u8(), pad1 = r.u8(), pad2 = r.u8();
  if (ratiometric > 1 || (pad0 | pad1 | pad2) != 0) {
    if (issue != nullptr)
      *issue = ratiometric > 1 ? algo::CalibrationIssue{"ratiometric", -1, -1, "must be 0 or 1"}
                               : algo::CalibrationIssue{"padding", -1, -1, "the 3 bytes after ratiometric must be 0"};
    return BlobStatus::kBadValue;
  }
  c.ratiometric = ratiometric != 0;
  c.vsup_nominal_v = r.f32();
  detail::read_triad(r, c.accel);
  detail::read_triad(r, c.mag);
  const algo::CalibrationIssue bad = algo::check_calibration(c);
  if (!bad.ok()) {
    if (issue != nullptr) *issue = bad;
    return BlobStatus::kBadValue;
  }
  out = c.cast<T>();
  return BlobStatus::kOk;
}

/// "key[row][col]: what[ at T C]" of an issue (the indices when ≥ 0; 0..99; the temperature, with one
/// decimal, when the issue has one), into buf (terminated and cut to fit when n ≥ 1; nothing written
/// when n is 0). No library formatting: the MCU images use it too.
inline void format_issue(const algo::CalibrationIssue& i, char* buf, std::size_t n) {
  if (buf == nullptr || n == 0) return;
  std::size_t at = 0;
  auto put = [&](const char* s) {
    for (; s != nullptr && *s != '\0' && at + 1 < n; ++s) buf[at++] = *s;
  };
  auto index = [&](int v) {
    if (v < 0) return;
    if (v > 99) v = 99;  // check_calibration's indices are 0..3
    char d[3] = {static_cast<char>('0' + (v / 10) % 10), static_cast<char>('0' + v % 10), '\0'};
    put("[");
    put(v >= 10 ? d : d + 1);
    put("]");
  };
  put(i.ok() ? "(no issue)" : i.key);
  index(i.row);
  index(i.col);
  if (!i.ok()) {
    put(": ");
    put(i.what);
  }
  if (!i.ok() && i.at_temp) {
    const bool minus = i.temp_tenths < 0;
    std::uint32_t tenths = minus ? 0u - static_cast<std::uint32_t>(i.temp_tenths) : static_cast<std::uint32_t>(i.temp_tenths);
    char d[16];
    std::size_t k = sizeof d;
    d[--k] = '\0';
    d[--k] = static_cast<char>('0' + tenths % 10);
    d[--k] = '.';
    tenths /= 10;
    do {
      d[--k] = static_cast<char>('0' + tenths % 10);
      tenths /= 10;
    } while (tenths != 0 && k > 1);  // at most 10 digits: d holds them
    if (minus) d[--k] = '-';
    put(" at ");
    put(d + k);
    put(" C");
  }
  buf[at] = '\0';  // at < n: put stops at n − 1
}

}  // namespace mwd::fw
