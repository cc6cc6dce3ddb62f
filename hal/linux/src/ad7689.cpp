#include "mwd/hal/linux/ad7689.hpp"

namespace mwd::hal::linux_hal {

using namespace ad7689;

Status Ad7689::init() {
  initialized_ = false;
  if (cfg_.incc != Incc::kUnipolarGnd && cfg_.incc != Incc::kUnipolarCom) return Status::kInvalid;
  switch (cfg_.ref) {
    case Ref::kInternal2V5:
    case Ref::kInternal4V096:
    case Ref::kExternalTemp:
    case Ref::kExternalTempBuffered:
    case Ref::kExternal:
    case Ref::kExternalBuffered: break;
    default: return Status::kInvalid;  // 100, 101: reserved
  }
  if (cfg_.conversion_wait_ns < 0 || cfg_.eoc_timeout_ns <= 0) return Status::kInvalid;
  selected_ = 0;
  conversion_pending_ = false;  // unknown: the first wait is a plain tCONV from now
  last_cnv_ns_ = clock_.now_ns();
  initialized_ = true;
  const Status s = resync(0);
  if (s != Status::kOk) initialized_ = false;
  return s;
}

Status Ad7689::resync(std::uint8_t inx) {
  ++resyncs_;
  synced_ = false;
  reg_known_ = false;
  in_flight_known_ = false;
  std::uint16_t dummy = 0;
  for (int i = 0; i < 2; ++i) {
    const Status s = cycle(true, cfg_for(inx), dummy);
    if (s != Status::kOk) return s;
  }
  synced_ = true;
  return Status::kOk;
}

Status Ad7689::wait_conversion() {
  if (!conversion_pending_) return Status::kOk;
  conversion_pending_ = false;
  if (eoc_) {
    const std::int64_t deadline = clock_.now_ns() + cfg_.eoc_timeout_ns;
    for (;;) {
      const std::int64_t left = deadline - clock_.now_ns();
      if (left <= 0) return Status::kTimeout;
      Edge e = Edge::kRising;
      std::int64_t t = 0;
      const Status s = eoc_->wait_edge(left, e, t);
      if (s == Status::kNoData || s == Status::kTimeout) return Status::kTimeout;
      if (s != Status::kOk) return s;
      if (e == Edge::kFalling) return Status::kOk;
    }
  }
  clock_.wait_until_ns(last_cnv_ns_ + cfg_.conversion_wait_ns);
  return Status::kOk;
}

Status Ad7689::cycle(bool write, std::uint16_t cfg, std::uint16_t& data) {
  if (Status s = wait_conversion(); s != Status::kOk) {
    synced_ = false;
    return s;
  }
  // DIN: CFG[13:0] MSB first on the first 14 SCK edges, then zeros. Keep = all zeros (CFG bit 0).
  const std::uint16_t din = write ? static_cast<std::uint16_t>((cfg & kCfgMask) << 2) : std::uint16_t{0};
  tx_ = {static_cast<std::uint8_t>(din >> 8), static_cast<std::uint8_t>(din & 0xFFu), 0, 0};
  rx_ = {};
  const std::size_t len = cfg_.readback ? 4 : 2;
  if (cnv_ && cnv_->set(false) != Status::kOk) {
    synced_ = false;
    return Status::kIoError;
  }
  const Status ts = spi_.transfer(tx_.data(), rx_.data(), len);
  // CNV↑ (the CS rising edge, or the CNV line): the next conversion starts now.
  if (cnv_ && cnv_->set(true) != Status::kOk) {
    synced_ = false;
    return Status::kIoError;
  }
  last_cnv_ns_ = clock_.now_ns();
  conversion_pending_ = true;
  ++transfers_;
  if (ts != Status::kOk) {
    synced_ = false;  // what the chip latched is unknown
    return ts == Status::kInvalid ? Status::kInvalid : Status::kIoError;
  }
  data = static_cast<std::uint16_t>(rx_[0] << 8 | rx_[1]);
  const std::uint16_t result_cfg = in_flight_;
  const bool result_known = in_flight_known_;
  in_flight_ = reg_;
  in_flight_known_ = reg_known_;
  if (write) {  // loaded at the end of the conversion just started
    reg_ = static_cast<std::uint16_t>(cfg & kCfgMask);
    reg_known_ = true;
  }
  if (cfg_.readback && result_known && (result_cfg & kRbNoReadback) == 0) {
    const auto rb = static_cast<std::uint16_t>((rx_[2] << 8 | rx_[3]) >> 2);
    // Bit 13 (the overwrite bit) is not compared: what it reads back as is not documented.
    if ((rb & 0x1FFFu) != (result_cfg & 0x1FFFu)) {
      ++readback_errors_;
      synced_ = false;
      return Status::kCorrupt;
    }
  }
  return Status::kOk;
}

Status Ad7689::select(std::uint8_t mux_address) {
  if (!initialized_ || mux_address >= kChannels) return Status::kInvalid;
  selected_ = mux_address;
  if (!synced_) return resync(mux_address);
  if (reg_known_ && reg_ == cfg_for(mux_address)) return Status::kOk;
  std::uint16_t discard = 0;
  return cycle(true, cfg_for(mux_address), discard);
}

Status Ad7689::convert(std::int32_t& code) {
  if (!initialized_) return Status::kInvalid;
  const std::uint16_t want = cfg_for(selected_);
  std::uint16_t data = 0;
  if (!synced_) {
    if (Status s = resync(selected_); s != Status::kOk) return s;
  } else if (!reg_known_ || reg_ != want) {
    if (Status s = cycle(true, want, data); s != Status::kOk) return s;
  }
  // Transfer 1: discards the pending result; its end samples the selected input.
  if (Status s = cycle(false, 0, data); s != Status::kOk) return s;
  const std::int64_t t_sample = last_cnv_ns_;
  if (in_flight_ != want || !in_flight_known_) {  // cannot happen by construction; belt and braces
    synced_ = false;
    return Status::kCorrupt;
  }
  // Transfer 2: reads that result (and starts a spare conversion of the same input).
  if (Status s = cycle(false, 0, data); s != Status::kOk) return s;
  code = data;
  last_sample_ns_ = t_sample;
  return Status::kOk;
}

}  // namespace mwd::hal::linux_hal
