// libFuzzer target: arbitrary frames (id, flags, dlc, data, timestamp) through the decoder's checks
// and signal decoding; a frame re-packed from its decoded values must decode to the same values.
#include <cstdint>
#include <cstring>
#include <string>

#include "mwd/fw/can/messages.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace can = mwd::fw::can;
  using namespace mwd::surface;
  Decoder dec;
  std::string out;
  constexpr std::size_t kRec = 16;
  for (std::size_t off = 0; off + kRec <= size; off += kRec) {
    const std::uint8_t* p = data + off;
    CandumpRecord r;
    std::uint32_t id = 0;
    std::memcpy(&id, p, 4);
    const std::uint8_t flags = p[4];
    r.frame.extended = (flags & 1) != 0;
    // Most ids near ours, so the deep paths are reached.
    if (flags & 2) id = can::kIdBase | (id & 0xFFFu);
    r.frame.id = id & (r.frame.extended ? can::kExtIdMask : can::kStdIdMask);
    r.rtr = (flags & 4) != 0;
    r.fd = (flags & 8) != 0;
    r.frame.dlc = static_cast<std::uint8_t>(p[5] % 9);
    std::memcpy(r.frame.data.data(), p + 6, 8);
    r.t_us = static_cast<std::int64_t>(p[14]) * 1000 + static_cast<std::int64_t>(off);
    if (flags & 16) can::e2e_protect(r.frame, static_cast<std::uint8_t>(p[15] & 0xF));
    std::snprintf(r.iface, sizeof r.iface, "can%u", static_cast<unsigned>(p[15] >> 4));
    const Decoded d = dec.decode(r);
    append_jsonl(out, r, d);
    if (d.msg && d.has_signals) {
      const can::MessageDef& m = *d.msg;
      double v[64] = {};
      for (std::uint8_t i = 0; i < m.nsig; ++i) v[i] = can::unpack(m, i, r.frame);
      const can::Frame again = can::pack(m.msg, d.node, can::e2e_counter(r.frame), v, m.nsig);
      const std::int32_t mux = can::mux_value(m, r.frame);
      for (std::uint8_t i = 2; i < m.nsig; ++i) {
        const can::SignalDef& s = m.sig[i];
        if (!can::signal_active(s, mux)) continue;
        const double want = v[i] < s.min ? s.min : v[i] > s.max ? s.max : v[i];
        const double got = can::unpack(m, i, again);
        if (got - want > s.factor || want - got > s.factor) __builtin_trap();
      }
      if (!can::e2e_crc_ok(again)) __builtin_trap();
    }
    if (out.size() > 65536) out.clear();
  }
  return 0;
}
