// The CAN protocol's less travelled paths: the raw-diagnostics messages (packing, clamping, the
// schedule that sends them, the surface decoder that checks them), the reference-gravity, raw-diag
// and mode commands, the candump parser's remote/CAN FD/interface errors, and the surface line
// reader's bounded lines across block boundaries.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "mwd/fw/can/command.hpp"
#include "mwd/fw/can/schedule.hpp"
#include "mwd/fw/can/telemetry.hpp"
#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/reader.hpp"

namespace can = mwd::fw::can;
namespace algo = mwd::algo;
using namespace mwd;

namespace {

can::RawCodes codes() {
  can::RawCodes rc;
  for (std::size_t i = 0; i < algo::kNumChannels; ++i) rc.code[i] = 1000 * static_cast<std::int32_t>(i + 1) + 7;
  rc.seq = 0x12345u;
  return rc;
}

double sig(const can::Frame& f, can::Msg m, const char* name) {
  const can::MessageDef& d = can::def(m);
  return can::unpack(d, static_cast<std::size_t>(can::signal_index(d, name)), f);
}

std::int32_t code_of(const can::RawCodes& rc, algo::Channel ch) {
  return rc.code[static_cast<std::size_t>(algo::index(ch))];
}

}  // namespace

TEST(CanRaw, EachRawMessageCarriesItsChannelsCodes) {
  const can::RawCodes rc = codes();
  using algo::Channel;
  const can::Frame g = can::pack_raw(can::Msg::kRawG, 3, 5, rc);
  EXPECT_EQ(g.id, can::make_id(can::Msg::kRawG, 3));
  EXPECT_TRUE(can::e2e_crc_ok(g));
  EXPECT_EQ(can::e2e_counter(g), 5);
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGx"), code_of(rc, Channel::gx));
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGy"), code_of(rc, Channel::gy));
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGz"), code_of(rc, Channel::gz));
  const can::Frame m = can::pack_raw(can::Msg::kRawM, 3, 6, rc);
  EXPECT_EQ(m.id, can::make_id(can::Msg::kRawM, 3));
  EXPECT_EQ(sig(m, can::Msg::kRawM, "RawMx"), code_of(rc, Channel::mx));
  EXPECT_EQ(sig(m, can::Msg::kRawM, "RawMy"), code_of(rc, Channel::my));
  EXPECT_EQ(sig(m, can::Msg::kRawM, "RawMz"), code_of(rc, Channel::mz));
  const can::Frame a = can::pack_raw(can::Msg::kRawAux, 3, 7, rc);
  EXPECT_EQ(a.id, can::make_id(can::Msg::kRawAux, 3));
  EXPECT_EQ(sig(a, can::Msg::kRawAux, "RawVsup"), code_of(rc, Channel::vsup));
  EXPECT_EQ(sig(a, can::Msg::kRawAux, "RawTemp"), code_of(rc, Channel::temp));
  EXPECT_EQ(sig(a, can::Msg::kRawAux, "RawFrameSeq"), 0x2345);  // low 16 bits of the frame number
  // Any other message id asked for is sent as the aux message (never a mislabelled frame).
  const can::Frame other = can::pack_raw(can::Msg::kHealth, 3, 7, rc);
  EXPECT_EQ(other.id, a.id);
  EXPECT_EQ(other.data, a.data);
}

TEST(CanRaw, CodesClampToTheSixteenBitSignal) {
  can::RawCodes rc;
  rc.code[static_cast<std::size_t>(algo::index(algo::Channel::gx))] = -5;
  rc.code[static_cast<std::size_t>(algo::index(algo::Channel::gy))] = 70000;
  rc.code[static_cast<std::size_t>(algo::index(algo::Channel::gz))] = 65535;
  const can::Frame g = can::pack_raw(can::Msg::kRawG, 0, 0, rc);
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGx"), 0);
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGy"), 65535);
  EXPECT_EQ(sig(g, can::Msg::kRawG, "RawGz"), 65535);
}

