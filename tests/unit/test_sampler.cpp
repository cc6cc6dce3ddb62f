// The sampling loop (fw::Sampler) on the simulated clock and ADC with a hand-made analogue source,
// the poll sequences (Table 1, custom orders), and the per-channel checks of fw::FrontEnd.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "mwd/algo/calibration.hpp"
#include "mwd/algo/channels.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/board/host_board.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/fw/front_end.hpp"
#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/hal/sim/sim_adc.hpp"
#include "mwd/sim/scenario.hpp"

using mwd::algo::Channel;
namespace algo = mwd::algo;
namespace fw = mwd::fw;
namespace simhal = mwd::hal::sim;

namespace {

constexpr std::size_t idx(Channel c) { return static_cast<std::size_t>(algo::index(c)); }

/// A board whose mux wiring is a permutation (channel i is NOT on input i), so that a sampler that
/// used the channel index or the slot number as the mux address would read the wrong input.
constexpr fw::BoardConfig kTestBoard{
    "test-board",
    4.096,
    65535,
    {5, 3, 7, 0, 1, 2, 6, 4},
    mwd::board::kHostBoard.analog,
    900'000,
    100'000,
    50'000,
    16,
    18.0,
};
static_assert(fw::board_is_valid(kTestBoard));

constexpr std::int64_t kSlot = 1'000'000;    // 1 ms
constexpr std::int64_t kStart = 123'456;     // clock at construction
constexpr std::int64_t kT0 = kStart + kSlot;  // first conversion: one slot after start()

/// Constant volts per mux input; per-conversion drops and per-deadline wake-up delays; a log of
/// every conversion attempt (mux, instant).
class TestSource final : public simhal::AnalogSource {
 public:
  TestSource() {
    for (std::size_t m = 0; m < 8; ++m) volts_by_mux[m] = 0.25 + 0.45 * static_cast<double>(m);
  }
  double volts(std::uint8_t mux, std::int64_t /*t_ns*/) override { return volts_by_mux[mux]; }
  simhal::ConversionFault fault(std::uint8_t mux, std::int64_t t_ns) override {
    attempts.emplace_back(mux, t_ns);
    simhal::ConversionFault f;
    f.drop = drops.count({mux, t_ns}) > 0;
    return f;
  }
  std::int64_t wake_delay_ns(std::uint8_t /*mux*/, std::int64_t deadline_ns) override {
    const auto it = delays.find(deadline_ns);
    return it == delays.end() ? 0 : it->second;
  }

  std::array<double, 8> volts_by_mux{};
  std::set<std::pair<std::uint8_t, std::int64_t>> drops;
  std::map<std::int64_t, std::int64_t> delays;
  std::vector<std::pair<std::uint8_t, std::int64_t>> attempts;
};

std::int32_t code_for(double v, const fw::BoardConfig& b) {
  const double x = std::nearbyint(v / b.vref_v * static_cast<double>(b.code_max));
  return x <= 0 ? 0 : x >= static_cast<double>(b.code_max) ? b.code_max : static_cast<std::int32_t>(x);
}

/// Scheduled instant of slot k of frame n.
std::int64_t sched(std::int64_t n, std::int64_t count, std::int64_t k) { return kT0 + (n * count + k) * kSlot; }

template <std::size_t N>
struct Rig {
  explicit Rig(const fw::PollSequence& seq, const fw::BoardConfig& board = kTestBoard)
      : clock(kStart),
        adc(clock, src, board.vref_v, board.code_max, board.conversion_ns),
        sampler(adc, clock, board, seq, kSlot, ring) {}
  TestSource src;
  simhal::SimClock clock;
  simhal::SimAdc adc;
  fw::RingBuffer<fw::RawFrame, N> ring;
  fw::Sampler<N> sampler;

  fw::RawFrame frame() {
    sampler.run_frame();
    fw::RawFrame f;
    EXPECT_TRUE(ring.pop(f));
    return f;
  }
};

}  // namespace

