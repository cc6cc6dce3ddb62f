// The CAN protocol library (firmware/include/mwd/fw/can/) and the surface decoder's checks:
// packer ↔ unpacker round trips at every signal's extremes, the DBC against the table, the
// transmit queue, the schedule and its bus-load budget, the command handler, the frame statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "mwd/fw/can/command.hpp"
#include "mwd/fw/can/schedule.hpp"
#include "mwd/surface/candump.hpp"
#include "mwd/surface/dbc.hpp"
#include "mwd/surface/decode.hpp"

namespace can = mwd::fw::can;
using namespace mwd;

namespace {

std::string read_text(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Packs message m with the active signals at the values `pick(signal)` for multiplexer `mux`.
template <class Pick>
can::Frame pack_with(const can::MessageDef& m, std::int32_t mux, Pick pick, std::vector<double>& v) {
  v.assign(m.nsig, 0.0);
  for (std::uint8_t i = 2; i < m.nsig; ++i) {
    if (m.sig[i].mux == can::kMuxer) {
      v[i] = mux;
    } else if (can::signal_active(m.sig[i], mux)) {
      v[i] = pick(m.sig[i]);
    }
  }
  return can::pack(m.msg, 5, 9, v.data(), v.size());
}

std::vector<std::int32_t> mux_values(const can::MessageDef& m) {
  std::set<std::int32_t> s;
  for (std::uint8_t i = 0; i < m.nsig; ++i)
    if (m.sig[i].mux >= 0) s.insert(m.sig[i].mux);
  if (s.empty()) return {-1};
  return {s.begin(), s.end()};
}

}  // namespace

TEST(CanMessages, TableIsConsistent) {
  std::set<std::uint8_t> functions;
  for (std::size_t k = 0; k < can::kNumMsgs; ++k) {
    const can::MessageDef& m = can::kMessages[k];
    EXPECT_EQ(static_cast<std::size_t>(m.msg), k);
    EXPECT_TRUE(functions.insert(m.function).second) << m.name;
    EXPECT_EQ(m.dlc, 8);
    ASSERT_GE(m.nsig, 2);
    EXPECT_STREQ(m.sig[0].name, "E2E_CRC");
    EXPECT_STREQ(m.sig[1].name, "E2E_Counter");
    // No two signals of one multiplexer group overlap, none leaves the frame.
    for (std::int32_t mux : mux_values(m)) {
      std::uint64_t used = 0;
      for (std::uint8_t i = 0; i < m.nsig; ++i) {
        const can::SignalDef& s = m.sig[i];
        if (!can::signal_active(s, mux)) continue;
        ASSERT_LE(s.start + s.len, 8u * m.dlc) << m.name << "." << s.name;
        const std::uint64_t bits = can::low_mask(s.len) << s.start;
        EXPECT_EQ(used & bits, 0u) << m.name << "." << s.name << " overlaps";
        used |= bits;
        // The physical range fits the raw range.
        const double rmin = s.is_signed ? -std::ldexp(1.0, s.len - 1) : 0.0;
        const double rmax = s.is_signed ? std::ldexp(1.0, s.len - 1) - 1 : std::ldexp(1.0, s.len) - 1;
        EXPECT_GE((s.min - s.offset) / s.factor, rmin - 1e-6) << s.name;
        EXPECT_LE((s.max - s.offset) / s.factor, rmax + 1e-6) << s.name;
      }
    }
  }
}

TEST(CanMessages, RoundTripAtTheExtremesOfEverySignal) {
  for (const can::MessageDef& m : can::kMessages) {
    for (std::int32_t mux : mux_values(m)) {
      for (int which = 0; which < 4; ++which) {
        std::vector<double> v;
        auto pick = [&](const can::SignalDef& s) {
          switch (which) {
            case 0:
              return s.min;
            case 1:
              return s.max;
            case 2:
              return 0.5 * (s.min + s.max);
            default:
              return s.min + s.factor;  // one LSB above the bottom
          }
        };
        const can::Frame f = pack_with(m, mux, pick, v);
        EXPECT_EQ(f.id, can::make_id(m.msg, 5));
        EXPECT_TRUE(can::e2e_crc_ok(f)) << m.name;
        EXPECT_EQ(can::e2e_counter(f), 9);
        EXPECT_EQ(can::mux_value(m, f), mux);
        std::uint8_t node = 0;
        EXPECT_EQ(can::lookup(f.id, true, node), &m);
        EXPECT_EQ(node, 5);
        for (std::uint8_t i = 2; i < m.nsig; ++i) {
          if (!can::signal_active(m.sig[i], mux)) continue;
          EXPECT_NEAR(can::unpack(m, i, f), v[i], 0.5 * m.sig[i].factor + 1e-9)
              << m.name << "." << m.sig[i].name << " case " << which;
        }
      }
    }
  }
}

TEST(CanMessages, PackingClampsAndNeverWritesOutsideTheSignal) {
  const can::MessageDef& m = can::def(can::Msg::kStreamField);
  const double v[] = {0, 0, 1e9, -5, NAN};
  const can::Frame f = can::pack(m.msg, 0, 0, v, 5);
  EXPECT_NEAR(can::unpack(m, 2, f), m.sig[2].max, 1e-9);
  EXPECT_NEAR(can::unpack(m, 3, f), 0, 1e-9);
  EXPECT_NEAR(can::unpack(m, 4, f), -90, 1e-9);  // NaN packs as min
  EXPECT_EQ(f.data[1] & 0xF0, 0);                // spare bits stay 0
}

TEST(CanMessages, QcSignalsAreTheFlagVocabulary) {
  const can::MessageDef& m = can::def(can::Msg::kStreamQc);
  std::size_t qc = 0;
  for (std::uint8_t i = 0; i < m.nsig; ++i) {
    const std::string name = m.sig[i].name;
    if (name.rfind("QC_", 0) != 0) continue;
    ++qc;
    const std::uint32_t bit = 1u << can::qc_flag_bit(m.sig[i].start);
    bool found = false;
    for (const auto& fn : algo::kFlagNames)
      if (fn.bit == bit) {
        EXPECT_EQ(name, std::string("QC_") + fn.name);
        found = true;
      }
    EXPECT_TRUE(found) << name;
  }
  EXPECT_EQ(qc, std::size(algo::kFlagNames));
  fw::FrameResult r;
  r.flags = algo::kFlagBTotal | algo::kFlagOverrun | algo::kFlagWarmup;
  const can::Frame f = can::pack_stream_qc(0, 0, r, 7, 85.0);
  for (std::uint8_t i = 4; i < m.nsig; ++i)
    EXPECT_EQ(can::unpack(m, i, f) > 0.5, ((r.flags >> can::qc_flag_bit(m.sig[i].start)) & 1u) != 0)
        << m.sig[i].name;
  EXPECT_EQ(can::unpack(m, 2, f), 7);
  EXPECT_NEAR(can::unpack(m, 3, f), 85.0, 0.05);
}

TEST(CanMessages, E2eCrcCoversTheIdAndEveryByte) {
  fw::FrameResult r;
  r.inc_deg = 45;
  const can::Frame f = can::pack_stream_angles(0, 3, r);
  for (std::size_t b = 1; b < 8; ++b)
    for (int bit = 0; bit < 8; ++bit) {
      can::Frame g = f;
      g.data[b] = static_cast<std::uint8_t>(g.data[b] ^ (1u << bit));
      EXPECT_FALSE(can::e2e_crc_ok(g)) << b << ":" << bit;
    }
  can::Frame other_node = f;
  other_node.id = can::make_id(can::Msg::kStreamAngles, 1);
  EXPECT_FALSE(can::e2e_crc_ok(other_node));
  can::Frame other_msg = f;
  other_msg.id = can::make_id(can::Msg::kFastToolface, 0);
  EXPECT_FALSE(can::e2e_crc_ok(other_msg));
}

TEST(CanDbc, FileMatchesTheTable) {
  const std::string text = read_text(std::string(MWD_SOURCE_DIR) + "/firmware/can/mwd_probe.dbc");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text, surface::write_dbc())
      << "regenerate with: mwd-decode --write-dbc firmware/can/mwd_probe.dbc";
  surface::DbcFile dbc;
  ASSERT_EQ(surface::parse_dbc(text, dbc), "");
  EXPECT_EQ(dbc.nodes, (std::vector<std::string>{"MWD_PROBE", "SURFACE"}));
  ASSERT_EQ(dbc.messages.size(), can::kNumMsgs);
  for (std::size_t k = 0; k < can::kNumMsgs; ++k) {
    const can::MessageDef& m = can::kMessages[k];
    const surface::DbcMessage& d = dbc.messages[k];
    EXPECT_EQ(d.name, m.name);
    EXPECT_EQ(d.id, can::make_id(m.msg, 0) | 0x80000000u) << m.name;
    EXPECT_EQ(d.dlc, m.dlc);
    EXPECT_EQ(d.transmitter, can::kEcuNames[static_cast<std::size_t>(m.tx)]);
    EXPECT_FALSE(d.comment.empty());
    if (m.period_ms) {
      EXPECT_EQ(d.cycle_time_ms, m.period_ms) << m.name;
    }
    ASSERT_EQ(d.signals.size(), m.nsig) << m.name;
    for (std::uint8_t i = 0; i < m.nsig; ++i) {
      const can::SignalDef& s = m.sig[i];
      const surface::DbcSignal& ds = d.signals[i];
      SCOPED_TRACE(std::string(m.name) + "." + s.name);
      EXPECT_EQ(ds.name, s.name);
      EXPECT_EQ(ds.start, s.start);
      EXPECT_EQ(ds.len, s.len);
      EXPECT_TRUE(ds.little_endian);
      EXPECT_EQ(ds.is_signed, s.is_signed);
      EXPECT_DOUBLE_EQ(ds.factor, s.factor);
      EXPECT_DOUBLE_EQ(ds.offset, s.offset);
      EXPECT_DOUBLE_EQ(ds.min, s.min);
      EXPECT_DOUBLE_EQ(ds.max, s.max);
      EXPECT_EQ(ds.unit, s.unit);
      const std::string mux = s.mux == can::kMuxer ? "M" : s.mux >= 0 ? "m" + std::to_string(s.mux) : "";
      EXPECT_EQ(ds.mux, mux);
      EXPECT_EQ(ds.values.size(), s.nvalues);
      for (const auto& [val, txt] : ds.values) {
        bool found = false;
        for (std::uint8_t j = 0; j < s.nvalues; ++j)
          found |= s.values[j].value == val && txt == s.values[j].text;
        EXPECT_TRUE(found) << val << " " << txt;
      }
      EXPECT_FALSE(ds.comment.empty());
      ASSERT_EQ(ds.receivers.size(), 1u);
      EXPECT_EQ(ds.receivers[0], m.tx == can::Ecu::kProbe ? "SURFACE" : "MWD_PROBE");
    }
  }
}

