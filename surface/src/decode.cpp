#include "mwd/surface/decode.hpp"

namespace mwd::surface {

Decoded Decoder::decode(const CandumpRecord& r, bool time_jump) {
  namespace can = fw::can;
  Decoded d;
  ++stats_.frames;
  d.msg = can::lookup(r.frame.id, r.frame.extended, d.node);
  auto done = [&](Status s) {
    d.status = s;
    ++stats_.by_status[static_cast<std::size_t>(s)];
    return d;
  };
  if (!d.msg) return done(Status::kUnknownId);
  if (r.rtr || r.fd || r.frame.dlc != d.msg->dlc) return done(Status::kLength);
  d.has_signals = true;
  if (!can::e2e_crc_ok(r.frame)) return done(Status::kCrc);
  Stream& s = streams_[static_cast<std::size_t>(d.msg->msg) * 16u + d.node];
  const std::uint8_t c = can::e2e_counter(r.frame);
  if (!s.seen) {
    if (time_jump) return done(Status::kTimeJump);
    s.seen = true;
    s.last_t_us = r.t_us;
    s.last_counter = c;
    return done(Status::kOk);
  }
  if (r.t_us < s.last_t_us) return done(Status::kStale);
  const auto diff = static_cast<std::uint8_t>((c - s.last_counter) & 0x0Fu);
  if (time_jump) {  // its content is intact: the counter moves on, the stream's time does not
    s.last_counter = c;
    return done(Status::kTimeJump);
  }
  if (diff == 0) return done(Status::kRepeat);
  s.last_t_us = r.t_us;
  s.last_counter = c;
  if (diff == 1) return done(Status::kOk);
  d.lost = static_cast<std::uint8_t>(diff - 1u);
  stats_.lost += d.lost;
  return done(Status::kCounterGap);
}

}  // namespace mwd::surface
