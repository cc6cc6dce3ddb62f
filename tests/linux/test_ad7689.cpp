// The AD7689 driver against the chip model: per-channel codes, the configuration pipeline, the
// exact CFG words, protocol errors as Status, the optional CNV / EOC lines, and the driver under
// fw::Sampler.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "ad7689_model.hpp"
#include "fakes.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/hal/linux/ad7689.hpp"
#include "mwd/hal/linux/linux_clock.hpp"

namespace {

using mwd::hal::Status;
using mwd::hal::linux_hal::Ad7689;
using mwd::hal::linux_hal::Ad7689Config;
using mwd::test::Ad7689Cfg;
using mwd::test::Ad7689Error;
using mwd::test::Ad7689Model;
using mwd::test::ManualClock;
namespace ad = mwd::hal::linux_hal::ad7689;

std::uint16_t code_of(std::uint8_t ch) { return static_cast<std::uint16_t>(1000u * (ch + 1u) + ch); }

// The CFG words by hand (datasheet bit table), not through ad7689::cfg_word():
//   13 CFG=1 | 12..10 INCC=111 (unipolar, GND) | 9..7 INx | 6 BW=1 (full) | 5..3 REF | 2..1 SEQ=00
//   | 0 RB=0 (read back)  →  0b1_111_xxx_1_rrr_00_0
constexpr std::uint16_t kWordIn0Int4096 = 0x3C48;  // REF=001 internal 4.096 V
constexpr std::uint16_t kWordIn0ExtBuf = 0x3C78;   // REF=111 external, buffer on
std::uint16_t word(std::uint16_t in0_word, std::uint8_t ch) { return static_cast<std::uint16_t>(in0_word | ch << 7); }

struct Rig {
  explicit Rig(Ad7689Config c = {}) : model(code_of, &clock, ad::kTconvMax_ns), adc(model, clock, c) {}
  ManualClock clock;
  Ad7689Model model;
  Ad7689 adc;
};

TEST(Ad7689, CodeMaxIs65535) {
  Rig r;
  EXPECT_EQ(r.adc.code_max(), 65535);
}

TEST(Ad7689, InitDoesTwoPowerUpDummyConversionsWritingIn0) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  ASSERT_EQ(r.model.cfg_writes().size(), 2u);
  for (const Ad7689Cfg& c : r.model.cfg_writes()) EXPECT_EQ(c.word, kWordIn0Int4096);
  EXPECT_TRUE(r.model.errors().empty());
  // The first write was loaded at the end of the first dummy conversion (that one still ran on
  // the power-up register): the conversion the second transfer started is already IN0.
  EXPECT_EQ(r.model.reg(), kWordIn0Int4096);
  ASSERT_EQ(r.model.log().size(), 2u);
  EXPECT_EQ(r.model.log()[0].converted, 0) << "power-up sequencer, first slot IN0";
  EXPECT_EQ(r.model.log()[1].converted, 0);
}

TEST(Ad7689, EveryChannelAfterSelectGetsItsOwnCode) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  const std::uint8_t order[] = {0, 1, 2, 3, 4, 5, 6, 7, 7, 3, 0, 5, 2, 6, 1, 4, 4, 0};
  for (std::uint8_t ch : order) {
    ASSERT_EQ(r.adc.select(ch), Status::kOk);
    std::int32_t code = -1;
    ASSERT_EQ(r.adc.convert(code), Status::kOk) << "channel " << int(ch);
    EXPECT_EQ(code, code_of(ch)) << "channel " << int(ch);
  }
  EXPECT_TRUE(r.model.errors().empty());
  EXPECT_EQ(r.adc.readback_errors(), 0u);
}

