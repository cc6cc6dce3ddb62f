// The surface decoder's records (surface/survey.hpp): survey records assembled from the six
// MWD_SurveyRec* messages and dynamics records from MWD_Dynamics + MWD_DynamicsVib, built here with
// the protocol's packer; their values within one LSB, incomplete records dropped and counted, and
// their output formats (jsonl, long csv, the --surveys-out / --dynamics-out rows, WITS 07, table).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/can/messages.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/survey.hpp"

namespace can = mwd::fw::can;
namespace algo = mwd::algo;
using namespace mwd::surface;

namespace {

using Values = std::vector<std::pair<const char*, double>>;

/// Packs message m with the named signals (others 0).
can::Frame pack_named(can::Msg m, std::uint8_t node, std::uint8_t counter, const Values& v) {
  const can::MessageDef& d = can::def(m);
  std::vector<double> phys(d.nsig, 0.0);
  for (const auto& [name, x] : v) {
    const int i = can::signal_index(d, name);
    EXPECT_GE(i, 0) << d.name << "." << name;
    if (i >= 0) phys[static_cast<std::size_t>(i)] = x;
  }
  return can::pack(m, node, counter, phys.data(), phys.size());
}

struct SurveyIn {
  std::uint16_t number = 3;
  double inc = 12.3456, azi = 234.5678, tf = 101.2345;
  bool mtf = false;
  double temp = 85.37, g = 1.00012, b = 48123.46, dip = 62.347;
  double inc_sd = 0.0123, tf_sd = 0.4567, azi_sd = 1.2345;
  double tend = 1234.567, span = 5.04;
  unsigned frames = 625;
  std::uint32_t flags = algo::kFlagGTotal | algo::kFlagDip | algo::kFlagStability | algo::kFlagUncalibrated;
};

/// The six frames of a survey record, in the probe's order (Angles … Qc).
std::vector<can::Frame> survey_frames(std::uint8_t node, std::uint8_t counter, const SurveyIn& s) {
  std::vector<can::Frame> f;
  f.push_back(pack_named(can::Msg::kSurveyRecAngles, node, counter,
                         {{"SurveyNumber", s.number}, {"Inclination", s.inc}, {"Azimuth", s.azi}}));
  f.push_back(pack_named(
      can::Msg::kSurveyRecToolface, node, counter,
      {{"SurveyNumber", s.number}, {"Toolface", s.tf}, {"TF_Type", s.mtf ? 1 : 0}, {"Temperature", s.temp}}));
  f.push_back(pack_named(can::Msg::kSurveyRecField, node, counter,
                         {{"SurveyNumber", s.number}, {"GTotal", s.g}, {"BTotal", s.b}}));
  f.push_back(
      pack_named(can::Msg::kSurveyRecSpread, node, counter,
                 {{"SurveyNumber", s.number}, {"Dip", s.dip}, {"IncSd", s.inc_sd}, {"TfSd", s.tf_sd}}));
  f.push_back(pack_named(can::Msg::kSurveyRecTime, node, counter,
                         {{"SurveyNumber", s.number}, {"TEnd", s.tend}, {"Span", s.span}}));
  Values qc = {{"SurveyNumber", s.number}, {"AziSd", s.azi_sd}, {"Frames", s.frames}};
  const can::MessageDef& d = can::def(can::Msg::kSurveyRecQc);
  for (std::uint8_t i = 0; i < d.nsig; ++i)
    if (sqc_flag(d.sig[i]) & s.flags) qc.emplace_back(d.sig[i].name, 1.0);
  f.push_back(pack_named(can::Msg::kSurveyRecQc, node, counter, qc));
  return f;
}

struct DynIn {
  double state = 2, flow = 1, rpm = 123.4, rpm_min = 80.3, rpm_max = -0.7;
  double ss = 0.87, lat = 1.2345, ax = 0.4321, shocks = 17;
};

std::vector<can::Frame> dynamics_frames(std::uint8_t node, std::uint8_t counter, const DynIn& x) {
  return {pack_named(can::Msg::kDynamics, node, counter,
                     {{"MotionState", x.state},
                      {"Flow", x.flow},
                      {"Rpm", x.rpm},
                      {"RpmMin", x.rpm_min},
                      {"RpmMax", x.rpm_max}}),
          pack_named(can::Msg::kDynamicsVib, node, counter,
                     {{"StickSlip", x.ss}, {"LatVib", x.lat}, {"AxVib", x.ax}, {"Shocks", x.shocks}})};
}

double lsb(can::Msg m, const char* signal) {
  const can::MessageDef& d = can::def(m);
  return d.sig[can::signal_index(d, signal)].factor;
}

/// Decoder + both assemblers, as mwd-decode runs them.
struct Rig {
  Decoder dec;
  SurveyAssembler surveys;
  DynamicsAssembler dynamics;
  std::vector<SurveyRecord> sv;
  std::vector<DynamicsRecord> dy;
  std::int64_t t_us = 1700000010000000LL;
  void feed(const can::Frame& f, std::int64_t dt_us = 700) {
    CandumpRecord r;
    r.frame = f;
    r.t_us = t_us += dt_us;
    static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "can0"));  // fits
    const Decoded d = dec.decode(r);
    SurveyRecord s;
    if (surveys.feed(r, d, s)) sv.push_back(s);
    DynamicsRecord x;
    if (dynamics.feed(r, d, x)) dy.push_back(x);
  }
  void feed(const std::vector<can::Frame>& fs) {
    for (const auto& f : fs) feed(f);
  }
};

}  // namespace