TEST(CanRaw, ScheduleSendsTheThreeRawMessagesEveryRawPeriodAndTheDecoderAcceptsThem) {
  can::Rates rates;
  rates.raw_ms = 100;
  can::TxQueue<64> q;
  can::Scheduler<64> s(6, rates);
  fw::FrameResult fr;
  can::Health h;
  const can::RawCodes rc = codes();
  surface::Decoder dec;
  int raw[3] = {0, 0, 0};
  for (std::int64_t t = 0; t < 2'000'000'000LL; t += 1'000'000) {  // 2 s at 1 ms ticks
    s.tick(t, &fr, h, &rc, q);
    can::Frame f;
    while (q.pop(f)) {
      surface::CandumpRecord r;
      r.frame = f;
      r.t_us = t / 1000;
      const surface::Decoded d = dec.decode(r);
      ASSERT_EQ(d.status, surface::Status::kOk) << surface::to_string(d.status);
      ASSERT_NE(d.msg, nullptr);
      EXPECT_EQ(d.node, 6);
      if (d.msg->msg == can::Msg::kRawG) ++raw[0];
      if (d.msg->msg == can::Msg::kRawM) ++raw[1];
      if (d.msg->msg == can::Msg::kRawAux) {
        ++raw[2];
        EXPECT_EQ(sig(f, can::Msg::kRawAux, "RawFrameSeq"), 0x2345);
      }
    }
  }
  EXPECT_EQ(raw[0], 20);
  EXPECT_EQ(raw[1], 20);
  EXPECT_EQ(raw[2], 20);
  EXPECT_EQ(q.dropped(), 0u);
  // Without raw codes (no conversion yet) nothing raw is sent, whatever the rate.
  can::TxQueue<64> q2;
  can::Scheduler<64> s2(6, rates);
  s2.tick(0, &fr, h, nullptr, q2);
  can::Frame f;
  while (q2.pop(f)) {
    std::uint8_t node = 0;
    const can::MessageDef* m = can::lookup(f.id, f.extended, node);
    ASSERT_NE(m, nullptr);
    EXPECT_NE(m->msg, can::Msg::kRawG);
  }
}

// ---- commands -------------------------------------------------------------------------------

namespace {

struct Ack {
  can::AckResult result;
  int after;
};

Ack ack(const can::CommandOutcome& o) {
  const can::MessageDef& m = can::def(can::Msg::kCommandAck);
  EXPECT_TRUE(o.for_us);
  EXPECT_TRUE(can::e2e_crc_ok(o.ack));
  return {static_cast<can::AckResult>(static_cast<int>(can::unpack(m, 3, o.ack))),
          static_cast<int>(can::unpack(m, 6, o.ack))};
}

}  // namespace

TEST(CanCommandEdges, ReferenceGravityIsAConfigurationCommand) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  const double g[] = {1.02};
  const auto o = p.process(can::make_command(4, 1, can::CommandCode::kSetReferenceGravity, g, 1),
                           can::ProbeState::kIdle, cfg);
  EXPECT_EQ(ack(o).result, can::AckResult::kAccepted);
  EXPECT_TRUE(o.applied);
  EXPECT_NEAR(o.config.ref.gtotal_g, 1.02, 1e-4);  // 0.0001 g resolution
  EXPECT_EQ(o.config.ref.btotal_nT, cfg.ref.btotal_nT);
  const auto s = p.process(can::make_command(4, 2, can::CommandCode::kSetReferenceGravity, g, 1),
                           can::ProbeState::kSampling, cfg);
  EXPECT_EQ(ack(s).result, can::AckResult::kUnsafeState);
  EXPECT_FALSE(s.applied);
  EXPECT_EQ(s.config.ref.gtotal_g, cfg.ref.gtotal_g);
}

