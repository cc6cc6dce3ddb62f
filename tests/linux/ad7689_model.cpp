#include "ad7689_model.hpp"

namespace mwd::test {

Ad7689Cfg Ad7689Cfg::decode(std::uint16_t w14) {
  Ad7689Cfg c;
  c.word = static_cast<std::uint16_t>(w14 & 0x3FFFu);
  c.overwrite = (w14 >> 13) & 1u;
  c.incc = static_cast<std::uint8_t>((w14 >> 10) & 7u);
  c.inx = static_cast<std::uint8_t>((w14 >> 7) & 7u);
  c.full_bw = (w14 >> 6) & 1u;
  c.ref = static_cast<std::uint8_t>((w14 >> 3) & 7u);
  c.seq = static_cast<std::uint8_t>((w14 >> 1) & 3u);
  c.readback = (w14 & 1u) == 0;
  return c;
}

std::uint8_t Ad7689Model::next_channel() {
  const Ad7689Cfg c = Ad7689Cfg::decode(reg_);
  if (c.incc == 3) return kTempChannel;
  if (c.seq == 2 || c.seq == 3) {  // scan IN0..INx (then the temperature sensor for 10)
    const std::uint8_t last = c.inx;
    std::uint8_t ch = seq_pos_;
    const std::uint8_t n = static_cast<std::uint8_t>(last + 1u + (c.seq == 2 ? 1u : 0u));
    seq_pos_ = static_cast<std::uint8_t>((seq_pos_ + 1u) % n);
    return ch > last ? kTempChannel : ch;
  }
  return c.inx;
}

hal::Status Ad7689Model::transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len) {
  if (fail_next_ > 0) {
    --fail_next_;
    return hal::Status::kIoError;
  }
  if (len == 0 || !tx || !rx) return hal::Status::kInvalid;
  bool protocol_error = false;
  auto flag = [&](Ad7689Error e) {
    errors_.push_back(e);
    protocol_error = true;
  };
  const std::int64_t now = clock_ ? clock_->now_ns() : 0;
  Ad7689ModelTransfer rec;
  rec.len = len;
  rec.t_ns = now;
  if (len != 2 && len != 4) flag(Ad7689Error::kBadLength);

  // DIN first (tx may alias rx): the CFG word is the first 14 bits.
  const std::uint16_t din16 = static_cast<std::uint16_t>(tx[0] << 8 | (len > 1 ? tx[1] : 0u));
  const auto din14 = static_cast<std::uint16_t>(din16 >> 2);
  rec.din14 = din14;
  const bool enough_bits = len * 8 >= 14;

  // End of the conversion in progress (the model requires tCONV to have passed): the pending CFG
  // is loaded at this EOC and the mux/acquisition follows it from here on.
  const bool too_soon = clock_ && converting_ && now - last_cnv_ns_ < tconv_ns_;
  if (too_soon) flag(Ad7689Error::kReadDuringConversion);
  if (pending_valid_) {
    reg_ = pending_;
    pending_valid_ = false;
    seq_pos_ = 0;
  }
  converting_ = false;

  // SDO: result MSB first, then the CFG it was converted with (if its RB = 0), then zeros.
  std::uint64_t out = 0;  // left-aligned in 32 bits
  const std::uint16_t data = last_.valid ? last_.code : 0;
  std::uint16_t rbcfg = last_.cfg;
  if (corrupt_readback_ && last_.valid) {
    rbcfg = static_cast<std::uint16_t>(rbcfg ^ (7u << 7));
    corrupt_readback_ = false;
  }
  out |= static_cast<std::uint64_t>(data) << 16;
  if (last_.valid && (last_.cfg & 1u) == 0) out |= static_cast<std::uint64_t>(rbcfg & 0x3FFFu) << 2;
  if (too_soon) out = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < len; ++i)
    rx[i] = i < 4 ? static_cast<std::uint8_t>((out >> (24 - 8 * i)) & 0xFFu) : std::uint8_t{0};
  rec.data = too_soon ? std::uint16_t{0xFFFF} : data;

  // The CFG word: taken with the overwrite bit (and at least 14 SCKs); loaded at the next EOC.
  if (enough_bits && (din14 & 0x2000u)) {
    const Ad7689Cfg c = Ad7689Cfg::decode(din14);
    if (c.ref == 4 || c.ref == 5) flag(Ad7689Error::kReservedRef);
    writes_.push_back(c);
    pending_ = din14;
    pending_valid_ = true;
    rec.wrote = true;
  } else if (din14 != 0) {
    flag(Ad7689Error::kCfgWithoutOverwrite);
  }

  // CS↑ = CNV↑: a conversion starts with the register in use now.
  const std::uint8_t ch = next_channel();
  last_.valid = true;
  last_.cfg = reg_;
  last_.code = ch == kTempChannel ? temp_code_ : fn_(ch);
  last_cnv_ns_ = clock_ ? clock_->now_ns() : 0;
  converting_ = true;
  ++conversions_;
  rec.converted = ch;
  log_.push_back(rec);
  return (protocol_error && strict_) ? hal::Status::kInvalid : hal::Status::kOk;
}

}  // namespace mwd::test