TEST(SurveyDecode, EverySqcBitIsItsAlgoFlag) {
  const can::MessageDef& d = can::def(can::Msg::kSurveyRecQc);
  const std::vector<std::pair<const char*, std::uint32_t>> want = {
      {"SQC_G_TOTAL", algo::kFlagGTotal},
      {"SQC_B_TOTAL", algo::kFlagBTotal},
      {"SQC_DIP", algo::kFlagDip},
      {"SQC_G_INVALID", algo::kFlagGInvalid},
      {"SQC_M_INVALID", algo::kFlagMInvalid},
      {"SQC_TF_UNDEFINED", algo::kFlagTfUndefined},
      {"SQC_AZI_UNDEFINED", algo::kFlagAziUndefined},
      {"SQC_STABILITY", 1u << 9},
      {"SQC_TEMP_RANGE", algo::kFlagTempRange},
      {"SQC_UNCALIBRATED", algo::kFlagUncalibrated}};
  for (const auto& [name, bit] : want) {
    const int i = can::signal_index(d, name);
    ASSERT_GE(i, 0) << name;
    EXPECT_EQ(sqc_flag(d.sig[i]), bit) << name;
  }
  EXPECT_EQ(sqc_flag(d.sig[can::signal_index(d, "Frames")]), 0u);
}

