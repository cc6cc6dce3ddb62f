// The raw-frame log: what the sampler handed to the front end, frame by frame (codes, their
// instants, the sampler's per-channel flags). The MCU images write it over semihosting;
// `mwd-probe-host --raw FILE` reads it back and runs the same processing, so the image's output
// can be compared with the host build fed the very same codes and timestamps.
//
//     seq,flags,present,gx_code,gx_t_ns,gx_flags,gy_code,...,temp_code,temp_t_ns,temp_flags
//
// One row per frame; absent channels have code 0, t_ns 0, flags 0 and their bit clear in
// `present` (bit i = channel i in algo::Channel order).
#pragma once

#include "mwd/algo/channels.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/fw/text.hpp"

namespace mwd::fw {

template <std::size_t N>
MWD_FW_TEXT_OUT void format_raw_header(Line<N>& l) {
  l.str("seq,flags,present");
  for (const auto& name : algo::kChannelNames) {
    l.ch(',').str(name.data()).str("_code,").str(name.data()).str("_t_ns,").str(name.data()).str("_flags");
  }
  l.ch('\n');
}

template <std::size_t N>
MWD_FW_TEXT_OUT void format_raw_row(const RawFrame& r, Line<N>& l) {
  l.u64(r.seq).ch(',').u64(r.flags).ch(',').u64(r.present);
  for (std::size_t i = 0; i < algo::kNumChannels; ++i)
    l.ch(',').i64(r.code[i]).ch(',').i64(r.t_ns[i]).ch(',').u64(r.ch_flags[i]);
  l.ch('\n');
}

}  // namespace mwd::fw