TEST(Sampler, TimestampsCodesAndMuxFollowTheScheduleAndTheBoardTable) {
  for (int variant = 1; variant <= 4; ++variant) {
    const fw::PollSequence& seq = fw::kTable1[variant - 1];
    Rig<16> rig(seq);
    const std::int64_t count = seq.count;
    constexpr int kFrames = 5;
    for (int n = 0; n < kFrames; ++n) {
      const fw::RawFrame f = rig.frame();
      EXPECT_EQ(f.seq, static_cast<std::uint32_t>(n));
      EXPECT_EQ(f.flags, 0u);
      EXPECT_EQ(f.present, seq.mask()) << "variant " << variant;
      for (int i = 0; i < algo::kNumChannels; ++i) {
        const auto c = static_cast<Channel>(i);
        const auto ci = static_cast<std::size_t>(i);
        EXPECT_EQ(f.ch_flags[ci], 0u);
        const int k = seq.position(c);
        if (k < 0) {
          EXPECT_EQ(f.present & algo::bit(c), 0);
          continue;
        }
        // Indexed by channel: the code is that of the channel's own mux input, the instant that of
        // the channel's own slot.
        EXPECT_EQ(f.t_ns[ci], sched(n, count, k)) << "variant " << variant << " frame " << n << " ch " << i;
        EXPECT_EQ(f.code[ci], code_for(rig.src.volts_by_mux[kTestBoard.mux_address[ci]], kTestBoard))
            << "variant " << variant << " ch " << i;
      }
    }
    // Every conversion read the input the board table assigns to the slot's channel, on time.
    ASSERT_EQ(rig.src.attempts.size(), static_cast<std::size_t>(kFrames * count));
    for (std::size_t a = 0; a < rig.src.attempts.size(); ++a) {
      const auto n = static_cast<std::int64_t>(a) / count, k = static_cast<std::int64_t>(a) % count;
      const Channel c = seq.slot[static_cast<std::size_t>(k)];
      EXPECT_EQ(rig.src.attempts[a].first, kTestBoard.mux_address[idx(c)]) << "conversion " << a;
      EXPECT_EQ(rig.src.attempts[a].second, sched(n, count, k)) << "conversion " << a;
    }
    const fw::SamplerCounters& ct = rig.sampler.counters();
    EXPECT_EQ(ct.frames, static_cast<std::uint64_t>(kFrames));
    EXPECT_EQ(ct.conversions, static_cast<std::uint64_t>(kFrames * count));
    EXPECT_EQ(ct.late + ct.dropped + ct.saturated + ct.overruns + ct.resyncs, 0u);
  }
}

TEST(Sampler, CustomOrderSubsetLeavesUnpolledChannelsAbsent) {
  fw::PollSequence seq;
  ASSERT_EQ(fw::parse_poll_order("mz,temp,gy,mx,gz,my,gx", seq), nullptr);
  Rig<16> rig(seq);
  const fw::RawFrame f0 = rig.frame();
  const fw::RawFrame f1 = rig.frame();
  EXPECT_EQ(f1.present, static_cast<std::uint8_t>(0xFF & ~algo::bit(Channel::vsup)));
  EXPECT_EQ(f1.t_ns[idx(Channel::mz)], sched(1, 7, 0));
  EXPECT_EQ(f1.t_ns[idx(Channel::temp)], sched(1, 7, 1));
  EXPECT_EQ(f1.t_ns[idx(Channel::gx)], sched(1, 7, 6));
  EXPECT_EQ(f0.t_ns[idx(Channel::gy)], sched(0, 7, 2));
  EXPECT_EQ(f1.code[idx(Channel::temp)], code_for(rig.src.volts_by_mux[kTestBoard.mux_address[idx(Channel::temp)]],
                                                  kTestBoard));
}

TEST(Sampler, LateWakeUpFlagsExactlyThatChannelAndTheScheduleDoesNotDrift) {
  const fw::PollSequence& seq = fw::kTable1[2];  // gx mx gy my gz mz vsup temp
  Rig<16> rig(seq);
  const int k_late = seq.position(Channel::gy);
  const std::int64_t late_deadline = sched(1, 8, k_late);
  rig.src.delays[late_deadline] = 300'000;  // 0.3 ms > the 50 µs tolerance
  // On the tolerance exactly: not late (the rule is "later than deadline + tolerance").
  const std::int64_t edge_deadline = sched(2, 8, seq.position(Channel::mz));
  rig.src.delays[edge_deadline] = kTestBoard.late_tolerance_ns;
  std::vector<fw::RawFrame> frames;
  frames.reserve(5);
  for (int n = 0; n < 5; ++n) frames.push_back(rig.frame());

  EXPECT_EQ(rig.sampler.counters().late, 1u);
  for (std::size_t n = 0; n < frames.size(); ++n) {
    for (int i = 0; i < algo::kNumChannels; ++i) {
      const auto ci = static_cast<std::size_t>(i);
      const bool want_late = n == 1 && static_cast<Channel>(i) == Channel::gy;
      EXPECT_EQ((frames[n].ch_flags[ci] & algo::kFlagLate) != 0, want_late) << "frame " << n << " ch " << i;
      EXPECT_EQ(frames[n].ch_flags[ci] & ~algo::kFlagLate, 0u);
      const int k = seq.position(static_cast<Channel>(i));
      std::int64_t want_t = sched(static_cast<std::int64_t>(n), 8, k);
      if (want_late) want_t += 300'000;  // the late conversion keeps its true instant
      if (n == 2 && static_cast<Channel>(i) == Channel::mz) want_t += kTestBoard.late_tolerance_ns;
      EXPECT_EQ(frames[n].t_ns[ci], want_t) << "frame " << n << " ch " << i;
    }
    EXPECT_EQ(frames[n].present, 0xFF);
  }
  EXPECT_EQ(rig.sampler.counters().resyncs, 0u);
}