TEST(SurveyDecode, ACompleteRecordHasEveryValueWithinOneLsb) {
  Rig g;
  SurveyIn in;
  g.feed(survey_frames(0, 0, in));
  ASSERT_EQ(g.sv.size(), 1u);
  const SurveyRecord& s = g.sv[0];
  EXPECT_EQ(s.node, 0);
  EXPECT_EQ(s.survey, 3u);
  EXPECT_EQ(s.t_us, g.t_us);  // the closing frame's time
  using M = can::Msg;
  EXPECT_NEAR(s.inc_deg, in.inc, lsb(M::kSurveyRecAngles, "Inclination"));
  EXPECT_NEAR(s.azi_deg, in.azi, lsb(M::kSurveyRecAngles, "Azimuth"));
  EXPECT_NEAR(s.tf_deg, in.tf, lsb(M::kSurveyRecToolface, "Toolface"));
  EXPECT_FALSE(s.mtf);
  EXPECT_NEAR(s.temp_c, in.temp, lsb(M::kSurveyRecToolface, "Temperature"));
  EXPECT_NEAR(s.gtotal_g, in.g, lsb(M::kSurveyRecField, "GTotal"));
  EXPECT_NEAR(s.btotal_nT, in.b, lsb(M::kSurveyRecField, "BTotal"));
  EXPECT_NEAR(s.dip_deg, in.dip, lsb(M::kSurveyRecSpread, "Dip"));
  EXPECT_NEAR(s.inc_sd_deg, in.inc_sd, lsb(M::kSurveyRecSpread, "IncSd"));
  EXPECT_NEAR(s.tf_sd_deg, in.tf_sd, lsb(M::kSurveyRecSpread, "TfSd"));
  EXPECT_NEAR(s.azi_sd_deg, in.azi_sd, lsb(M::kSurveyRecQc, "AziSd"));
  EXPECT_EQ(s.frames, in.frames);
  EXPECT_NEAR(s.t_end_s, in.tend, lsb(M::kSurveyRecTime, "TEnd"));
  EXPECT_NEAR(s.t_start_s, in.tend - in.span,
              lsb(M::kSurveyRecTime, "TEnd") + lsb(M::kSurveyRecTime, "Span"));
  EXPECT_EQ(s.flags, in.flags);
  EXPECT_EQ(g.surveys.complete(), 1u);
  EXPECT_EQ(g.surveys.dropped(), 0u);
  // MTF, another node, the extremes of the ranges.
  SurveyIn m;
  m.number = 65535;
  m.mtf = true;
  m.inc = 180;
  m.azi = 359.998;
  m.dip = -90;
  m.flags = 0;
  m.tend = 2684354.55;
  m.span = 25.5;
  g.feed(survey_frames(15, 1, m));
  ASSERT_EQ(g.sv.size(), 2u);
  EXPECT_EQ(g.sv[1].node, 15);
  EXPECT_EQ(g.sv[1].survey, 65535u);
  EXPECT_TRUE(g.sv[1].mtf);
  EXPECT_DOUBLE_EQ(g.sv[1].inc_deg, 180);
  EXPECT_NEAR(g.sv[1].azi_deg, 359.998, 1e-9);
  EXPECT_DOUBLE_EQ(g.sv[1].dip_deg, -90);
  EXPECT_EQ(g.sv[1].flags, 0u);
  EXPECT_NEAR(g.sv[1].t_start_s, 2684329.05, 1e-6);
}

TEST(SurveyDecode, IncompleteRecordsAreDroppedAndCounted) {
  SurveyIn a, b;
  b.number = 4;
  {  // a frame missing: the Qc closes an incomplete record
    Rig g;
    auto f = survey_frames(0, 0, a);
    f.erase(f.begin() + 2);
    g.feed(f);
    EXPECT_TRUE(g.sv.empty());
    EXPECT_EQ(g.surveys.dropped(), 1u);
    g.feed(survey_frames(0, 1, b));  // the next one is fine (its Field frame is a counter gap)
    ASSERT_EQ(g.sv.size(), 1u);
    EXPECT_EQ(g.sv[0].survey, 4u);
    EXPECT_EQ(g.surveys.complete(), 1u);
    EXPECT_EQ(g.surveys.dropped(), 1u);
  }
  {  // a bad CRC
    Rig g;
    auto f = survey_frames(0, 0, a);
    f[3].data[5] ^= 0x10;
    g.feed(f);
    EXPECT_TRUE(g.sv.empty());
    EXPECT_EQ(g.surveys.dropped(), 1u);
    EXPECT_EQ(g.dec.stats().by_status[static_cast<std::size_t>(Status::kCrc)], 1u);
  }
  {  // the Qc lost: the next record's first frame (another number) drops the open one
    Rig g;
    auto f = survey_frames(0, 0, a);
    f.pop_back();
    g.feed(f);
    g.feed(survey_frames(0, 1, b));
    ASSERT_EQ(g.sv.size(), 1u);
    EXPECT_EQ(g.sv[0].survey, 4u);
    EXPECT_EQ(g.surveys.dropped(), 1u);
  }
  {  // another number interleaved: both records broken, every fragment counted
    Rig g;
    const auto fa = survey_frames(0, 0, a), fb = survey_frames(0, 1, b);
    for (std::size_t i = 0; i < 6; ++i) {
      g.feed(fa[i]);
      g.feed(fb[i]);
    }
    EXPECT_TRUE(g.sv.empty());
    EXPECT_EQ(g.surveys.dropped(), 12u);
  }
  {  // the same record sent again (REQUEST_SURVEY) after an incomplete first copy
    Rig g;
    auto f = survey_frames(0, 0, a);
    g.feed({f[0], f[1], f[2]});
    g.feed(survey_frames(0, 1, a));
    ASSERT_EQ(g.sv.size(), 1u);
    EXPECT_EQ(g.sv[0].survey, 3u);
    EXPECT_EQ(g.surveys.dropped(), 1u);
  }
  {  // a duplicate frame (repeat) is ignored; the record stays complete
    Rig g;
    auto f = survey_frames(0, 0, a);
    f.insert(f.begin() + 1, f[0]);
    g.feed(f);
    EXPECT_EQ(g.sv.size(), 1u);
    EXPECT_EQ(g.surveys.dropped(), 0u);
  }
  {  // still open at the end of the input
    Rig g;
    auto f = survey_frames(0, 0, a);
    f.pop_back();
    g.feed(f);
    EXPECT_EQ(g.surveys.dropped(), 0u);
    g.surveys.finish();
    EXPECT_EQ(g.surveys.dropped(), 1u);
  }
  {  // two nodes' records interleaved are two records
    Rig g;
    const auto fa = survey_frames(1, 0, a), fb = survey_frames(2, 0, b);
    for (std::size_t i = 0; i < 6; ++i) {
      g.feed(fa[i]);
      g.feed(fb[i]);
    }
    ASSERT_EQ(g.sv.size(), 2u);
    EXPECT_EQ(g.sv[0].node, 1);
    EXPECT_EQ(g.sv[1].node, 2);
    EXPECT_EQ(g.surveys.dropped(), 0u);
  }
}