TEST(Ad7689, CfgWordsAreExactlyUnipolarGndInxFullBandwidthChosenReference) {
  for (const auto& [ref, in0] : {std::pair{ad::Ref::kInternal4V096, kWordIn0Int4096},
                                 std::pair{ad::Ref::kExternalBuffered, kWordIn0ExtBuf}}) {
    Ad7689Config c;
    c.ref = ref;
    Rig r(c);
    ASSERT_EQ(r.adc.init(), Status::kOk);
    for (std::uint8_t ch = 0; ch < 8; ++ch) {
      const std::size_t before = r.model.cfg_writes().size();
      ASSERT_EQ(r.adc.select(ch), Status::kOk);
      std::int32_t code = 0;
      ASSERT_EQ(r.adc.convert(code), Status::kOk);
      const auto& w = r.model.cfg_writes();
      if (ch == 0) {
        EXPECT_EQ(w.size(), before) << "IN0 is already configured by init: no write";
        continue;
      }
      ASSERT_EQ(w.size(), before + 1) << "one CFG write per channel change, none in convert()";
      const Ad7689Cfg& d = w.back();
      EXPECT_EQ(d.word, word(in0, ch));
      EXPECT_TRUE(d.overwrite);
      EXPECT_EQ(d.incc, 7);  // unipolar, referenced to GND
      EXPECT_EQ(d.inx, ch);
      EXPECT_TRUE(d.full_bw);
      EXPECT_EQ(d.ref, static_cast<std::uint8_t>(ref));
      EXPECT_EQ(d.seq, 0);  // sequencer off
      EXPECT_TRUE(d.readback);
    }
    EXPECT_TRUE(r.model.errors().empty());
  }
}

TEST(Ad7689, ReselectingTheSameChannelWritesNothing) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  ASSERT_EQ(r.adc.select(3), Status::kOk);
  const std::size_t writes = r.model.cfg_writes().size();
  const std::uint64_t transfers = r.adc.transfers();
  ASSERT_EQ(r.adc.select(3), Status::kOk);
  EXPECT_EQ(r.model.cfg_writes().size(), writes);
  EXPECT_EQ(r.adc.transfers(), transfers);
}

// The pipeline as the model logs it: the select() transfer writes CFG(ch) but the conversion its
// end starts is still of the old channel; the first convert() transfer starts the conversion of
// ch; the second reads it. Data of a transfer = conversion started at the end of the previous one,
// configured by the CFG written two transfers before.
TEST(Ad7689, PipelineLatencyIsTwoTransfersAndHonoured) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  ASSERT_EQ(r.adc.select(2), Status::kOk);
  std::int32_t code = 0;
  ASSERT_EQ(r.adc.convert(code), Status::kOk);  // now converting IN2
  const std::size_t k = r.model.log().size();
  ASSERT_EQ(r.adc.select(6), Status::kOk);
  ASSERT_EQ(r.adc.convert(code), Status::kOk);
  const auto& log = r.model.log();
  ASSERT_EQ(log.size(), k + 3) << "select = 1 transfer, convert = 2";
  EXPECT_TRUE(log[k].wrote);
  EXPECT_EQ(log[k].din14, word(kWordIn0Int4096, 6));
  EXPECT_EQ(log[k].converted, 2) << "the conversion started by the writing transfer is still IN2";
  EXPECT_FALSE(log[k + 1].wrote);
  EXPECT_EQ(log[k + 1].din14, 0) << "keep = all-zero DIN (overwrite bit clear)";
  EXPECT_EQ(log[k + 1].data, code_of(2)) << "discarded: the stale IN2 result";
  EXPECT_EQ(log[k + 1].converted, 6) << "two CNV edges after the write: IN6 is sampled";
  EXPECT_EQ(log[k + 2].data, code_of(6));
  EXPECT_EQ(code, code_of(6));
}

TEST(Ad7689, ANaiveOneTransferReadAfterTheWriteGetsTheOldChannel) {
  // What the pipeline does to a driver that ignores it (raw transfers on the model).
  ManualClock clock;
  Ad7689Model m(code_of, &clock);
  std::array<std::uint8_t, 4> tx{}, rx{};
  auto xfer = [&](std::uint16_t cfg) {
    clock.advance(10'000);
    const auto din = static_cast<std::uint16_t>(cfg << 2);
    tx = {static_cast<std::uint8_t>(din >> 8), static_cast<std::uint8_t>(din), 0, 0};
    EXPECT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kOk);
    return static_cast<std::uint16_t>(rx[0] << 8 | rx[1]);
  };
  xfer(word(kWordIn0Int4096, 1));
  xfer(word(kWordIn0Int4096, 1));  // power-up dummies done: converting IN1
  EXPECT_EQ(xfer(word(kWordIn0Int4096, 4)), code_of(1));
  EXPECT_EQ(xfer(0), code_of(1)) << "one transfer after writing IN4: still IN1";
  EXPECT_EQ(xfer(0), code_of(4)) << "two transfers after: IN4";
}