TEST(Sampler, DroppedConversionClearsThePresentBitAndIsCounted) {
  const fw::PollSequence& seq = fw::kTable1[0];
  Rig<16> rig(seq);
  const std::uint8_t mux_mx = kTestBoard.mux_address[idx(Channel::mx)];
  rig.src.drops.insert({mux_mx, sched(2, 8, seq.position(Channel::mx))});
  std::vector<fw::RawFrame> frames;
  frames.reserve(4);
  for (int n = 0; n < 4; ++n) frames.push_back(rig.frame());
  for (std::size_t n = 0; n < frames.size(); ++n) {
    const std::uint8_t want = n == 2 ? static_cast<std::uint8_t>(0xFF & ~algo::bit(Channel::mx)) : 0xFF;
    EXPECT_EQ(frames[n].present, want) << "frame " << n;
  }
  EXPECT_EQ(rig.sampler.counters().dropped, 1u);
  EXPECT_EQ(rig.sampler.counters().conversions, 4u * 8u - 1u);
  // The slot after the dropped one is still on schedule.
  EXPECT_EQ(frames[2].t_ns[idx(Channel::my)], sched(2, 8, seq.position(Channel::my)));
}

TEST(Sampler, CodesAtTheRailsAreSaturated) {
  const fw::PollSequence& seq = fw::kTable1[0];
  Rig<16> rig(seq);
  const double lsb = kTestBoard.vref_v / static_cast<double>(kTestBoard.code_max);
  rig.src.volts_by_mux[kTestBoard.mux_address[idx(Channel::gy)]] = 0.0;       // code 0
  rig.src.volts_by_mux[kTestBoard.mux_address[idx(Channel::gz)]] = 5.0;       // above vref: code_max
  rig.src.volts_by_mux[kTestBoard.mux_address[idx(Channel::mx)]] = lsb;       // code 1: in range
  rig.src.volts_by_mux[kTestBoard.mux_address[idx(Channel::my)]] = 4.096 - lsb;  // code_max − 1
  const fw::RawFrame f = rig.frame();
  EXPECT_EQ(f.code[idx(Channel::gy)], 0);
  EXPECT_EQ(f.code[idx(Channel::gz)], kTestBoard.code_max);
  EXPECT_EQ(f.code[idx(Channel::mx)], 1);
  EXPECT_EQ(f.code[idx(Channel::my)], kTestBoard.code_max - 1);
  for (int i = 0; i < algo::kNumChannels; ++i) {
    const auto c = static_cast<Channel>(i);
    const bool want = c == Channel::gy || c == Channel::gz;
    EXPECT_EQ((f.ch_flags[idx(c)] & algo::kFlagSaturated) != 0, want) << "ch " << i;
  }
  EXPECT_EQ(f.present, 0xFF);  // a saturated code is still a conversion
  EXPECT_EQ(rig.sampler.counters().saturated, 2u);
}

TEST(Sampler, FullRingIsAnOverrunAndTheNextFrameThroughCarriesIt) {
  Rig<2> rig(fw::kTable1[0]);
  rig.sampler.run_frame();
  rig.sampler.run_frame();
  EXPECT_EQ(rig.sampler.counters().overruns, 0u);
  rig.sampler.run_frame();  // the ring holds 2: this one is lost
  EXPECT_EQ(rig.sampler.counters().overruns, 1u);
  EXPECT_EQ(rig.sampler.counters().frames, 3u);
  EXPECT_EQ(rig.ring.size(), 2u);
  EXPECT_EQ(rig.ring.overruns(), 1u);
  fw::RawFrame f;
  ASSERT_TRUE(rig.ring.pop(f));
  EXPECT_EQ(f.seq, 0u);
  EXPECT_EQ(f.flags & algo::kFlagOverrun, 0u);
  ASSERT_TRUE(rig.ring.pop(f));
  EXPECT_EQ(f.seq, 1u);
  EXPECT_EQ(f.flags & algo::kFlagOverrun, 0u);
  EXPECT_FALSE(rig.ring.pop(f));
  rig.sampler.run_frame();
  ASSERT_TRUE(rig.ring.pop(f));
  EXPECT_EQ(f.seq, 3u);  // seq 2 was lost
  EXPECT_NE(f.flags & algo::kFlagOverrun, 0u);
  rig.sampler.run_frame();
  ASSERT_TRUE(rig.ring.pop(f));
  EXPECT_EQ(f.seq, 4u);
  EXPECT_EQ(f.flags & algo::kFlagOverrun, 0u);  // only the first frame after the loss
  EXPECT_EQ(rig.sampler.counters().overruns, 1u);
}