TEST(DynamicsDecode, APairIsOneRecordWithinOneLsb) {
  Rig g;
  DynIn in;
  g.feed(dynamics_frames(0, 0, in));
  ASSERT_EQ(g.dy.size(), 1u);
  const DynamicsRecord& x = g.dy[0];
  using M = can::Msg;
  EXPECT_EQ(x.t_us, g.t_us);
  EXPECT_EQ(x.state, 2);
  EXPECT_EQ(x.flow, 1);
  EXPECT_NEAR(x.rpm, in.rpm, lsb(M::kDynamics, "Rpm"));
  EXPECT_NEAR(x.rpm_min, in.rpm_min, lsb(M::kDynamics, "RpmMin"));
  EXPECT_NEAR(x.rpm_max, in.rpm_max, lsb(M::kDynamics, "RpmMax"));
  EXPECT_NEAR(x.stick_slip, in.ss, lsb(M::kDynamicsVib, "StickSlip"));
  EXPECT_NEAR(x.lat_vib_g, in.lat, lsb(M::kDynamicsVib, "LatVib"));
  EXPECT_NEAR(x.ax_vib_g, in.ax, lsb(M::kDynamicsVib, "AxVib"));
  EXPECT_EQ(x.shocks, 17u);
  EXPECT_EQ(g.dynamics.complete(), 1u);
  EXPECT_EQ(g.dynamics.dropped(), 0u);
}

TEST(DynamicsDecode, UnpairedHalvesAreDroppedAndCounted) {
  DynIn in;
  {  // Vib lost: the next Dynamics drops the waiting one
    Rig g;
    const auto a = dynamics_frames(0, 0, in), b = dynamics_frames(0, 1, in);
    g.feed(a[0]);
    g.feed(b);
    EXPECT_EQ(g.dy.size(), 1u);
    EXPECT_EQ(g.dynamics.dropped(), 1u);
  }
  {  // Dynamics lost: a Vib alone
    Rig g;
    g.feed(dynamics_frames(0, 0, in)[1]);
    EXPECT_TRUE(g.dy.empty());
    EXPECT_EQ(g.dynamics.dropped(), 1u);
  }
  {  // a Vib too long after its Dynamics: the two are of different periods
    Rig g;
    const auto a = dynamics_frames(0, 0, in);
    g.feed(a[0]);
    g.feed(a[1], kDynamicsPairMaxUs + 1);
    EXPECT_TRUE(g.dy.empty());
    EXPECT_EQ(g.dynamics.dropped(), 2u);
  }
  {  // a bad CRC on the Vib; then the end of the input with a Dynamics waiting
    Rig g;
    auto a = dynamics_frames(0, 0, in);
    a[1].data[3] ^= 1;
    g.feed(a);
    g.feed(dynamics_frames(0, 1, in)[0]);
    EXPECT_EQ(g.dynamics.dropped(), 1u);
    g.dynamics.finish();
    EXPECT_EQ(g.dynamics.dropped(), 2u);
    EXPECT_TRUE(g.dy.empty());
  }
}