TEST(CanDbc, ParserRejectsBrokenFiles) {
  surface::DbcFile dbc;
  EXPECT_NE(surface::parse_dbc("BO_ x MSG: 8 A\n", dbc), "");
  EXPECT_NE(
      surface::parse_dbc("BO_ 1 MSG: 8 A\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" B\nVAL_ 2 S 0 \"a\" ;\n", dbc),
      "");
  EXPECT_NE(surface::parse_dbc("BO_ 1 MSG: 8 A\n SG_ S : 0|8@3+ (1,0) [0|1] \"\" B\n", dbc), "");
  EXPECT_EQ(surface::parse_dbc("BO_ 1 MSG: 8 A\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" B\n", dbc), "");
}

// Found by fuzz_dbc: a form feed (or vertical tab) inside a statement made the lexer return an empty
// token without moving, and skip_statement looped forever. Every isspace byte is space now.
TEST(CanDbc, ParserEndsOnFormFeedAndVerticalTab) {
  surface::DbcFile dbc;
  EXPECT_EQ(surface::parse_dbc(std::string("BA_ @\fO_ W"), dbc), "");
  EXPECT_EQ(surface::parse_dbc(std::string("BA_ \"x\"\v1;\fBU_:\fA\vB\n"), dbc), "");
  EXPECT_EQ(dbc.nodes.size(), 2u);
  EXPECT_NE(surface::parse_dbc(std::string("BO_\f1\vM: 8 A\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" B\n\f\x01"), dbc), "");
}

TEST(CanTxQueue, PriorityOrderAndDropOldestLowestPriority) {
  can::TxQueue<4> q;
  can::Frame f;
  auto fr = [](std::uint32_t tag) {
    can::Frame x;
    x.id = tag;
    return x;
  };
  EXPECT_TRUE(q.push(fr(1), 8));  // health
  EXPECT_TRUE(q.push(fr(2), 3));  // fast tf
  EXPECT_TRUE(q.push(fr(3), 8));
  EXPECT_TRUE(q.push(fr(4), 4));
  EXPECT_EQ(q.size(), 4u);
  EXPECT_FALSE(q.push(fr(5), 3));  // full: drops frame 1, the oldest of priority 8
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_FALSE(q.push(fr(6), 9));  // less urgent than everything queued: itself dropped
  EXPECT_EQ(q.dropped(), 2u);
  std::vector<std::uint32_t> order;
  while (q.pop(f)) order.push_back(f.id);
  EXPECT_EQ(order, (std::vector<std::uint32_t>{2, 5, 4, 3}));
  EXPECT_FALSE(q.pop(f));
  EXPECT_EQ(q.pushed(), 6u);
}

TEST(CanTxQueue, FloodNeverBlocksAndKeepsTheUrgentFrames) {
  can::TxQueue<8> q;
  for (std::uint32_t i = 0; i < 10000; ++i) {
    can::Frame f;
    f.id = i;
    (void)q.push(f, static_cast<std::uint8_t>(i % 2 ? 3 : 9));
  }
  EXPECT_EQ(q.size(), 8u);
  EXPECT_EQ(q.dropped(), 10000u - 8u);
  can::Frame f;
  while (q.pop(f)) EXPECT_EQ(f.id % 2, 1u);  // only the urgent ones survived, the newest of them
}

TEST(CanSchedule, BusLoadAtDefaultsWithinBudget) {
  const double load = can::bus_load(can::Rates{});
  EXPECT_LE(load, 0.30);
  // 100 fast + 30 stream + 2 health + 20 command/ack frames per second, and the sporadic budget:
  // one survey record (6 frames) a second, dynamics (2 frames) every 0.1 s; 160 bits each.
  EXPECT_NEAR(load, 178.0 * 160.0 / 250000.0, 1e-12);
  can::Rates with_raw;
  with_raw.raw_ms = 100;
  EXPECT_LE(can::bus_load(with_raw), 0.30);
  can::Rates too_fast;
  too_fast.fast_tf_ms = 2;
  too_fast.stream_ms = 20;
  too_fast.raw_ms = 20;
  EXPECT_GT(can::bus_load(too_fast), 0.30);
}

TEST(CanSchedule, TicksProduceTheDocumentedRatesAndBits) {
  can::TxQueue<64> q;
  can::Scheduler<64> s(2, can::Rates{});
  fw::FrameResult r;
  can::Health h;
  std::array<int, can::kNumMsgs> count{};
  std::uint64_t bits = 0;
  for (std::int64_t t = 0; t < 10'000'000'000LL; t += 1'000'000) {  // 10 s at 1 ms ticks
    s.tick(t, &r, h, nullptr, q);
    can::Frame f;
    while (q.pop(f)) {
      std::uint8_t node = 0;
      const can::MessageDef* m = can::lookup(f.id, f.extended, node);
      ASSERT_NE(m, nullptr);
      EXPECT_EQ(node, 2);
      ++count[static_cast<std::size_t>(m->msg)];
      bits += can::frame_bits_worst(f.dlc, f.extended);
    }
  }
  EXPECT_EQ(count[static_cast<std::size_t>(can::Msg::kFastToolface)], 1000);
  EXPECT_EQ(count[static_cast<std::size_t>(can::Msg::kStreamAngles)], 100);
  EXPECT_EQ(count[static_cast<std::size_t>(can::Msg::kStreamQc)], 100);
  EXPECT_EQ(count[static_cast<std::size_t>(can::Msg::kHealth)], 10);
  EXPECT_EQ(count[static_cast<std::size_t>(can::Msg::kRawG)], 0);
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_LE(static_cast<double>(bits) / 10.0 / 250000.0, can::bus_load(can::Rates{}));
  EXPECT_EQ(s.stream_count(), 100);
}

// A survey record and a dynamics period go out as their frames, in order, and unpack to the
// record within one LSB of each signal.
TEST(CanSchedule, SurveyRecordAndDynamicsPackWithinOneLsb) {
  can::TxQueue<16> q;
  can::Scheduler<16> s(3, can::Rates{});
  fw::SurveyRecord rec;
  rec.number = 42;
  rec.t_start_ns = 123'456'000'000;
  rec.t_end_ns = 125'448'000'000;
  rec.frames = 250;
  rec.inc_deg = 45.00123;
  rec.azi_deg = 119.9931;
  rec.tf_deg = 359.9992;
  rec.gtotal_g = 1.00013;
  rec.btotal_nT = 49998.94;
  rec.dip_deg = 60.0031;
  rec.temp_c = 85.03;
  rec.inc_sd_deg = 0.0057;
  rec.azi_sd_deg = 0.0694;
  rec.tf_sd_deg = 0.0072;
  rec.tf_type = mwd::algo::ToolfaceType::kMagnetic;
  rec.flags = mwd::algo::kFlagBTotal | mwd::algo::kFlagStability | mwd::algo::kFlagUncalibrated;
  s.send_survey(rec, q);
  std::vector<can::Frame> frames;
  can::Frame f;
  while (q.pop(f)) frames.push_back(f);
  ASSERT_EQ(frames.size(), 6u);
  const can::Msg order[] = {can::Msg::kSurveyRecAngles, can::Msg::kSurveyRecToolface, can::Msg::kSurveyRecField,
                            can::Msg::kSurveyRecSpread, can::Msg::kSurveyRecTime,     can::Msg::kSurveyRecQc};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(frames[i].id, can::make_id(order[i], 3)) << i;
    EXPECT_TRUE(can::e2e_crc_ok(frames[i])) << i;
  }
  double lsb = 0;
  auto val = [&](std::size_t i, const char* name, double& lsb_out) {
    const can::MessageDef& d = can::def(order[i]);
    const int k = can::signal_index(d, name);
    EXPECT_GE(k, 0) << name;
    lsb_out = d.sig[k].factor;
    return can::unpack(d, static_cast<std::size_t>(k), frames[i]);
  };
  // The value first, then its LSB (the arguments of one call are evaluated in any order).
#define MWD_NEAR_LSB(i, name, want)         \
  do {                                      \
    const double got_ = val((i), (name), lsb); \
    EXPECT_NEAR(got_, (want), lsb) << (name); \
  } while (0)
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(val(i, "SurveyNumber", lsb), 42.0) << i;
  MWD_NEAR_LSB(0, "Inclination", rec.inc_deg);
  MWD_NEAR_LSB(0, "Azimuth", rec.azi_deg);
  MWD_NEAR_LSB(1, "Toolface", rec.tf_deg);
  EXPECT_EQ(val(1, "TF_Type", lsb), 1.0);
  MWD_NEAR_LSB(1, "Temperature", rec.temp_c);
  MWD_NEAR_LSB(2, "GTotal", rec.gtotal_g);
  MWD_NEAR_LSB(2, "BTotal", rec.btotal_nT);
  MWD_NEAR_LSB(3, "Dip", rec.dip_deg);
  MWD_NEAR_LSB(3, "IncSd", rec.inc_sd_deg);
  MWD_NEAR_LSB(3, "TfSd", rec.tf_sd_deg);
  MWD_NEAR_LSB(4, "TEnd", 125.448);
  MWD_NEAR_LSB(4, "Span", 1.992);
  MWD_NEAR_LSB(5, "AziSd", rec.azi_sd_deg);
  EXPECT_EQ(val(5, "Frames", lsb), 250.0);
#undef MWD_NEAR_LSB
  std::uint32_t flags = 0;
  const can::MessageDef& qc = can::def(can::Msg::kSurveyRecQc);
  for (std::size_t k = 5; k < qc.nsig; ++k)
    if (can::unpack(qc, k, frames[5]) > 0.5) flags |= 1u << can::survey_qc_flag_bit(qc.sig[k].start);
  EXPECT_EQ(flags, rec.flags);

  fw::DynamicsRecord d;
  d.state = fw::MotionState::kRotating;
  d.flow = fw::Flow::kOn;
  d.rpm = -123.44;
  d.rpm_min = -200.06;
  d.rpm_max = 12.3;
  d.stick_slip = 0.876;
  d.lat_vib_g = 0.2013;
  d.ax_vib_g = 0.0512;
  d.shocks = 7;
  s.send_dynamics(d, q);
  frames.clear();
  while (q.pop(f)) frames.push_back(f);
  ASSERT_EQ(frames.size(), 2u);
  const can::MessageDef& d1 = can::def(can::Msg::kDynamics);
  const can::MessageDef& d2 = can::def(can::Msg::kDynamicsVib);
  EXPECT_EQ(frames[0].id, can::make_id(can::Msg::kDynamics, 3));
  EXPECT_EQ(frames[1].id, can::make_id(can::Msg::kDynamicsVib, 3));
  EXPECT_EQ(can::unpack(d1, 2, frames[0]), 2.0);
  EXPECT_EQ(can::unpack(d1, 3, frames[0]), 1.0);
  EXPECT_NEAR(can::unpack(d1, 4, frames[0]), d.rpm, 0.1);
  EXPECT_NEAR(can::unpack(d1, 5, frames[0]), d.rpm_min, 0.1);
  EXPECT_NEAR(can::unpack(d1, 6, frames[0]), d.rpm_max, 0.1);
  EXPECT_NEAR(can::unpack(d2, 2, frames[1]), d.stick_slip, 0.01);
  EXPECT_NEAR(can::unpack(d2, 3, frames[1]), d.lat_vib_g, 0.0005);
  EXPECT_NEAR(can::unpack(d2, 4, frames[1]), d.ax_vib_g, 0.0005);
  EXPECT_EQ(can::unpack(d2, 5, frames[1]), 7.0);
}

// ---- commands -------------------------------------------------------------------------------

namespace {

can::Frame raw_command(std::uint8_t node, std::uint8_t counter, std::uint8_t code, unsigned start = 24,
                       unsigned len = 0, std::uint64_t raw = 0) {
  can::Frame f;
  f.id = can::make_id(can::Msg::kCommand, node);
  f.dlc = 8;
  f.data[2] = code;
  if (len) can::set_bits(f, start, len, raw);
  can::e2e_protect(f, counter);
  return f;
}

can::AckResult ack_result(const can::CommandOutcome& o) {
  const can::MessageDef& m = can::def(can::Msg::kCommandAck);
  EXPECT_TRUE(can::e2e_crc_ok(o.ack));
  EXPECT_EQ(o.ack.id, can::make_id(can::Msg::kCommandAck, 4));
  return static_cast<can::AckResult>(static_cast<int>(can::unpack(m, 3, o.ack)));
}

}  // namespace

TEST(CanCommand, ValidConfigurationInIdleIsApplied) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  const double ref[] = {48000, -65.5};
  const auto o = p.process(can::make_command(4, 1, can::CommandCode::kSetReferenceField, ref, 2),
                           can::ProbeState::kIdle, cfg);
  ASSERT_TRUE(o.for_us);
  EXPECT_EQ(ack_result(o), can::AckResult::kAccepted);
  EXPECT_TRUE(o.applied);
  EXPECT_DOUBLE_EQ(o.config.ref.btotal_nT, 48000);
  EXPECT_NEAR(o.config.ref.dip_deg, -65.5, 1e-9);
  const double method[] = {1};
  const auto o2 = p.process(can::make_command(4, 2, can::CommandCode::kSetMethod, method, 1),
                            can::ProbeState::kIdle, cfg);
  EXPECT_EQ(ack_result(o2), can::AckResult::kAccepted);
  EXPECT_EQ(o2.config.method, fw::Method::kSeed);
  const double variant[] = {4};
  const auto o3 = p.process(can::make_command(4, 3, can::CommandCode::kSetPollSequence, variant, 1),
                            can::ProbeState::kIdle, cfg);
  EXPECT_EQ(o3.config.poll_variant, 4);
  // REQUEST_SURVEY n: kept numbers 2..3 here; 0 = the latest.
  const can::SurveyRange kept{3, 2};
  const double n3[] = {3}, n1[] = {1}, n0[] = {0};
  const auto o4 = p.process(can::make_command(4, 4, can::CommandCode::kRequestSurvey, n3, 1),
                            can::ProbeState::kSampling, cfg, kept);
  EXPECT_EQ(ack_result(o4), can::AckResult::kAccepted);
  EXPECT_TRUE(o4.survey_requested);
  EXPECT_EQ(o4.survey_number, 3);
  const auto o5 = p.process(can::make_command(4, 5, can::CommandCode::kRequestSurvey, n1, 1),
                            can::ProbeState::kSampling, cfg, kept);
  EXPECT_EQ(ack_result(o5), can::AckResult::kOutOfRange) << "survey 1 is no longer kept";
  EXPECT_FALSE(o5.survey_requested);
  const auto o6 = p.process(can::make_command(4, 6, can::CommandCode::kRequestSurvey, n0, 1),
                            can::ProbeState::kSampling, cfg, kept);
  EXPECT_EQ(ack_result(o6), can::AckResult::kAccepted);
  EXPECT_EQ(o6.survey_number, 0);
  const auto o7 = p.process(can::make_command(4, 7, can::CommandCode::kRequestSurvey, n0, 1),
                            can::ProbeState::kSampling, cfg);
  EXPECT_EQ(ack_result(o7), can::AckResult::kOutOfRange) << "no survey taken yet";
}

TEST(CanCommand, ConfigurationWhileSamplingIsRefused) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  const double method[] = {0};
  const auto o = p.process(can::make_command(4, 1, can::CommandCode::kSetMethod, method, 1),
                           can::ProbeState::kSampling, cfg);
  EXPECT_EQ(ack_result(o), can::AckResult::kUnsafeState);
  EXPECT_FALSE(o.applied);
  EXPECT_EQ(o.config.method, cfg.method);
  // Rates may change while sampling.
  const double rates[] = {20, 200, 2};
  const auto o2 = p.process(can::make_command(4, 2, can::CommandCode::kSetRates, rates, 3),
                            can::ProbeState::kSampling, cfg);
  EXPECT_EQ(ack_result(o2), can::AckResult::kAccepted);
  EXPECT_EQ(o2.config.rates.fast_tf_ms, 20);
  EXPECT_EQ(o2.config.rates.stream_ms, 200);
  EXPECT_EQ(o2.config.rates.health_s, 2);
}

TEST(CanCommand, RangeErrorsAreNegativeAcksWithTheParameter) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  struct Case {
    std::uint8_t code;
    unsigned start, len;
    std::uint64_t raw;
    std::uint8_t detail;
  };
  const Case cases[] = {
      {1, 24, 8, 0, 1},       // poll variant 0
      {1, 24, 8, 5, 1},       // poll variant 5
      {2, 24, 8, 4, 1},       // method 4
      {3, 24, 16, 100, 1},    // B-total 200 nT
      {4, 24, 16, 20000, 1},  // G-total 2.0
      {5, 24, 16, 1, 1},      // fast toolface 1 ms
      {7, 24, 16, 10, 1},     // raw diag 10 ms
      {8, 24, 8, 2, 1},       // mode 2
  };
  std::uint8_t counter = 0;
  for (const Case& c : cases) {
    const auto o =
        p.process(raw_command(4, counter++, c.code, c.start, c.len, c.raw), can::ProbeState::kIdle, cfg);
    EXPECT_EQ(ack_result(o), can::AckResult::kOutOfRange) << int(c.code);
    EXPECT_FALSE(o.applied);
    EXPECT_EQ(can::unpack(can::def(can::Msg::kCommandAck), 5, o.ack), c.detail);
    EXPECT_EQ(o.config.ref.btotal_nT, cfg.ref.btotal_nT);
    EXPECT_EQ(o.config.poll_variant, cfg.poll_variant);
  }
  // Dip out of range is parameter 2 (B-total fine).
  can::Frame f = raw_command(4, counter++, 3, 24, 16, 25000);
  can::set_bits(f, 40, 16, static_cast<std::uint64_t>(9500));  // 95 deg
  can::e2e_protect(f, can::e2e_counter(f));
  const auto o = p.process(f, can::ProbeState::kIdle, cfg);
  EXPECT_EQ(ack_result(o), can::AckResult::kOutOfRange);
  EXPECT_EQ(can::unpack(can::def(can::Msg::kCommandAck), 5, o.ack), 2);
}

TEST(CanCommand, BadCrcLengthUnknownRepeatAndBusLoad) {
  can::CommandProcessor p(4);
  can::ProbeConfig cfg;
  can::Frame bad = raw_command(4, 1, 6);
  bad.data[5] ^= 0x10;
  EXPECT_EQ(ack_result(p.process(bad, can::ProbeState::kIdle, cfg)), can::AckResult::kBadCrc);
  EXPECT_EQ(p.rx_crc_errors(), 1u);
  can::Frame shortf = raw_command(4, 1, 6);
  shortf.dlc = 5;
  EXPECT_EQ(ack_result(p.process(shortf, can::ProbeState::kIdle, cfg)), can::AckResult::kBadLength);
  EXPECT_EQ(ack_result(p.process(raw_command(4, 2, 0x42), can::ProbeState::kIdle, cfg)),
            can::AckResult::kUnknownCommand);
  EXPECT_EQ(ack_result(p.process(raw_command(4, 3, 8, 24, 8, 1), can::ProbeState::kIdle, cfg)),
            can::AckResult::kAccepted);
  EXPECT_EQ(ack_result(p.process(raw_command(4, 3, 8, 24, 8, 1), can::ProbeState::kIdle, cfg)),
            can::AckResult::kRepeated);
  const double rates[] = {2, 20, 1};
  can::ProbeConfig with_raw = cfg;
  with_raw.rates.raw_ms = 20;
  const auto o = p.process(can::make_command(4, 4, can::CommandCode::kSetRates, rates, 3),
                           can::ProbeState::kIdle, with_raw);
  EXPECT_EQ(ack_result(o), can::AckResult::kBusLoad);
  EXPECT_EQ(o.config.rates.fast_tf_ms, with_raw.rates.fast_tf_ms);
  // Another node's command, or not a command at all: not for us, no ack.
  EXPECT_FALSE(p.process(raw_command(5, 5, 6), can::ProbeState::kIdle, cfg).for_us);
  fw::FrameResult r;
  EXPECT_FALSE(p.process(can::pack_fast_toolface(4, 0, r), can::ProbeState::kIdle, cfg).for_us);
}

// ---- surface decoder --------------------------------------------------------------------------

TEST(SurfaceCandump, ParsesTheLogFormats) {
  surface::CandumpRecord r;
  const char* why = nullptr;
  ASSERT_EQ(surface::parse_candump_line("(1700000000.123456) can0 18D00030#0102030405060708", r, why),
            surface::LineKind::kFrame);
  EXPECT_EQ(r.t_us, 1700000000123456LL);
  EXPECT_STREQ(r.iface, "can0");
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x18D00030u);
  EXPECT_EQ(r.frame.dlc, 8);
  EXPECT_EQ(r.frame.data[7], 8);
  ASSERT_EQ(surface::parse_candump_line("(1.5) vcan1 123#DE.AD\r", r, why), surface::LineKind::kFrame);
  EXPECT_EQ(r.t_us, 1500000);
  EXPECT_FALSE(r.frame.extended);
  EXPECT_EQ(r.frame.dlc, 2);
  ASSERT_EQ(surface::parse_candump_line("(1.000000) can0 123#R", r, why), surface::LineKind::kFrame);
  EXPECT_TRUE(r.rtr);
  ASSERT_EQ(surface::parse_candump_line("(1.000000) can0 123##1" + std::string(24, 'A'), r, why),
            surface::LineKind::kFrame);
  EXPECT_TRUE(r.fd);
  EXPECT_EQ(r.fd_len, 12);
  EXPECT_EQ(surface::parse_candump_line("   ", r, why), surface::LineKind::kBlank);
  for (const char* bad : {"1.0 can0 123#00", "(1.0) can0 1234#00", "(1.0) can0 123#0", "(1.0) can0 123#GG",
                          "(1.0) can0 800#00", "(1.0) can0 123#000102030405060708", "(x) can0 123#", "(1.0)",
                          "(1.0) can0", "(1.0) can0 123", "(1.) can0 123#"}) {
    EXPECT_EQ(surface::parse_candump_line(bad, r, why), surface::LineKind::kMalformed) << bad;
    EXPECT_NE(why, nullptr) << bad;
  }
}