TEST(Ad7689, TheCodeIsSampledDuringConvertNotAtSelect) {
  ManualClock clock;
  std::uint16_t level = 100;
  Ad7689Model m([&](std::uint8_t) { return level; }, &clock);
  Ad7689 adc(m, clock);
  ASSERT_EQ(adc.init(), Status::kOk);
  level = 111;
  ASSERT_EQ(adc.select(5), Status::kOk);
  clock.advance(900'000);  // settling
  level = 222;             // the input at the instant of convert()
  const std::int64_t t_in = clock.peek();
  std::int32_t code = 0;
  ASSERT_EQ(adc.convert(code), Status::kOk);
  EXPECT_EQ(code, 222);
  EXPECT_GE(adc.last_sample_ns(), t_in);
  EXPECT_LE(adc.last_sample_ns(), clock.peek());
}

TEST(Ad7689, WaitsTconvBetweenTransfers) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  for (std::uint8_t ch = 0; ch < 8; ++ch) {
    ASSERT_EQ(r.adc.select(ch), Status::kOk);
    std::int32_t code = 0;
    ASSERT_EQ(r.adc.convert(code), Status::kOk);
  }
  const auto& log = r.model.log();
  for (std::size_t i = 1; i < log.size(); ++i)
    EXPECT_GE(log[i].t_ns - log[i - 1].t_ns, ad::kTconvMaxLowVdd_ns) << "transfer " << i;
}

TEST(Ad7689, ReadbackDisabledUsesTwoByteTransfersAndRbBit) {
  Ad7689Config c;
  c.readback = false;
  Rig r(c);
  ASSERT_EQ(r.adc.init(), Status::kOk);
  ASSERT_EQ(r.adc.select(7), Status::kOk);
  std::int32_t code = 0;
  ASSERT_EQ(r.adc.convert(code), Status::kOk);
  EXPECT_EQ(code, code_of(7));
  EXPECT_EQ(r.model.cfg_writes().back().word, word(kWordIn0Int4096, 7) | 1u);
  for (const auto& t : r.model.log()) EXPECT_EQ(t.len, 2u);
  EXPECT_TRUE(r.model.errors().empty());
}

TEST(Ad7689, ProtocolErrorInTheModelIsAStatusError) {
  // Too short a conversion wait: the model sees a read during conversion.
  Ad7689Config c;
  c.conversion_wait_ns = 500;
  Rig r(c);
  EXPECT_EQ(r.adc.init(), Status::kInvalid) << "the transport's protocol error, passed on";
  ASSERT_FALSE(r.model.errors().empty());
  EXPECT_EQ(r.model.errors().front(), Ad7689Error::kReadDuringConversion);
}

TEST(Ad7689, NonStrictModelGarbageIsCaughtByTheReadbackCheck) {
  Ad7689Config c;
  c.conversion_wait_ns = 500;
  Rig r(c);
  r.model.set_strict(false);  // behave like the chip: garbage out, no error status
  ASSERT_EQ(r.adc.init(), Status::kOk) << "the power-up results are not checked";
  EXPECT_EQ(r.adc.select(3), Status::kCorrupt) << "the first checked result was read too soon";
  std::int32_t code = 0;
  EXPECT_EQ(r.adc.convert(code), Status::kCorrupt) << "and so is every one after the resync";
  EXPECT_GE(r.adc.readback_errors(), 1u);
}

TEST(Ad7689, CorruptReadbackIsKCorruptThenTheDriverResyncs) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  ASSERT_EQ(r.adc.select(4), Status::kOk);
  r.model.corrupt_next_readback();
  std::int32_t code = 0;
  EXPECT_EQ(r.adc.convert(code), Status::kCorrupt);
  const std::uint64_t resyncs = r.adc.resyncs();
  ASSERT_EQ(r.adc.convert(code), Status::kOk);
  EXPECT_EQ(code, code_of(4));
  EXPECT_EQ(r.adc.resyncs(), resyncs + 1);
}

TEST(Ad7689, SpiFailureIsKIoErrorThenRecovers) {
  Rig r;
  ASSERT_EQ(r.adc.init(), Status::kOk);
  r.model.fail_next(1);
  EXPECT_EQ(r.adc.select(6), Status::kIoError);
  ASSERT_EQ(r.adc.select(6), Status::kOk);
  std::int32_t code = 0;
  ASSERT_EQ(r.adc.convert(code), Status::kOk);
  EXPECT_EQ(code, code_of(6));
}