TEST(SurveyDecode, OutputFormats) {
  Rig g;
  SurveyIn in;
  g.feed(survey_frames(0, 0, in));
  g.feed(dynamics_frames(0, 0, DynIn{}));
  ASSERT_EQ(g.sv.size(), 1u);
  ASSERT_EQ(g.dy.size(), 1u);
  CandumpRecord r;
  r.t_us = 1700000012345678LL;
  static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "can0"));  // fits
  SurveyRecord s = g.sv[0];
  DynamicsRecord x = g.dy[0];
  x.t_us = r.t_us;

  std::string o;
  append_survey_jsonl(o, r, s);
  EXPECT_EQ(
      o,
      "{\"t_s\":1700000012.345678,\"iface\":\"can0\",\"record\":\"survey\",\"node\":0,\"survey\":3,"
      "\"t_start_s\":1229.57,\"t_end_s\":1234.57,\"frames\":625,\"inc_deg\":12.346,\"azi_deg\":234.568,"
      "\"tf_deg\":101.234,\"tf_type\":\"GTF\",\"gtotal_g\":1.0001,\"btotal_nT\":48123.5,\"dip_deg\":62.35,"
      "\"temp_c\":85.4,\"inc_sd_deg\":0.012,\"azi_sd_deg\":1.235,\"tf_sd_deg\":0.455,\"flags\":8389125,"
      "\"flag_names\":\"G_TOTAL|DIP|STABILITY|UNCALIBRATED\"}\n");
  o.clear();
  append_dynamics_jsonl(o, r, x);
  EXPECT_EQ(o,
            "{\"t_s\":1700000012.345678,\"iface\":\"can0\",\"record\":\"dynamics\",\"node\":0,"
            "\"state\":\"ROTATING\",\"flow\":\"ON\",\"rpm\":123.4,\"rpm_min\":80.3,\"rpm_max\":-0.7,"
            "\"stick_slip\":0.87,\"lat_vib_g\":1.2345,\"ax_vib_g\":0.432,\"shocks\":17}\n");
  o.clear();
  append_survey_row(o, s);
  EXPECT_EQ(
      o,
      "3,1229.57,1234.57,625,12.346,234.568,101.234,1.0001,48123.5,62.35,85.4,0.012,1.235,0.455,8389125,"
      "G_TOTAL|DIP|STABILITY|UNCALIBRATED\n");
  o.clear();
  append_dynamics_row(o, x);
  EXPECT_EQ(o, "12.345678,ROTATING,123.4,80.3,-0.7,0.87,1.2345,0.432,17\n");
  EXPECT_EQ(
      std::string(kSurveysCsvHeader),
      "survey,t_start_s,t_end_s,frames,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,temp_c,inc_sd_deg,"
      "azi_sd_deg,tf_sd_deg,flags,flag_names\n");
  EXPECT_EQ(std::string(kDynamicsCsvHeader),
            "t_s,state,rpm,rpm_min,rpm_max,stick_slip,lat_vib_g,ax_vib_g,shocks\n");
  // A raw value without a name (MotionState 3) prints as its number; a time before the epoch is negative.
  x.state = 3;
  x.t_us = kSimEpochUs - 1500000;
  o.clear();
  append_dynamics_row(o, x);
  EXPECT_EQ(o.substr(0, 12), "-1.500000,3,");

  o.clear();
  append_survey_csv(o, r, s);
  EXPECT_EQ(o.substr(0, o.find('\n') + 1), "1700000012.345678,can0,,0,SURVEY_RECORD,ok,survey,3\n");
  EXPECT_NE(o.find("\n1700000012.345678,can0,,0,SURVEY_RECORD,ok,tf_type,GTF\n"), std::string::npos) << o;
  EXPECT_NE(o.find(",ok,flag_names,G_TOTAL|DIP|STABILITY|UNCALIBRATED\n"), std::string::npos) << o;
  EXPECT_EQ(std::count(o.begin(), o.end(), '\n'), 17);
  o.clear();
  x.state = 0;
  append_dynamics_csv(o, r, x);
  EXPECT_EQ(o.substr(0, o.find('\n') + 1), "1700000012.345678,can0,,0,DYNAMICS_RECORD,ok,state,STATIC\n");
  EXPECT_EQ(std::count(o.begin(), o.end(), '\n'), 9);

  // WITS 07 from the record: number, date and time of the closing frame, angles, GTF item 0717.
  o.clear();
  s.t_us = 1700000012345678LL;  // 2023-11-14 22:13:32 UTC
  append_wits07(o, s);
  EXPECT_EQ(o,
            "&&\r\n07043\r\n0705231114\r\n0706221332\r\n071312.346\r\n0714234.568\r\n0717101.234\r\n!!\r\n");
  s.mtf = true;
  o.clear();
  append_wits07(o, s);
  EXPECT_NE(o.find("\r\n0716101.234\r\n"), std::string::npos);

  // The table: the records apart from the stream.
  LiveTable t;
  t.feed(s);
  t.feed(x);
  o.clear();
  t.render(o, g.dec.stats(), RecordStats{1, 2, 1, 0});
  EXPECT_NE(o.find("survey records: 1 complete, 2 dropped (incomplete)"), std::string::npos) << o;
  EXPECT_NE(o.find("       3    12.346   234.568   101.234 MTF   G_TOTAL|DIP|STABILITY|UNCALIBRATED"),
            std::string::npos)
      << o;
  EXPECT_NE(o.find("dynamics records: 1 complete, 0 dropped"), std::string::npos) << o;
  EXPECT_NE(o.find("node  0  STATIC   flow ON"), std::string::npos) << o;
}

