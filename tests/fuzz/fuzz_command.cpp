// libFuzzer target: arbitrary command frames into the probe's command handler. Invariants: it never
// crashes; every command for this node gets an ack with a valid CRC; a negative ack never comes
// with a changed configuration; a configuration change is only accepted in IDLE; the accepted
// configuration is within range and within the bus-load budget.
#include <cstdint>
#include <cstring>

#include "mwd/fw/can/command.hpp"

namespace {
bool same(const mwd::fw::can::ProbeConfig& a, const mwd::fw::can::ProbeConfig& b) {
  return a.poll_variant == b.poll_variant && a.method == b.method && a.ref.btotal_nT == b.ref.btotal_nT &&
         a.ref.dip_deg == b.ref.dip_deg && a.ref.gtotal_g == b.ref.gtotal_g &&
         a.rates.fast_tf_ms == b.rates.fast_tf_ms && a.rates.stream_ms == b.rates.stream_ms &&
         a.rates.health_s == b.rates.health_s && a.rates.raw_ms == b.rates.raw_ms && a.mode == b.mode;
}
bool same_pipeline(const mwd::fw::can::ProbeConfig& a, const mwd::fw::can::ProbeConfig& b) {
  return a.poll_variant == b.poll_variant && a.method == b.method && a.ref.btotal_nT == b.ref.btotal_nT &&
         a.ref.dip_deg == b.ref.dip_deg && a.ref.gtotal_g == b.ref.gtotal_g;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace can = mwd::fw::can;
  can::CommandProcessor proc(3);
  can::ProbeConfig cfg;
  constexpr std::size_t kRec = 11;
  for (std::size_t off = 0; off + kRec <= size; off += kRec) {
    const std::uint8_t* p = data + off;
    can::Frame f;
    f.extended = true;
    f.id = can::make_id(can::Msg::kCommand, (p[0] & 0x80) ? static_cast<std::uint8_t>(p[0] & 0xF) : 3);
    f.dlc = (p[0] & 0x40) ? static_cast<std::uint8_t>(p[1] % 9) : 8;
    std::memcpy(f.data.data(), p + 2, 8);
    f.data[2] = static_cast<std::uint8_t>(f.data[2] % 10);  // mostly known command codes
    if (p[0] & 0x20) can::e2e_protect(f, static_cast<std::uint8_t>(p[1] & 0xF));
    const can::ProbeState state = static_cast<can::ProbeState>(p[10] % 3);
    const can::CommandOutcome o = proc.process(f, state, cfg);
    if (!o.for_us) {
      if ((f.id & 0xF) == 3) __builtin_trap();
      continue;
    }
    if (!can::e2e_crc_ok(o.ack) || o.ack.id != can::make_id(can::Msg::kCommandAck, 3)) __builtin_trap();
    if (o.result != can::AckResult::kAccepted) {
      if (o.applied || !same(o.config, cfg) || o.survey_requested) __builtin_trap();
      continue;
    }
    if (!same_pipeline(o.config, cfg) && state != can::ProbeState::kIdle) __builtin_trap();
    if (can::validate(o.config.rates) || can::bus_load(o.config.rates) > can::kBusLoadBudget)
      __builtin_trap();
    mwd::fw::PipelineConfig pc;
    pc.method = o.config.method;
    pc.ref = o.config.ref;
    if (mwd::fw::validate(pc) || o.config.poll_variant < 1 || o.config.poll_variant > 4) __builtin_trap();
    cfg = o.config;
  }
  return 0;
}