TEST(Ad7689, BadArgumentsAreKInvalid) {
  Rig r;
  std::int32_t code = 0;
  EXPECT_EQ(r.adc.convert(code), Status::kInvalid) << "before init";
  EXPECT_EQ(r.adc.select(0), Status::kInvalid) << "before init";
  ASSERT_EQ(r.adc.init(), Status::kOk);
  EXPECT_EQ(r.adc.select(8), Status::kInvalid);
  for (auto incc : {ad::Incc::kBipolarCom, ad::Incc::kBipolarDiff, ad::Incc::kTemperature}) {
    Ad7689Config c;
    c.incc = incc;
    Rig b(c);
    EXPECT_EQ(b.adc.init(), Status::kInvalid);
    EXPECT_TRUE(b.model.log().empty());
  }
  Ad7689Config c;
  c.ref = static_cast<ad::Ref>(4);
  Rig b(c);
  EXPECT_EQ(b.adc.init(), Status::kInvalid);
}

TEST(Ad7689Model, FlagsWrongLengthAndCfgWithoutOverwrite) {
  Ad7689Model m(code_of);
  std::array<std::uint8_t, 4> tx{}, rx{};
  EXPECT_EQ(m.transfer(tx.data(), rx.data(), 3), Status::kInvalid);
  ASSERT_EQ(m.errors().size(), 1u);
  EXPECT_EQ(m.errors()[0], Ad7689Error::kBadLength);
  // A configuration without bit 13: the chip would ignore it.
  const auto din = static_cast<std::uint16_t>((word(kWordIn0Int4096, 2) & ~0x2000u) << 2);
  tx = {static_cast<std::uint8_t>(din >> 8), static_cast<std::uint8_t>(din), 0, 0};
  EXPECT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kInvalid);
  EXPECT_EQ(m.errors().back(), Ad7689Error::kCfgWithoutOverwrite);
  EXPECT_TRUE(m.cfg_writes().empty());
  // Reserved REF.
  const auto din2 = static_cast<std::uint16_t>((0x2000u | 7u << 10 | 1u << 6 | 4u << 3) << 2);
  tx = {static_cast<std::uint8_t>(din2 >> 8), static_cast<std::uint8_t>(din2), 0, 0};
  EXPECT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kInvalid);
  EXPECT_EQ(m.errors().back(), Ad7689Error::kReservedRef);
}

TEST(Ad7689Model, PowerUpSequencerScansAndReadbackFollowsTheData) {
  Ad7689Model m(code_of);
  std::array<std::uint8_t, 4> tx{}, rx{};
  // Power-up 0x3FFF: sequencer scanning IN0..IN7, no readback.
  for (std::uint8_t i = 0; i < 10; ++i) {
    ASSERT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kOk);
    EXPECT_EQ(m.log().back().converted, i % 8);
  }
  // Write IN3 with readback: two transfers later the data is IN3 and the readback its CFG.
  const std::uint16_t w = word(kWordIn0Int4096, 3);
  const auto din = static_cast<std::uint16_t>(w << 2);
  tx = {static_cast<std::uint8_t>(din >> 8), static_cast<std::uint8_t>(din), 0, 0};
  ASSERT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kOk);
  tx = {};
  ASSERT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kOk);
  ASSERT_EQ(m.transfer(tx.data(), rx.data(), 4), Status::kOk);
  EXPECT_EQ(static_cast<std::uint16_t>(rx[0] << 8 | rx[1]), code_of(3));
  EXPECT_EQ(static_cast<std::uint16_t>((rx[2] << 8 | rx[3]) >> 2), w);
}

TEST(Ad7689, CnvLineFramesEveryTransfer) {
  ManualClock clock;
  Ad7689Model m(code_of, &clock);
  mwd::test::RecordingOut cnv;
  Ad7689 adc(m, clock, {}, &cnv);
  ASSERT_EQ(adc.init(), Status::kOk);
  ASSERT_EQ(adc.select(1), Status::kOk);
  std::int32_t code = 0;
  ASSERT_EQ(adc.convert(code), Status::kOk);
  EXPECT_EQ(code, code_of(1));
  ASSERT_EQ(cnv.levels.size(), 2 * adc.transfers());
  for (std::size_t i = 0; i < cnv.levels.size(); ++i) EXPECT_EQ(cnv.levels[i], i % 2 == 1) << i;
  cnv.fail = true;
  EXPECT_EQ(adc.convert(code), Status::kIoError);
}