TEST(SurveyDecode, ATimeJumpCostsOnlyItsFrameNotTheRecord) {
  // Frames through the bus clock, as mwd-decode runs them; one frame of a record 1e8 s ahead.
  struct ClockRig : Rig {
    TimeJudge clock;
    void feed_at(const can::Frame& f, std::int64_t t) {
      CandumpRecord r;
      r.frame = f;
      r.t_us = t;
      clock.feed(r, [this](const CandumpRecord& x, bool jump) { take(x, jump); });
    }
    void take(const CandumpRecord& r, bool jump) {
      const Decoded d = dec.decode(r, jump);
      SurveyRecord s;
      if (surveys.feed(r, d, s)) sv.push_back(s);
    }
    void end() {
      clock.finish([this](const CandumpRecord& x, bool jump) { take(x, jump); });
    }
  };
  constexpr std::int64_t kAhead = 100000000LL * 1000000LL;
  for (const std::size_t moved : {std::size_t{0}, std::size_t{5}}) {  // Angles, then the closing Qc
    ClockRig g;
    std::int64_t t = 1700000010000000LL;
    for (std::uint16_t k = 0; k < 24; ++k) {
      SurveyIn in;
      in.number = static_cast<std::uint16_t>(k + 1);
      const auto f = survey_frames(0, static_cast<std::uint8_t>(k & 15u), in);
      for (std::size_t i = 0; i < f.size(); ++i) {
        t += 700;
        g.feed_at(f[i], k == 3 && i == moved ? t + kAhead : t);
      }
      t += 2000000;  // 2 s between records
    }
    g.end();
    const auto& st = g.dec.stats();
    EXPECT_EQ(st.by_status[static_cast<std::size_t>(Status::kTimeJump)], 1u) << moved;
    EXPECT_EQ(st.by_status[static_cast<std::size_t>(Status::kStale)], 0u) << moved;
    EXPECT_EQ(st.by_status[static_cast<std::size_t>(Status::kOk)], 24u * 6u - 1u) << moved;
    // An Angles frame with a wrong time still brings its angles (the record's time is the Qc's);
    // a Qc with a wrong time would give the record that time: that record is dropped.
    EXPECT_EQ(g.sv.size(), moved == 0 ? 24u : 23u) << moved;
    EXPECT_EQ(g.surveys.dropped(), moved == 0 ? 0u : 1u) << moved;
    for (const SurveyRecord& s : g.sv) EXPECT_LT(s.t_us, 1700000100000000LL) << s.survey;
  }
}
