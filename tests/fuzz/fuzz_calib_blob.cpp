// libFuzzer target: arbitrary bytes as the calibration blob (flash, `--calib-blob`) through
// fw::deserialize_calibration for float, double and Q31.32. Invariants: a refused blob leaves the
// output untouched; an accepted one passes algo::check_calibration, has finite numbers only (in
// Q31.32: none at a rail), gives
// the same status for every scalar, and serialises back to the very bytes it was read from; a
// single flipped bit in an accepted blob is refused (the CRC).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "mwd/algo/fixed.hpp"
#include "mwd/fw/calib_blob.hpp"

namespace {

namespace algo = mwd::algo;
namespace fw = mwd::fw;

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "invariant violated: %s\n", what);
  std::abort();
}

/// Finite: for Q31.32, not at a rail (a value the fixed-point probe could not hold).
bool fin(double v) { return std::isfinite(v); }
bool fin(float v) { return std::isfinite(v); }
bool fin(algo::Q32 v) { return !v.saturated(); }

template <class T>
bool all_finite(const algo::TriadCal<T>& t) {
  for (const auto& p : t.bias)
    for (const T& c : p.c)
      if (!fin(c)) return false;
  for (const auto& p : t.scale)
    for (const T& c : p.c)
      if (!fin(c)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!fin(t.misalignment(i, j))) return false;
  return true;
}

template <class T>
fw::BlobStatus check(const std::uint8_t* data, std::size_t size) {
  algo::Calibration<T> sentinel = algo::Calibration<T>::identity();
  sentinel.serial = 0xDEADBEEF;
  sentinel.temp_ref_c = T(12.5);
  algo::Calibration<T> out = sentinel;
  const fw::BlobStatus st = fw::deserialize_calibration<T>(data, size, out);
  if (st != fw::BlobStatus::kOk) {
    if (out.serial != sentinel.serial || !(out.temp_ref_c == sentinel.temp_ref_c)) fail("refused blob changed out");
    if (std::strcmp(fw::to_string(st), "?") == 0) fail("unnamed status");
    return st;
  }
  if (!all_finite(out.accel) || !all_finite(out.mag) || !fin(out.temp_ref_c) || !fin(out.temp_min_c) ||
      !fin(out.temp_max_c) || !fin(out.vsup_nominal_v))
    fail("accepted blob with a non-finite number");
  return st;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fw::BlobStatus sf = check<float>(data, size);
  const fw::BlobStatus sd = check<double>(data, size);
  const fw::BlobStatus sq = check<algo::Q32>(data, size);
  if (sf != sd || sf != sq) fail("float, double and Q31.32 disagree");
  if (sf != fw::BlobStatus::kOk) return 0;
  algo::Calibration<float> c;
  if (fw::deserialize_calibration<float>(data, size, c) != fw::BlobStatus::kOk) fail("not repeatable");
  if (!algo::check_calibration(c).ok()) fail("accepted blob fails check_calibration");
  std::uint8_t again[fw::kCalibBlobSize];
  if (fw::serialize_calibration(c, again, sizeof again) != fw::kCalibBlobSize) fail("serialise size");
  if (std::memcmp(again, data, fw::kCalibBlobSize) != 0) fail("accepted blob does not serialise back to its bytes");
  std::uint8_t flipped[fw::kCalibBlobSize];
  for (std::size_t bit = 0; bit < fw::kCalibBlobSize * 8; bit += 37) {
    std::memcpy(flipped, data, sizeof flipped);
    flipped[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    algo::Calibration<float> d;
    if (fw::deserialize_calibration<float>(flipped, sizeof flipped, d) == fw::BlobStatus::kOk)
      fail("a blob with a flipped bit accepted");
  }
  return 0;
}