TEST(Sampler, ClockJumpForwardIsLateThenTheScheduleRestartsFromNow) {
  const fw::PollSequence& seq = fw::kTable1[0];
  Rig<16> rig(seq);
  const fw::RawFrame f0 = rig.frame();
  constexpr std::int64_t kJump = 50'000'000;  // 50 ms: more than six 8 ms frames
  rig.clock.advance_ns(kJump);
  const std::int64_t t_jump = rig.clock.now_ns();
  const fw::RawFrame f1 = rig.frame();
  const fw::RawFrame f2 = rig.frame();
  const auto& ct = rig.sampler.counters();
  EXPECT_EQ(ct.resyncs, 1u);
  EXPECT_EQ(ct.late, 1u);  // the first conversion after the jump, converted at once
  EXPECT_EQ(ct.clock_jumps, 0u);
  const std::size_t first = idx(seq.slot[0]);
  EXPECT_NE(f1.ch_flags[first] & algo::kFlagLate, 0u);
  EXPECT_EQ(f1.t_ns[first], t_jump);
  EXPECT_EQ(f1.flags & algo::kFlagTimeOrder, 0u);  // later, not out of order
  // After the late one the schedule restarts from now (the end of that conversion), then runs slot
  // by slot, and the next frame is clean.
  EXPECT_EQ(f1.t_ns[idx(seq.slot[1])] - f1.t_ns[first], kTestBoard.conversion_ns + kSlot);
  for (std::uint8_t k = 2; k < seq.count; ++k)
    EXPECT_EQ(f1.t_ns[idx(seq.slot[k])] - f1.t_ns[idx(seq.slot[k - 1])], kSlot) << "slot " << int(k);
  EXPECT_EQ(f2.t_ns[first] - f1.t_ns[idx(seq.slot[seq.count - 1])], kSlot);
  for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
    EXPECT_EQ(f2.ch_flags[i], 0u);
    if (i != first) {
      EXPECT_EQ(f1.ch_flags[i], 0u);
    }
  }
  EXPECT_EQ(f0.present, 0xFF);
  EXPECT_EQ(f1.present, 0xFF);
  EXPECT_EQ(f2.flags, 0u);
}

TEST(Sampler, ClockJumpBackwardIsTimeOrderAndTheSamplerDoesNotSleepItOut) {
  const fw::PollSequence& seq = fw::kTable1[1];
  Rig<16> rig(seq);
  const fw::RawFrame f0 = rig.frame();
  const std::int64_t last = f0.t_ns[idx(seq.slot[seq.count - 1])];
  constexpr std::int64_t kBack = 3'600'000'000'000;  // an hour back
  rig.clock.advance_ns(-kBack);
  const std::int64_t t_back = rig.clock.now_ns();
  const fw::RawFrame f1 = rig.frame();
  const fw::RawFrame f2 = rig.frame();
  const auto& ct = rig.sampler.counters();
  EXPECT_EQ(ct.clock_jumps, 1u);
  EXPECT_EQ(ct.resyncs + ct.late + ct.dropped, 0u);
  EXPECT_NE(f1.flags & algo::kFlagTimeOrder, 0u);
  EXPECT_EQ(f2.flags, 0u);  // only the frame that saw the jump
  // The new schedule starts one slot after the jump: the sampler did not wait an hour.
  EXPECT_EQ(f1.t_ns[idx(seq.slot[0])], t_back + kSlot);
  EXPECT_LT(f1.t_ns[idx(seq.slot[0])], last);
  EXPECT_LT(rig.clock.now_ns(), t_back + 3 * kSlot * seq.count);
  for (std::uint8_t k = 0; k < seq.count; ++k)
    EXPECT_EQ(f2.t_ns[idx(seq.slot[k])], t_back + (seq.count + k + 1) * kSlot) << "slot " << int(k);
  EXPECT_EQ(f1.present, seq.mask());
  EXPECT_EQ(f2.present, seq.mask());
  // The next deadline on a monotonic clock is at most a slot ahead: a clean run never sees a jump.
  Rig<16> clean(seq);
  for (int n = 0; n < 50; ++n) EXPECT_EQ(clean.frame().flags, 0u);
  EXPECT_EQ(clean.sampler.counters().clock_jumps, 0u);
}

namespace {
/// A still tool seen by every channel at its own instant, for the pipeline tests.
algo::FrameSamples<double> still_frame(std::uint32_t seq_no, std::int64_t t0_ns) {
  algo::FrameSamples<double> f;
  const double g[3] = {0.5, -0.5, 0.70710678118654752};
  const double m[3] = {12000.0, 21000.0, 42000.0};
  for (std::size_t i = 0; i < 3; ++i) {
    f.value[i] = g[i];
    f.value[i + 3] = m[i];
  }
  f.value[idx(Channel::vsup)] = 24.0;
  f.value[idx(Channel::temp)] = 85.0;
  for (std::size_t i = 0; i < algo::kNumChannels; ++i) f.t_ns[i] = t0_ns + static_cast<std::int64_t>(i) * kSlot;
  f.present = 0xFF;
  f.seq = seq_no;
  return f;
}

std::vector<fw::FrameResult> run_pipeline(fw::Method m, const std::vector<algo::FrameSamples<double>>& in) {
  fw::PipelineConfig pc;
  pc.method = m;
  pc.ref.btotal_nT = std::sqrt(12000.0 * 12000.0 + 21000.0 * 21000.0 + 42000.0 * 42000.0);
  pc.ref.dip_deg = 0;   // QC is not what this is about: wide tolerances
  pc.dip_tol_deg = 90;
  fw::Pipeline<double> p(pc);
  std::vector<fw::FrameResult> out;
  auto emit = [&](const fw::FrameResult& r) { out.push_back(r); };
  for (const auto& f : in) p.push(f, emit);
  p.finish(emit);
  return out;
}
}  // namespace