/// An EOC line: the scripted edges, each taking tCONV of (manual) time to arrive.
class TconvEdges final : public mwd::hal::EdgeInput {
 public:
  TconvEdges(mwd::test::ScriptedEdges& inner, ManualClock& clock) : inner_(inner), clock_(clock) {}
  Status wait_edge(std::int64_t t, mwd::hal::Edge& e, std::int64_t& ts) override {
    clock_.advance(ad::kTconvMax_ns);
    return inner_.wait_edge(t, e, ts);
  }

 private:
  mwd::test::ScriptedEdges& inner_;
  ManualClock& clock_;
};

TEST(Ad7689, EocLineIsWaitedForAndItsAbsenceIsKTimeout) {
  ManualClock clock;
  Ad7689Model m(code_of, &clock);
  mwd::test::ScriptedEdges script;
  TconvEdges eoc(script, clock);
  Ad7689Config c;
  c.conversion_wait_ns = 0;  // the EOC edge paces the transfers instead
  Ad7689 adc(m, clock, c, nullptr, &eoc);
  // One falling edge per conversion; the rising ones in between are skipped.
  for (int i = 0; i < 8; ++i) {
    script.script.push_back({Status::kOk, mwd::hal::Edge::kRising, 0});
    script.script.push_back({Status::kOk, mwd::hal::Edge::kFalling, 0});
  }
  ASSERT_EQ(adc.init(), Status::kOk);
  ASSERT_EQ(adc.select(2), Status::kOk);
  std::int32_t code = 0;
  ASSERT_EQ(adc.convert(code), Status::kOk);
  EXPECT_EQ(code, code_of(2));
  EXPECT_TRUE(m.errors().empty()) << "every transfer came at least tCONV after its CNV edge";
  script.script.clear();
  script.next = 0;
  EXPECT_EQ(adc.convert(code), Status::kTimeout);
}

TEST(Ad7689, WithTheRealLinuxClockTheWaitsAreLongEnough) {
  mwd::hal::linux_hal::LinuxClock clock(50'000);  // spin the µs waits
  Ad7689Model m(code_of, &clock, ad::kTconvMaxLowVdd_ns);
  Ad7689 adc(m, clock);
  ASSERT_EQ(adc.init(), Status::kOk);
  for (int rep = 0; rep < 50; ++rep) {
    for (std::uint8_t ch = 0; ch < 8; ++ch) {
      ASSERT_EQ(adc.select(ch), Status::kOk);
      std::int32_t code = 0;
      ASSERT_EQ(adc.convert(code), Status::kOk);
      ASSERT_EQ(code, code_of(ch));
    }
  }
  EXPECT_TRUE(m.errors().empty());
}

// The driver under the firmware's sampling loop: every channel of a Table 1 frame gets the code
// of the mux input the board wires it to.
TEST(Ad7689, UnderTheSamplerEveryChannelGetsItsInput) {
  namespace fw = mwd::fw;
  namespace algo = mwd::algo;
  fw::BoardConfig board{};
  board.name = "ad7689-test";
  board.vref_v = 4.096;
  board.code_max = 65535;
  board.mux_address = {5, 3, 7, 0, 1, 2, 6, 4};
  for (auto& a : board.analog) a = {0.0, 1.0};
  board.settle_ns = 900'000;
  board.conversion_ns = 100'000;
  board.late_tolerance_ns = 50'000;
  board.stuck_frames = 0;
  board.vsup_min_v = 0.0;
  ManualClock clock(1'000'000, 100);
  Ad7689Model m(code_of, &clock);
  Ad7689 adc(m, clock);
  ASSERT_EQ(adc.init(), Status::kOk);
  fw::RingBuffer<fw::RawFrame, 8> ring;
  fw::Sampler<8> s(adc, clock, board, fw::kTable1[0], board.slot_ns(), ring);
  for (int n = 0; n < 4; ++n) s.run_frame();
  EXPECT_EQ(s.counters().dropped, 0u);
  EXPECT_EQ(s.counters().frames, 4u);
  fw::RawFrame f;
  int frames = 0;
  while (ring.pop(f)) {
    ++frames;
    for (std::size_t c = 0; c < algo::kNumChannels; ++c) {
      ASSERT_TRUE(f.present & (1u << c));
      EXPECT_EQ(f.code[c], code_of(board.mux_address[c])) << "channel " << c;
    }
  }
  EXPECT_EQ(frames, 4);
  EXPECT_TRUE(m.errors().empty());
}

}  // namespace
