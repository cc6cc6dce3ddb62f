// libFuzzer target: the value parsers behind command-line options: --fault (sim::parse_fault) and
// --order (fw::parse_poll_order), one input line each. Invariants: an accepted fault has a known
// kind and channel and 0 <= t0 < t1, finite; an accepted order holds gx..mz, no channel twice, at
// most 8 slots, and written back as names parses to the same order; refusals carry a reason.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mwd/fw/poll_sequence.hpp"
#include "mwd/sim/scenario.hpp"

namespace {
[[noreturn]] void fail(const char* what, const std::string& s) {
  std::fprintf(stderr, "invariant violated: %s: '%s'\n", what, s.c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fw = mwd::fw;
  namespace algo = mwd::algo;
  const std::string all(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  while (start <= all.size()) {
    std::size_t nl = all.find('\n', start);
    if (nl == std::string::npos) nl = all.size();
    const std::string s = all.substr(start, nl - start);
    start = nl + 1;
    mwd::sim::Fault f;
    f.t0_s = -7;
    if (const char* why = mwd::sim::parse_fault(s, f)) {
      if (!*why) fail("fault refused without reason", s);
      if (f.t0_s != -7) fail("refused fault changed the output", s);
    } else {
      if (!std::isfinite(f.t0_s) || f.t0_s < 0 || !(f.t1_s > f.t0_s)) fail("accepted fault with a bad window", s);
      if (std::string(mwd::sim::to_string(f.kind)) == "?") fail("accepted fault of unknown kind", s);
      if (algo::index(f.channel) < 0 || algo::index(f.channel) >= static_cast<int>(algo::kNumChannels))
        fail("accepted fault on unknown channel", s);
    }
    fw::PollSequence p;
    p.count = 99;
    if (const char* why = fw::parse_poll_order(s, p)) {
      if (!*why) fail("order refused without reason", s);
      if (p.count != 99) fail("refused order changed the output", s);
    } else {
      if (p.count > algo::kNumChannels || (p.mask() & algo::kSensorMask) != algo::kSensorMask)
        fail("accepted order without gx..mz", s);
      std::string names;
      std::uint8_t seen = 0;
      for (std::uint8_t i = 0; i < p.count; ++i) {
        if (seen & algo::bit(p.slot[i])) fail("accepted order with a channel twice", s);
        seen = static_cast<std::uint8_t>(seen | algo::bit(p.slot[i]));
        if (i) names += ',';
        names += algo::kChannelNames[static_cast<std::size_t>(algo::index(p.slot[i]))];
      }
      fw::PollSequence q;
      if (fw::parse_poll_order(names, q) || q.count != p.count) fail("order round trip", names);
      for (std::uint8_t i = 0; i < p.count; ++i)
        if (q.slot[i] != p.slot[i]) fail("order round trip", names);
    }
  }
  return 0;
}