TEST(Pipeline, ABreakInTimeRestartsTheTrackAndFlagsThatFrameOnly) {
  constexpr std::int64_t kFrame = 8 * kSlot;
  std::vector<algo::FrameSamples<double>> in;
  std::int64_t t = 0;
  std::uint32_t n = 0;
  for (int i = 0; i < 10; ++i, t += kFrame) in.push_back(still_frame(n++, t));
  const std::uint32_t after_gap = n;
  t += 3 * kFrame;  // a 4-frame spacing: a stall or frames lost (> 2.5 spacings)
  for (int i = 0; i < 10; ++i, t += kFrame) in.push_back(still_frame(n++, t));
  const std::uint32_t jitter = n;
  t += kFrame / 2;  // a 1.5-frame spacing: within 2.5, no break
  for (int i = 0; i < 10; ++i, t += kFrame) in.push_back(still_frame(n++, t));
  const std::uint32_t back = n;
  t -= 100 * kFrame;  // the clock went backwards (the sampler would also flag TIME_ORDER)
  for (int i = 0; i < 10; ++i, t += kFrame) in.push_back(still_frame(n++, t));
  const std::uint32_t flagged = n;
  in.push_back(still_frame(n++, t));
  in.back().flags |= algo::kFlagTimeOrder;  // as the sampler raises it; spacing regular
  t += kFrame;
  for (int i = 0; i < 10; ++i, t += kFrame) in.push_back(still_frame(n++, t));

  for (fw::Method m : {fw::Method::kAuto, fw::Method::kTrack, fw::Method::kResample}) {
    const auto out = run_pipeline(m, in);
    ASSERT_EQ(out.size(), in.size()) << fw::to_string(m);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto s = out[i].seq;
      EXPECT_EQ(s, static_cast<std::uint32_t>(i)) << "in order, none lost";
      const bool brk = s == after_gap || s == back || s == flagged;
      EXPECT_EQ((out[i].flags & algo::kFlagCorrection) != 0, brk) << fw::to_string(m) << " frame " << s;
      if (s == jitter) {
        EXPECT_EQ(out[i].flags & algo::kFlagCorrection, 0u);
      }
      EXPECT_TRUE(std::isfinite(out[i].tf_deg) && std::isfinite(out[i].azi_deg));
    }
  }
  // Without a dynamic correction there is nothing to restart and nothing to flag.
  const auto none = run_pipeline(fw::Method::kNone, in);
  for (const auto& r : none) EXPECT_EQ(r.flags & algo::kFlagCorrection, 0u) << "frame " << r.seq;
}

// The MCU loop's frame deadline (docs/mcu-watchdog.md): a consumer that missed it counts it here
// as an overrun and flags the next frame it takes itself; the sampler flags nothing and loses
// nothing for it (the ring's own overrun is the full ring, Sampler.FullRing…).
TEST(Sampler, DeadlineMissCountsAsAnOverrunAndFlagsNothing) {
  Rig<2> rig(fw::kTable1[0]);
  fw::RawFrame f;
  rig.sampler.run_frame();
  ASSERT_TRUE(rig.ring.pop(f));
  rig.sampler.count_deadline_miss();
  EXPECT_EQ(rig.sampler.counters().overruns, 1u);
  for (std::uint32_t seq = 1; seq <= 2; ++seq) {
    rig.sampler.run_frame();
    ASSERT_TRUE(rig.ring.pop(f));
    EXPECT_EQ(f.seq, seq);  // nothing lost by sequence: the frame was late, not dropped
    EXPECT_EQ(f.flags & algo::kFlagOverrun, 0u);
  }
  EXPECT_EQ(rig.sampler.counters().overruns, 1u);
  EXPECT_EQ(rig.ring.overruns(), 0u);
}

TEST(PollSequence, Table1MatchesTheThesis) {
  using C = Channel;
  const std::vector<std::vector<C>> want = {
      {C::gx, C::gy, C::gz, C::mx, C::my, C::mz, C::vsup, C::temp},
      {C::gx, C::gy, C::mx, C::my, C::gz, C::mz, C::vsup, C::temp},
      {C::gx, C::mx, C::gy, C::my, C::gz, C::mz, C::vsup, C::temp},
      {C::gx, C::mx, C::gy, C::my, C::gz, C::mz},
  };
  for (std::size_t v = 0; v < 4; ++v) {
    const fw::PollSequence& s = fw::kTable1[v];
    ASSERT_EQ(s.count, want[v].size()) << "variant " << v + 1;
    for (std::size_t k = 0; k < want[v].size(); ++k) EXPECT_EQ(s.slot[k], want[v][k]) << "variant " << v + 1;
    EXPECT_EQ(s.mask(), v < 3 ? 0xFF : algo::kSensorMask);
  }
}

