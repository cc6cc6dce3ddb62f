// The poll sequence and the probe setup of the code table's scenario (code_table.hpp), shared by
// the MCU images and mwd-probe-host so that both run the table with the same configuration.
#pragma once

#include <cstddef>
#include <cstdint>

#include "code_table.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/probe.hpp"

namespace mwd::app::table {

inline fw::PollSequence poll_sequence() {
  fw::PollSequence seq{};
  seq.count = static_cast<std::uint8_t>(kOrderLen);
  for (std::size_t k = 0; k < kOrderLen; ++k) seq.slot[k] = static_cast<algo::Channel>(kOrder[k]);
  return seq;
}

/// The table's reference field, expected channels and frame period, with `method`.
inline fw::ProbeSetup probe_setup(fw::Method method) {
  const fw::PollSequence seq = poll_sequence();
  fw::ProbeSetup setup;
  setup.pipe.method = method;
  setup.pipe.ref.btotal_nT = kBtotalNt;
  setup.pipe.ref.dip_deg = kDipDeg;
  setup.pipe.ref.gtotal_g = kGtotalG;
  setup.pipe.expected_mask = seq.mask();
  setup.front.b_ref_nT = kBtotalNt;
  setup.front.g_ref = kGtotalG;
  setup.frame_ns = kSlotNs * static_cast<std::int64_t>(seq.count);
  return setup;
}

}  // namespace mwd::app::table
