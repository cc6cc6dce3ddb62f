// libFuzzer target: arbitrary bytes as a sample log through the frame assembler (what
// `mwd-sim replay --input` reads). Invariants: a refused log has a message naming its line and no
// frame; an accepted one has a poll order holding gx..mz once each; every frame's present values
// are finite and within the physical envelope, its seq counts up, and every row
// problem is reported with a line number and flags its frame; a clean log (no bad row, every frame
// complete) written back with write_sample_row reads back to the very same frames.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "mwd/sim/sample_log.hpp"

namespace {

namespace algo = mwd::algo;
using Frame = algo::FrameSamples<double>;

struct Parsed {
  bool ok = false;
  std::string fatal;
  std::vector<algo::Channel> order;
  std::vector<Frame> frames;
  std::size_t bad_rows = 0;
};

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "invariant violated: %s\n", what);
  std::abort();
}

Parsed parse(const std::uint8_t* data, std::size_t size) {
  Parsed p;
  std::FILE* f = size ? fmemopen(const_cast<std::uint8_t*>(data), size, "rb") : std::tmpfile();
  if (!f) std::abort();
  mwd::sim::FrameAssembler fa(f);
  p.ok = fa.start();
  if (!p.ok) {
    p.fatal = fa.fatal_error();
    std::fclose(f);
    return p;
  }
  p.order = fa.poll_order();
  std::uint8_t want = 0;
  for (auto c : p.order) {
    if (want & algo::bit(c)) fail("a channel twice in the poll order");
    want = static_cast<std::uint8_t>(want | algo::bit(c));
  }
  if ((want & algo::kSensorMask) != algo::kSensorMask) fail("poll order without all of gx..mz");
  Frame fr;
  while (fa.next(fr)) {
    if (fr.seq != p.frames.size()) fail("seq does not count up");
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const auto c = static_cast<algo::Channel>(i);
      if (!fr.has(c)) continue;
      if (!std::isfinite(fr[c])) fail("non-finite value accepted");
      const double lim = i < 3 ? 50.0 : i < 6 ? 1.0e6 : 1000.0;
      if (std::fabs(fr[c]) > lim) fail("absurd magnitude accepted");
    }
    if ((fr.present & want) != want && !(fr.flags & algo::kFlagMissing)) fail("incomplete frame not MISSING");
    for (const auto& is : fa.issues()) {
      if (is.line == 0 || is.what.empty()) fail("a row issue without line or text");
      if (!(fr.flags & (algo::kFlagBadInput | algo::kFlagTimeOrder))) fail("a row issue left its frame unflagged");
    }
    fa.issues().clear();
    p.frames.push_back(fr);
    if (p.frames.size() > 100000) break;
  }
  p.bad_rows = fa.bad_rows();
  std::fclose(f);
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Parsed p = parse(data, size);
  if (!p.ok) {
    if (p.fatal.rfind("line ", 0) != 0) fail("a refused log without 'line N:' message");
    return 0;
  }
  // Round trip of a clean log: every frame complete, no bad row, timestamps small enough that
  // 9 decimals of seconds are exact nanoseconds.
  if (p.bad_rows != 0 || p.frames.empty()) return 0;
  std::uint8_t want = 0;
  for (auto c : p.order) want = static_cast<std::uint8_t>(want | algo::bit(c));
  for (const Frame& fr : p.frames) {
    if ((fr.present & want) != want || (fr.flags & algo::kFlagMissing)) return 0;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const auto c = static_cast<algo::Channel>(i);
      if (fr.has(c) && std::llabs(fr.t(c)) > 1000000000000000LL) return 0;
    }
  }
  char* buf = nullptr;
  std::size_t len = 0;
  std::FILE* out = open_memstream(&buf, &len);
  mwd::sim::write_samples_header(out);
  for (const Frame& fr : p.frames) {
    // Every channel the frame holds: the poll order's, then any other (a later frame may carry a
    // channel the first one lacked, vsup or temp say; the assembler keeps it). In time order (the
    // original order: clean means monotone), ties in poll order, the poll order's first channel first.
    std::vector<algo::Channel> rows = p.order;
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const auto c = static_cast<algo::Channel>(i);
      if (fr.has(c) && !(want & algo::bit(c))) rows.push_back(c);
    }
    for (std::size_t i = 1; i < rows.size(); ++i)
      for (std::size_t k = i; k > 0 && fr.t(rows[k]) < fr.t(rows[k - 1]); --k) std::swap(rows[k], rows[k - 1]);
    for (auto c : rows) mwd::sim::write_sample_row(out, fr.t(c), c, fr[c], fr.flags);
  }
  std::fclose(out);
  const Parsed q = parse(reinterpret_cast<const std::uint8_t*>(buf), len);
  if (!q.ok || q.bad_rows != 0) fail("a clean log written back is refused or has bad rows");
  if (q.order != p.order || q.frames.size() != p.frames.size()) fail("round trip: other poll order or frames");
  for (std::size_t k = 0; k < p.frames.size(); ++k) {
    const Frame &a = p.frames[k], &b = q.frames[k];
    if (a.present != b.present || a.flags != b.flags || a.seq != b.seq) fail("round trip: other frame");
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const auto c = static_cast<algo::Channel>(i);
      if (a.has(c) && (std::memcmp(&a[c], &b[c], sizeof(double)) != 0 || a.t(c) != b.t(c)))
        fail("round trip: other value");
    }
  }
  std::free(buf);
  return 0;
}