TEST(PollSequence, ParseAcceptsCustomOrdersAndSubsets) {
  struct Ok {
    const char* text;
    std::vector<Channel> order;
  };
  using C = Channel;
  const std::vector<Ok> ok = {
      {"gx,gy,gz,mx,my,mz", {C::gx, C::gy, C::gz, C::mx, C::my, C::mz}},
      {"mz,my,mx,gz,gy,gx,temp,vsup", {C::mz, C::my, C::mx, C::gz, C::gy, C::gx, C::temp, C::vsup}},
      {"gx,mx,gy,my,gz,mz,temp", {C::gx, C::mx, C::gy, C::my, C::gz, C::mz, C::temp}},
  };
  for (const Ok& o : ok) {
    fw::PollSequence p;
    EXPECT_EQ(fw::parse_poll_order(o.text, p), nullptr) << o.text;
    ASSERT_EQ(p.count, o.order.size()) << o.text;
    for (std::size_t k = 0; k < o.order.size(); ++k) EXPECT_EQ(p.slot[k], o.order[k]) << o.text;
  }
}

// Found by fuzz_cli_values: "stuck:gy:0.5e300" was accepted with t0 beyond the default end of the
// window (1e30 s): an empty window, a fault silently never injected. Refused now.
TEST(FaultSpec, StartBeyondTheDefaultEndIsRefused) {
  mwd::sim::Fault f;
  EXPECT_EQ(mwd::sim::parse_fault("stuck:gy:0.5", f), nullptr);
  EXPECT_EQ(f.t0_s, 0.5);
  EXPECT_GT(f.t1_s, f.t0_s);
  f = mwd::sim::Fault{};
  EXPECT_STREQ(mwd::sim::parse_fault("stuck:gy:0.5e300", f), "t0_s must be below 1e30 s (the default t1_s)");
  EXPECT_EQ(f.t0_s, 0.0);  // refused: untouched
  EXPECT_STREQ(mwd::sim::parse_fault("stuck:gy:1e30", f), "t0_s must be below 1e30 s (the default t1_s)");
  EXPECT_STREQ(mwd::sim::parse_fault("stuck:gy:-1", f), "t0_s must be a number >= 0");
  EXPECT_EQ(mwd::sim::parse_fault("stuck:gy:1e300:1e301", f), nullptr);  // explicit end: fine
  EXPECT_STREQ(mwd::sim::parse_fault("stuck:gy:2:1", f), "t1_s must be a number > t0_s");
}

TEST(PollSequence, ParseRejectsUnknownDuplicateAndMissingChannels) {
  for (const char* bad : {"gx,gy,gz,mx,my,mz,foo", "gx,gy,gz,mx,my,mz,gx", "gx,gy,gz,mx,my", "gx,gy",
                          "gx,gy,gz,mx,my,mz,vsup,temp,gx", "", "gx,gy,gz,mx,my,mz,", "GX,gy,gz,mx,my,mz",
                          "gx,gy,gz,mx,my,vsup,temp", "gx,gx,gy,gz,mx,my,mz"}) {
    fw::PollSequence p = fw::kTable1[3];
    const char* why = fw::parse_poll_order(bad, p);
    EXPECT_NE(why, nullptr) << "'" << bad << "'";
    // Refused: the output is left as it was.
    EXPECT_EQ(p.count, fw::kTable1[3].count) << bad;
    EXPECT_EQ(p.slot, fw::kTable1[3].slot) << bad;
  }
}

// ---------------------------------------------------------------------------------------------
// FrontEnd

namespace {

/// Codes of a physically sensible frame on `board` (|g| = gscale, |m| ≈ 46 000 nT, 24 V, 85 °C);
/// every channel not in `frozen` dithers by (n mod 3) + 1 LSB so that its code changes every frame.
fw::RawFrame physical_frame(const fw::BoardConfig& b, std::uint32_t n, std::uint8_t frozen = 0, double gscale = 1.0) {
  const std::array<double, 8> value = {0.6 * gscale, 0.0, 0.8 * gscale, 20000.0, -10000.0, 40000.0, 24.0, 85.0};
  fw::RawFrame r;
  for (std::size_t i = 0; i < 8; ++i) {
    const double v = b.analog[i].offset_v + b.analog[i].volts_per_unit * value[i];
    std::int32_t code = code_for(v, b);
    if (!((static_cast<unsigned>(frozen) >> i) & 1u)) code += static_cast<std::int32_t>(n % 3 + 1);
    r.code[i] = code;
    r.t_ns[i] = static_cast<std::int64_t>(n) * 8 * kSlot + static_cast<std::int64_t>(i) * kSlot;
  }
  r.present = 0xFF;
  r.seq = n;
  return r;
}

}  // namespace

