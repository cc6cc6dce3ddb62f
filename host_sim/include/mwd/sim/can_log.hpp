// `mwd-sim run --can-log FILE`: the simulated probe's CAN bus as a candump -l log.
//
// Each FrameResult goes through the firmware's own CAN scheduler, packers and transmit queue
// (firmware/include/mwd/fw/can/) at the simulated time the frame is ready (its reference instant
// + one frame period); the queue is drained onto a simulated 250 kbit/s bus, every frame taking
// its worst-case length on the wire, and each frame is logged at the end of its transmission:
//   (1700000000.008000) can0 18D00030#...
// Time 0 of the simulation is 1700000000.000000 in the log. The health message's supply and
// temperature come from the scenario (the frame result does not carry them).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "mwd/fw/can/schedule.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/sim/scenario.hpp"

namespace mwd::sim {

class CanLogWriter {
 public:
  static constexpr std::int64_t kEpochUs = 1700000000LL * 1000000LL;

  CanLogWriter(std::FILE* out, std::uint8_t node, const std::string& iface, const Scenario& sc,
               double frame_period_s);

  void on_frame(const fw::FrameResult& r, const fw::SamplerCounters& c, bool calibrated);
  /// A survey taken / a dynamics period closed while the frame last given to on_frame was out:
  /// their frames go on the bus at that frame's instant.
  void on_survey(const fw::SurveyRecord& s);
  void on_dynamics(const fw::DynamicsRecord& d);
  std::uint64_t frames_written() const { return written_; }
  std::uint64_t tx_dropped() const { return q_.dropped(); }

 private:
  void drain(std::int64_t now_ns);

  std::FILE* out_;
  std::string iface_;
  Scenario sc_;
  std::int64_t frame_ns_;
  fw::can::TxQueue<32> q_;
  fw::can::Scheduler<32> sched_;
  std::int64_t bus_free_ns_ = 0;
  std::int64_t now_ns_ = 0;
  std::uint64_t written_ = 0;
};

}  // namespace mwd::sim