TEST(SurfaceDecoder, StatusesOfEveryKindOfBadFrame) {
  surface::Decoder d;
  fw::FrameResult fr;
  surface::CandumpRecord r;
  auto rec = [&](std::uint8_t counter, std::int64_t t_us) {
    r.frame = can::pack_fast_toolface(1, counter, fr);
    r.t_us = t_us;
    r.rtr = r.fd = false;
    return d.decode(r);
  };
  EXPECT_EQ(rec(0, 10).status, surface::Status::kOk);
  EXPECT_EQ(rec(1, 20).status, surface::Status::kOk);
  EXPECT_EQ(rec(1, 30).status, surface::Status::kRepeat);
  const auto gap = rec(4, 40);
  EXPECT_EQ(gap.status, surface::Status::kCounterGap);
  EXPECT_EQ(gap.lost, 2);
  EXPECT_EQ(rec(5, 35).status, surface::Status::kStale);
  EXPECT_EQ(rec(5, 50).status, surface::Status::kOk);
  r.frame = can::pack_fast_toolface(1, 6, fr);
  r.frame.data[4] ^= 1;
  EXPECT_EQ(d.decode(r).status, surface::Status::kCrc);
  r.frame = can::pack_fast_toolface(1, 6, fr);
  r.frame.dlc = 7;
  EXPECT_EQ(d.decode(r).status, surface::Status::kLength);
  r.frame.id = 0x123;
  r.frame.extended = false;
  EXPECT_EQ(d.decode(r).status, surface::Status::kUnknownId);
  // Another node's stream is independent.
  r.frame = can::pack_fast_toolface(2, 9, fr);
  EXPECT_EQ(d.decode(r).status, surface::Status::kOk);
  EXPECT_EQ(d.stats().lost, 2u);
  EXPECT_EQ(d.stats().frames, 10u);
}