TEST(FrontEnd, IdenticalCodeForStuckFramesRaisesStuckOnThatChannelOnly) {
  const fw::BoardConfig& b = mwd::board::kHostBoard;
  ASSERT_EQ(b.stuck_frames, 16);
  fw::FrontEnd<double> fe(b, algo::Calibration<double>::identity(), true);
  fw::CalibratedFrame<double> out;
  for (std::uint32_t n = 0; n < 50; ++n) {
    // gy frozen for frames 0..29 (30 identical codes), then moving again.
    const std::uint8_t frozen = n < 30 ? algo::bit(Channel::gy) : 0;
    fe.process(physical_frame(b, n, frozen), out);
    const bool want = n >= 15 && n < 30;  // the 16th identical code is frame 15
    for (int i = 0; i < algo::kNumChannels; ++i) {
      const bool is_gy = static_cast<Channel>(i) == Channel::gy;
      EXPECT_EQ((out.ch_flags[static_cast<std::size_t>(i)] & algo::kFlagStuck) != 0, want && is_gy)
          << "frame " << n << " ch " << i;
    }
    EXPECT_EQ((out.s.flags & algo::kFlagStuck) != 0, want) << "frame " << n;
    EXPECT_EQ(out.s.flags & ~algo::kFlagStuck, 0u) << "frame " << n << ": nothing else wrong with it";
  }
  // A board with stuck detection off (the ideal board) never flags it.
  fw::FrontEnd<double> ideal(mwd::board::kHostBoardIdeal, algo::Calibration<double>::identity(), true);
  for (std::uint32_t n = 0; n < 40; ++n) {
    ideal.process(physical_frame(mwd::board::kHostBoardIdeal, n, 0xFF), out);
    EXPECT_EQ(out.s.flags & algo::kFlagStuck, 0u);
  }
}

// Vibration and shocks take the accelerometers anywhere within their range: no SPIKE there (issue
// S9); what only the ADC's full range can hold is still read back exactly.
TEST(FrontEnd, AccelerometerWithinItsRangeIsNoSpike) {
  const fw::BoardConfig& b = mwd::board::kHostBoard;
  fw::FrontEnd<double> fe(b, algo::Calibration<double>::identity(), true);
  fw::CalibratedFrame<double> out;
  for (std::uint32_t n = 0; n < 20; ++n) {
    const double gscale = n == 10 ? 1.5 : n == 12 ? 2.2 : 1.0;  // |g| 1.5 g (gz 1.2 g), then 2.2 g (gz 1.76 g)
    fe.process(physical_frame(b, n, 0, gscale), out);
    const double gn = std::sqrt(out.s.value[0] * out.s.value[0] + out.s.value[1] * out.s.value[1] +
                                out.s.value[2] * out.s.value[2]);
    EXPECT_NEAR(gn, gscale, 1e-3) << "frame " << n;
    EXPECT_EQ(out.s.flags, 0u) << "frame " << n << ": within the accelerometers' +-2 g range";
  }
}

TEST(FrontEnd, UncalibratedFlagOnEveryFrameWhenNotCalibrated) {
  const fw::BoardConfig& b = mwd::board::kHostBoard;
  fw::FrontEnd<double> uncal(b, algo::Calibration<double>::identity(), false);
  fw::FrontEnd<double> cal(b, algo::Calibration<double>::identity(), true);
  fw::CalibratedFrame<double> out;
  for (std::uint32_t n = 0; n < 30; ++n) {
    uncal.process(physical_frame(b, n), out);
    EXPECT_NE(out.s.flags & algo::kFlagUncalibrated, 0u) << "frame " << n;
    for (std::size_t i = 0; i < 8; ++i) EXPECT_NE(out.ch_flags[i] & algo::kFlagUncalibrated, 0u);
    cal.process(physical_frame(b, n), out);
    EXPECT_EQ(out.s.flags & algo::kFlagUncalibrated, 0u) << "frame " << n;
  }
}

TEST(FrontEnd, Q32CodeValueIsTheProducts) {
  // The fixed-point front end's integer form of (code·gain·2^k)·2^−k + offset must give the bits of
  // the two Q31.32 products, for every board's gains (positive and negative, 16- and 24-bit
  // converters, tiny and large units per volt), every edge code and random ones.
  using Q = algo::fixed::Q32;
  fw::BoardConfig odd = mwd::board::kHostBoard;
  odd.code_max = (1 << 24) - 1;
  const double vpu[] = {-0.7, 1e-6, 3.3e-5, 1.0, 2.5e-3, -1e-4, 1e4, 0.03125};
  for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
    odd.analog[i].volts_per_unit = vpu[i];
    odd.analog[i].offset_v = 0.1 * static_cast<double>(i) - 0.35;
  }
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  const fw::BoardConfig* const boards[] = {&mwd::board::kHostBoard, &mwd::board::kHostBoardIdeal, &odd};
  for (const fw::BoardConfig* b : boards) {
    const fw::FrontEnd<Q> fe(*b, algo::Calibration<Q>::identity(), true);
    for (std::size_t i = 0; i < algo::kNumChannels; ++i) {
      const std::int64_t cm = b->code_max;  // the ideal board's is INT32_MAX: no + 1 in int
      const auto above =
          static_cast<std::int32_t>(std::min<std::int64_t>(cm + 1, std::numeric_limits<std::int32_t>::max()));
      std::vector<std::int32_t> codes = {0,
                                         1,
                                         -1,
                                         2,
                                         -2,
                                         b->code_max,
                                         -b->code_max,
                                         above,
                                         std::numeric_limits<std::int32_t>::max(),
                                         std::numeric_limits<std::int32_t>::min(),
                                         std::numeric_limits<std::int32_t>::min() + 1};
      for (int n = 0; n < 4000; ++n) {
        const std::uint64_t r = next();
        // Mostly within the converter's range, some anywhere in int32.
        codes.push_back(
            n % 4 == 0 ? static_cast<std::int32_t>(static_cast<std::uint32_t>(r))
                       : static_cast<std::int32_t>(
                             static_cast<std::int64_t>(r % (2u * static_cast<std::uint64_t>(cm) + 1)) - cm));
      }
      for (const std::int32_t c : codes) {
        const Q want = fe.code_value_products(i, c), got = fe.code_value(i, c);
        ASSERT_EQ(got.raw(), want.raw()) << b->name << " ch " << i << " code " << c;
      }
    }
  }
}