TEST(CanCommandEdges, RawDiagnosticsPeriodIsCheckedAgainstTheBusLoad) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  const double period[] = {1000};
  const auto o = p.process(can::make_command(4, 1, can::CommandCode::kSetRawDiag, period, 1),
                           can::ProbeState::kSampling, cfg);  // allowed while sampling
  EXPECT_EQ(ack(o).result, can::AckResult::kAccepted);
  EXPECT_EQ(o.config.rates.raw_ms, 1000);
  EXPECT_EQ(o.config.rates.fast_tf_ms, cfg.rates.fast_tf_ms);
  EXPECT_EQ(o.config.rates.stream_ms, cfg.rates.stream_ms);
  // The fastest raw period on top of a fast schedule: refused if over the budget, like SET_RATES.
  can::ProbeConfig fast = cfg;
  fast.rates.fast_tf_ms = 2;
  fast.rates.stream_ms = 20;
  can::Rates want = fast.rates;
  want.raw_ms = 20;
  ASSERT_GT(can::bus_load(want), can::kBusLoadBudget);
  const double p20[] = {20};
  const auto b = p.process(can::make_command(4, 2, can::CommandCode::kSetRawDiag, p20, 1),
                           can::ProbeState::kSampling, fast);
  EXPECT_EQ(ack(b).result, can::AckResult::kBusLoad);
  EXPECT_EQ(b.config.rates.raw_ms, fast.rates.raw_ms);
  // 0 switches the raw diagnostics off.
  const double off[] = {0};
  can::ProbeConfig on = cfg;
  on.rates.raw_ms = 500;
  const auto z = p.process(can::make_command(4, 3, can::CommandCode::kSetRawDiag, off, 1),
                           can::ProbeState::kIdle, on);
  EXPECT_EQ(ack(z).result, can::AckResult::kAccepted);
  EXPECT_EQ(z.config.rates.raw_ms, 0);
}

TEST(CanCommandEdges, ModeCommandSwitchesBetweenIdleAndSamplingAndTheAckSaysSo) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  const double idle[] = {0}, sampling[] = {1};
  const auto o = p.process(can::make_command(4, 1, can::CommandCode::kSetMode, idle, 1),
                           can::ProbeState::kSampling, cfg);
  const Ack a = ack(o);
  EXPECT_EQ(a.result, can::AckResult::kAccepted);
  EXPECT_EQ(o.config.mode, can::ProbeState::kIdle);
  EXPECT_EQ(a.after, static_cast<int>(can::ProbeState::kIdle));
  const auto o2 = p.process(can::make_command(4, 2, can::CommandCode::kSetMode, sampling, 1),
                            can::ProbeState::kIdle, o.config);
  EXPECT_EQ(ack(o2).result, can::AckResult::kAccepted);
  EXPECT_EQ(o2.config.mode, can::ProbeState::kSampling);
  EXPECT_EQ(ack(o2).after, static_cast<int>(can::ProbeState::kSampling));
  // A refused command leaves the probe in the state it was in, and the ack reports that state.
  const double method[] = {1};
  const auto r = p.process(can::make_command(4, 3, can::CommandCode::kSetMethod, method, 1),
                           can::ProbeState::kSampling, o2.config);
  EXPECT_EQ(ack(r).result, can::AckResult::kUnsafeState);
  EXPECT_EQ(ack(r).after, static_cast<int>(can::ProbeState::kSampling));
}

// ---- candump parser -------------------------------------------------------------------------

TEST(SurfaceCandumpEdges, RemoteAndFdFramesAndTheirErrors) {
  surface::CandumpRecord r;
  const char* why = nullptr;
  ASSERT_EQ(surface::parse_candump_line("(1.000000) can0 18D00030#R8", r, why), surface::LineKind::kFrame);
  EXPECT_TRUE(r.rtr);
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.dlc, 8);
  ASSERT_EQ(surface::parse_candump_line("(1.000000) can0 123##0" + std::string("00.11.22"), r, why),
            surface::LineKind::kFrame);
  EXPECT_TRUE(r.fd);
  EXPECT_EQ(r.fd_len, 3);
  struct Case {
    std::string line, why;
  };
  const Case cases[] = {
      {"(1.000000) can0 123#R9", "bad remote frame DLC"},
      {"(1.000000) can0 123#R12", "bad remote frame DLC"},
      {"(1.000000) can0 123#RX", "bad remote frame DLC"},
      {"(1.000000) can0 123##", "CAN FD flags missing"},
      {"(1.000000) can0 123##G00", "CAN FD flags missing"},
      {"(1.000000) can0 123##10G", "bad hex byte in CAN FD data"},
      {"(1.000000) can0 123##1" + std::string(130, 'A'), "CAN FD data longer than 64 bytes"},
      {"(1.000000) can0 40000000#00", "29-bit id above 0x1FFFFFFF"},
      {"(1.000000) can0 123456789#00", "CAN id longer than 8 hex digits"},
      {"(1.000000) can0123456789abcdef 123#00", "interface name longer than 16"},
      {"(1.000000) ca\"n0 123#00", "bad character in interface name"},
      {"(1.0000000000) can0 123#00", "timestamp fraction too long"},
      {"(1.000000)can0 123#00", "expected ' ' after timestamp"},
      {"(1.000000) can0 123#000", "odd number of hex digits in data"},
      {"(1.000000) can0 123#0.", "bad hex digit in data"},
  };
  for (const Case& c : cases) {
    why = nullptr;
    EXPECT_EQ(surface::parse_candump_line(c.line, r, why), surface::LineKind::kMalformed) << c.line;
    ASSERT_NE(why, nullptr) << c.line;
    EXPECT_EQ(std::string(why), c.why) << c.line;
  }
}

