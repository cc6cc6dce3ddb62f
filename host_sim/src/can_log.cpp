#include "mwd/sim/can_log.hpp"

#include <cmath>

namespace mwd::sim {

namespace can = fw::can;

CanLogWriter::CanLogWriter(std::FILE* out, std::uint8_t node, const std::string& iface, const Scenario& sc,
                           double frame_period_s)
    : out_(out),
      iface_(iface),
      sc_(sc),
      frame_ns_(static_cast<std::int64_t>(std::llround(frame_period_s * 1e9))),
      sched_(node, can::Rates{}) {}

void CanLogWriter::on_frame(const fw::FrameResult& r, const fw::SamplerCounters& c, bool calibrated) {
  const std::int64_t now_ns = r.t_ref_ns_bounded() + frame_ns_;
  can::Health h;
  h.state = can::ProbeState::kSampling;
  h.calibrated = calibrated;
  h.supply_v = sc_.vsup_v;
  h.temp_c = sc_.temp_c + sc_.temp_rate_c_s * r.t_s();
  h.overruns = c.overruns;
  h.dropped_conversions = c.dropped;
  sched_.tick(now_ns, &r, h, nullptr, q_);
  drain(now_ns);
  now_ns_ = now_ns;
}

void CanLogWriter::on_survey(const fw::SurveyRecord& s) {
  sched_.send_survey(s, q_);
  drain(now_ns_);
}

void CanLogWriter::on_dynamics(const fw::DynamicsRecord& d) {
  sched_.send_dynamics(d, q_);
  drain(now_ns_);
}

void CanLogWriter::drain(std::int64_t now_ns) {
  constexpr std::int64_t kBitNs = 1000000000LL / can::kDefaultBitrate;
  can::Frame f;
  while (q_.pop(f)) {
    const std::int64_t start = bus_free_ns_ > now_ns ? bus_free_ns_ : now_ns;
    const std::int64_t end =
        start + static_cast<std::int64_t>(can::frame_bits_worst(f.dlc, f.extended)) * kBitNs;
    bus_free_ns_ = end;
    const std::int64_t t_us = kEpochUs + end / 1000;
    std::fprintf(out_, "(%lld.%06lld) %s %08X#", static_cast<long long>(t_us / 1000000),
                 static_cast<long long>(t_us % 1000000), iface_.c_str(), static_cast<unsigned>(f.id));
    for (std::size_t i = 0; i < f.dlc; ++i) std::fprintf(out_, "%02X", f.data[i]);
    static_cast<void>(std::fputc('\n', out_));  // write errors: ferror() in FileHandle::close()
    ++written_;
  }
}

}  // namespace mwd::sim