TEST(Sampler, PollOnTimerTicksKeepsRunFramesScheduleFlagsAndCounters) {
  // The MCU images run the sampler from the SysTick interrupt: poll() on every tick. On ticks that
  // fall on the slots (50 µs ticks, 1 ms slots) it must give exactly run_frame()'s frames; on
  // ticks that do not (300 µs), each slot on the tick nearest its deadline (never more than the
  // lead early, never a tick late), the schedule not drifting.
  const fw::PollSequence& seq = fw::kTable1[0];
  constexpr int kFrames = 5;
  Rig<8> a(seq);
  for (int n = 0; n < kFrames; ++n) a.sampler.run_frame();
  for (const std::int64_t tick : {std::int64_t{50'000}, std::int64_t{300'000}}) {
    Rig<8> b(seq);
    const std::int64_t lead = tick / 2;
    int done = 0, polls = 0;
    for (std::int64_t j = 0; done < kFrames && polls < 100000; ++j) {
      const std::int64_t at = kStart + j * tick;
      if (at < b.clock.now_ns()) continue;  // a conversion took the clock past this tick
      b.clock.advance_ns(at - b.clock.now_ns());
      ++polls;
      if (b.sampler.poll(lead)) ++done;
    }
    ASSERT_EQ(done, kFrames) << "tick " << tick;
    EXPECT_EQ(b.sampler.counters().frames, static_cast<std::uint64_t>(kFrames));
    EXPECT_EQ(b.sampler.counters().conversions, a.sampler.counters().conversions);
    EXPECT_EQ(b.sampler.counters().resyncs, 0u);
    fw::RingBuffer<fw::RawFrame, 8> ra = a.ring;
    for (int n = 0; n < kFrames; ++n) {
      fw::RawFrame fa, fb;
      ASSERT_TRUE(ra.pop(fa));
      ASSERT_TRUE(b.ring.pop(fb));
      EXPECT_EQ(fb.seq, fa.seq);
      EXPECT_EQ(fb.present, fa.present);
      EXPECT_EQ(fb.code, fa.code);
      for (std::size_t k = 0; k < seq.count; ++k) {
        const std::size_t c = idx(seq.slot[k]);
        const std::int64_t due = sched(n, seq.count, static_cast<std::int64_t>(k));
        if (tick == 50'000) {
          EXPECT_EQ(fb.t_ns[c], fa.t_ns[c]) << "frame " << n << " slot " << k;
          EXPECT_EQ(fb.ch_flags[c], fa.ch_flags[c]);
        } else {
          EXPECT_GE(fb.t_ns[c], due - lead) << "frame " << n << " slot " << k;
          EXPECT_LT(fb.t_ns[c], due + lead) << "frame " << n << " slot " << k;
        }
      }
      if (tick == 50'000) {
        EXPECT_EQ(fb.flags, fa.flags);
      }
    }
  }
}

TEST(FrameResult, InstantBeyondNineExaNsIsZeroForTheCanTiming) {
  // A raw log can carry any instant; the CAN timing adds a frame period to it, so an instant past
  // ±9e18 ns counts as 0 (no signed overflow), and one inside is kept to the ns.
  fw::FrameResult r;
  const std::int64_t kIn[] = {0, 1, -1, 1'700'000'000'123'456'789, -8'999'999'999'999'999'999,
                              8'999'999'999'999'999'999};
  for (const std::int64_t t : kIn) {
    r.t_ref_ns = t;
    EXPECT_EQ(r.t_ref_ns_bounded(), t);
  }
  const std::int64_t kOut[] = {9'000'000'000'000'000'000, -9'000'000'000'000'000'000,
                               std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min()};
  for (const std::int64_t t : kOut) {
    r.t_ref_ns = t;
    EXPECT_EQ(r.t_ref_ns_bounded(), 0) << t;
  }
  r.t_ref_ns = 1'500'000'000;
  EXPECT_EQ(r.t_s(), 1.5);
}