TEST(SurfaceCandumpEdges, FormatWritesRemoteFramesAndRespectsTheBuffer) {
  surface::CandumpRecord r;
  r.t_us = 1700000000008640;
  r.frame.id = 0x123;
  r.frame.extended = false;
  r.rtr = true;
  char buf[64];
  EXPECT_EQ(surface::format_candump_line(r, buf, sizeof buf), 30u);
  EXPECT_STREQ(buf, "(1700000000.008640) can0 123#R");
  // Round trip through the parser.
  surface::CandumpRecord back;
  const char* why = nullptr;
  ASSERT_EQ(surface::parse_candump_line(buf, back, why), surface::LineKind::kFrame);
  EXPECT_TRUE(back.rtr);
  EXPECT_EQ(back.t_us, r.t_us);
  // A short buffer: cut, terminated, never overrun.
  r.rtr = false;
  r.frame.dlc = 8;
  char small[20];
  std::memset(small, 'x', sizeof small);
  const std::size_t n = surface::format_candump_line(r, small, sizeof small);
  EXPECT_EQ(n, sizeof small - 1);
  EXPECT_EQ(small[sizeof small - 1], '\0');
}

// ---- line reader ----------------------------------------------------------------------------

namespace {

std::vector<std::pair<std::string, bool>> read_all(const std::string& text, std::size_t block) {
  std::FILE* f = std::tmpfile();
  EXPECT_NE(f, nullptr);
  if (!f) return {};
  EXPECT_EQ(std::fwrite(text.data(), 1, text.size(), f), text.size());
  std::rewind(f);
  surface::LineReader reader(f, block);
  std::vector<std::pair<std::string, bool>> v;
  std::string_view line;
  bool too_long = false;
  while (reader.next(line, too_long)) v.emplace_back(std::string(line), too_long);
  EXPECT_EQ(std::fclose(f), 0);
  return v;
}

}  // namespace

TEST(SurfaceLineReader, LongLinesAreCutOnceAndTheRestIsSkipped) {
  const std::size_t kMax = surface::LineReader::kMaxLine;
  const std::string long_line(3 * kMax + 17, 'z');
  const std::string text = "first\n" + long_line + "\nafter\n" + std::string(kMax + 1, 'y') + "\nlast";
  for (std::size_t block : {std::size_t{64}, std::size_t{1000}, std::size_t{1} << 20}) {
    SCOPED_TRACE(block);
    const auto v = read_all(text, block);
    ASSERT_EQ(v.size(), 5u);
    EXPECT_EQ(v[0], std::make_pair(std::string("first"), false));
    EXPECT_EQ(v[1].first, std::string(kMax, 'z'));
    EXPECT_TRUE(v[1].second);
    EXPECT_EQ(v[2], std::make_pair(std::string("after"), false));
    EXPECT_EQ(v[3].first, std::string(kMax, 'y'));
    EXPECT_TRUE(v[3].second);
    EXPECT_EQ(v[4], std::make_pair(std::string("last"), false));  // no final newline: still a line
  }
  // Exactly kMax characters is not too long; an empty input has no line.
  const auto ok = read_all(std::string(kMax, 'a') + "\n", 64);
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_FALSE(ok[0].second);
  EXPECT_TRUE(read_all("", 64).empty());
  // Garbage with no newline at all ends the input after one cut line.
  const auto g = read_all(std::string(5 * kMax, 'g'), 64);
  ASSERT_EQ(g.size(), 1u);
  EXPECT_TRUE(g[0].second);
}
