// mwd-decode and `mwd-sim run --can-log` as a user meets them: the simulated probe's bus decoded
// by mwd-decode and by a third-party tool (canmatrix) on the DBC; damaged logs; the output formats;
// the survey and dynamics records (jsonl, csv, table, WITS, --surveys-out / --dynamics-out); the
// WITS TCP server; memory staying flat.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "../common/test_util.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/fw/can/command.hpp"
#include "mwd/surface/candump.hpp"

using namespace mwd::test;
namespace can = mwd::fw::can;

namespace {

const std::string kSim = MWD_SIM_EXE;
const std::string kDecode = MWD_DECODE_EXE;
const std::string kSrc = MWD_SOURCE_DIR;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) v.push_back(l);
  return v;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

std::vector<nlohmann::json> parse_jsonl(const std::string& text) {
  std::vector<nlohmann::json> v;
  for (const auto& l : lines_of(text)) v.push_back(nlohmann::json::parse(l));
  return v;
}

std::string candump_line(const can::Frame& f, std::int64_t t_us) {
  mwd::surface::CandumpRecord r;
  r.frame = f;
  r.t_us = t_us;
  static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "can0"));  // fits
  char buf[128];
  mwd::surface::format_candump_line(r, buf, sizeof buf);
  return buf;
}

/// Packs message m with the named signals (others 0).
can::Frame pack_named(can::Msg m, std::uint8_t node, std::uint8_t counter,
                      const std::vector<std::pair<const char*, double>>& v) {
  const can::MessageDef& d = can::def(m);
  std::vector<double> phys(d.nsig, 0.0);
  for (const auto& [name, x] : v) {
    const int i = can::signal_index(d, name);
    EXPECT_GE(i, 0) << d.name << "." << name;
    if (i >= 0) phys[static_cast<std::size_t>(i)] = x;
  }
  return can::pack(m, node, counter, phys.data(), phys.size());
}

/// What a survey record carries (the fields of the surveys CSV + TF type).
struct Survey {
  unsigned number;
  double inc, azi, tf;
  bool mtf;
  double temp, g, b, dip, inc_sd, tf_sd, azi_sd, tend, span;
  unsigned frames;
  std::vector<const char*> sqc;  ///< SQC_* flags raised
};

/// Candump lines of the six frames of a survey record (Angles … Qc), 1 ms apart from t_us.
std::string survey_lines(std::uint8_t node, std::uint8_t counter, const Survey& s, std::int64_t& t_us,
                         int skip = -1) {
  std::vector<can::Frame> f;
  const double n = s.number;
  f.push_back(pack_named(can::Msg::kSurveyRecAngles, node, counter,
                         {{"SurveyNumber", n}, {"Inclination", s.inc}, {"Azimuth", s.azi}}));
  f.push_back(
      pack_named(can::Msg::kSurveyRecToolface, node, counter,
                 {{"SurveyNumber", n}, {"Toolface", s.tf}, {"TF_Type", s.mtf}, {"Temperature", s.temp}}));
  f.push_back(pack_named(can::Msg::kSurveyRecField, node, counter,
                         {{"SurveyNumber", n}, {"GTotal", s.g}, {"BTotal", s.b}}));
  f.push_back(pack_named(can::Msg::kSurveyRecSpread, node, counter,
                         {{"SurveyNumber", n}, {"Dip", s.dip}, {"IncSd", s.inc_sd}, {"TfSd", s.tf_sd}}));
  f.push_back(pack_named(can::Msg::kSurveyRecTime, node, counter,
                         {{"SurveyNumber", n}, {"TEnd", s.tend}, {"Span", s.span}}));
  std::vector<std::pair<const char*, double>> qc = {
      {"SurveyNumber", n}, {"AziSd", s.azi_sd}, {"Frames", s.frames}};
  for (const char* q : s.sqc) qc.emplace_back(q, 1.0);
  f.push_back(pack_named(can::Msg::kSurveyRecQc, node, counter, qc));
  std::string text;
  for (int i = 0; i < 6; ++i) {
    t_us += 1000;
    if (i != skip) text += candump_line(f[static_cast<std::size_t>(i)], t_us) + "\n";
  }
  return text;
}

struct Dyn {
  double state, flow, rpm, rpm_min, rpm_max, ss, lat, ax, shocks;
};

/// Candump lines of a dynamics pair (MWD_Dynamics, MWD_DynamicsVib 1 ms later).
std::string dynamics_lines(std::uint8_t node, std::uint8_t counter, const Dyn& x, std::int64_t& t_us,
                           bool with_vib = true) {
  std::string text = candump_line(pack_named(can::Msg::kDynamics, node, counter,
                                             {{"MotionState", x.state},
                                              {"Flow", x.flow},
                                              {"Rpm", x.rpm},
                                              {"RpmMin", x.rpm_min},
                                              {"RpmMax", x.rpm_max}}),
                                  t_us += 1000) +
                     "\n";
  if (with_vib)
    text += candump_line(
                pack_named(can::Msg::kDynamicsVib, node, counter,
                           {{"StickSlip", x.ss}, {"LatVib", x.lat}, {"AxVib", x.ax}, {"Shocks", x.shocks}}),
                t_us += 1000) +
            "\n";
  return text;
}

/// The lines of a candump log without the survey-record and dynamics messages (ids 0x10..0x1F):
/// the continuous stream only.
std::string stream_only(const std::string& log_text) {
  std::string out;
  for (const auto& l : lines_of(log_text)) {
    const std::size_t p = l.find(" 18D00");
    if (p != std::string::npos && l.size() > p + 7 && l[p + 6] == '1') continue;
    out += l + "\n";
  }
  return out;
}

/// A simulated probe's bus, `frames` sampling frames long.
std::string sim_log(const std::string& name, int frames, const std::string& extra = "") {
  std::string path = temp_dir() + "/" + name;
  const RunResult r = run(kSim + " run --frames " + std::to_string(frames) + " --format none --can-log " +
                          path + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return path;
}

}  // namespace

TEST(CanLog, SimulatedProbeWritesACandumpLogOfItsSchedule) {
  const std::string log = sim_log("sched.log", 1250);  // 10 s at 8 ms frames
  const auto lines = lines_of(read_file(log));
  std::map<std::string, int> by_id;
  for (const auto& l : lines) {
    ASSERT_EQ(l[0], '(') << l;
    by_id[l.substr(l.find(' ', l.find(' ') + 1) + 1, 8)]++;
  }
  EXPECT_NEAR(by_id["18D00030"], 1000, 30);  // fast toolface, 100 Hz
  EXPECT_NEAR(by_id["18D00040"], 100, 2);    // survey, 10 Hz
  EXPECT_NEAR(by_id["18D00060"], 100, 2);
  EXPECT_NEAR(by_id["18D00080"], 10, 1);  // health, 1 Hz
  const RunResult node3 =
      run(kSim + " run --frames 100 --format none --can-node 3 --can-iface vcan7 --can-log -");
  ASSERT_EQ(node3.exit_code, 0) << node3.err;
  EXPECT_NE(node3.out.find(" vcan7 18D00033#"), std::string::npos);
}

TEST(CanDecode, CanmatrixDecodesTheSimulatedLogLikeMwdDecode) {
  const std::string log = sim_log("cm.log", 3000, "--profile stick_slip --rps 1 --freq-hz 0.5 --inc-deg 3");
  // Commands from the surface too (multiplexed message), after the probe's traffic.
  std::string text = read_file(log);
  std::int64_t t = 1700000100000000LL;
  std::uint8_t ctr = 0;
  const double ref[] = {48000, -65.5}, g[] = {0.9981}, rates[] = {20, 500, 5}, v[] = {3}, m[] = {2},
               raw[] = {100}, mode[] = {0}, survey_no[] = {2};
  for (const auto& [code, params, n] : std::vector<std::tuple<can::CommandCode, const double*, std::size_t>>{
           {can::CommandCode::kSetReferenceField, ref, 2},
           {can::CommandCode::kSetReferenceGravity, g, 1},
           {can::CommandCode::kSetRates, rates, 3},
           {can::CommandCode::kSetPollSequence, v, 1},
           {can::CommandCode::kSetMethod, m, 1},
           {can::CommandCode::kSetRawDiag, raw, 1},
           {can::CommandCode::kSetMode, mode, 1},
           {can::CommandCode::kRequestSurvey, survey_no, 1}})
    text += candump_line(can::make_command(0, ctr++, code, params, n), t += 1000) + "\n";
  // Survey records and dynamics of another node (hand-built: every signal of the new messages, at
  // values off the raw grid, so canmatrix and mwd-decode must round the same way).
  for (std::uint8_t k = 0; k < 3; ++k) {
    text += survey_lines(1, k,
                         {k + 1u,
                          3.1234 + k,
                          359.997,
                          17.4567,
                          k == 1,
                          -12.34,
                          0.99987,
                          104857.5,
                          -45.678,
                          1.023,
                          5.115,
                          0.0012,
                          2684354.55,
                          25.5,
                          16383u,
                          {"SQC_DIP", "SQC_STABILITY", "SQC_UNCALIBRATED"}},
                         t);
    text += dynamics_lines(
        1, k,
        {static_cast<double>(k), k == 2 ? 3.0 : 1.0, -2999.9, 3000, -0.05, 40.95, 8.1915, 0.00049, 4095}, t);
  }
  const std::string full = write_file("cm_full.log", text);
  const std::string jsonl = temp_dir() + "/cm.jsonl";
  const RunResult d = run(kDecode + " --candump " + full + " --format jsonl --stats");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  write_file("cm.jsonl", d.out);
  EXPECT_NE(d.err.find("ok " + std::to_string(lines_of(text).size()) + ","), std::string::npos) << d.err;
  const RunResult py = run("/usr/bin/python3 " + kSrc + "/tests/system/canmatrix_compare.py " + kSrc +
                           "/firmware/can/mwd_probe.dbc " + full + " " + jsonl);
  EXPECT_EQ(py.exit_code, 0) << py.out << py.err;
  EXPECT_NE(py.out.find(" 0 mismatches"), std::string::npos) << py.out;
  std::printf("%s", py.out.c_str());
  // MTF at 3 deg inclination: the decoded toolface type says so.
  const auto objs = parse_jsonl(read_file(jsonl));
  bool mtf = false;
  for (const auto& o : objs)
    if (o.contains("message") && o["message"] == "MWD_StreamAngles") mtf |= o["signals"]["TF_Type"] == 1;
  EXPECT_TRUE(mtf);
  // The hand-built records of node 1 came through (canmatrix_compare.py skips the record lines).
  int surveys = 0, dynamics = 0;
  for (const auto& o : objs) {
    if (!o.contains("record") || o["node"] != 1) continue;
    surveys += o["record"] == "survey";
    dynamics += o["record"] == "dynamics";
  }
  EXPECT_EQ(surveys, 3);
  EXPECT_EQ(dynamics, 3);
}

TEST(CanDecode, DamagedFramesAreReportedWithTheirStatus) {
  auto lines = lines_of(read_file(sim_log("dmg.log", 400)));
  ASSERT_GT(lines.size(), 300u);
  // Indices of the fast toolface frames (18D00030).
  std::vector<std::size_t> tf;
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].find(" 18D00030#") != std::string::npos) tf.push_back(i);
  ASSERT_GT(tf.size(), 40u);
  auto flip = [](std::string l) {  // flip a bit of data byte 3
    const std::size_t p = l.find('#') + 1 + 6;
    l[p] = l[p] == '0' ? '1' : '0';
    return l;
  };
  std::vector<std::string> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (i == tf[10]) {
      out.push_back(flip(l));  // corrupted → crc; it does not move the counter on, so the next is a gap
    } else if (i == tf[20]) {
      out.push_back(l.substr(0, l.size() - 2));  // truncated → length
    } else if (i == tf[30]) {
      out.push_back(l);
      out.push_back(l);  // replayed → repeat
    } else if (i == tf[35]) {  // NOLINT(bugprone-branch-clone): each branch is a distinct fault case
      continue;  // dropped → the next is a counter gap
    } else if (i == tf[38]) {
      out.push_back(lines[tf[39]]);  // reordered: 39 before 38 → gap, then 38 is stale
      out.push_back(l);
    } else if (i == tf[39]) {
      continue;
    } else {
      out.push_back(l);
    }
    if (i == 50) {
      out.push_back("(1700000000.400000) can0 123#00");       // unknown id
      out.push_back("(1700000000.400000) can0 18D000F0#00");  // unknown function
      out.push_back("this is not a candump line");            // malformed
      out.push_back("(1700000000.400000) can0 18D00030#0");   // malformed (odd digits)
      out.push_back(std::string(5000, 'x'));                  // over-long
    }
  }
  const std::string in = write_file("dmg_full.log", join(out));
  const RunResult d = run(kDecode + " --candump " + in + " --format jsonl --stats", 20);
  ASSERT_EQ(d.exit_code, 0) << d.err;
  std::vector<nlohmann::json> objs;  // the frames (not the record lines)
  for (auto& o : parse_jsonl(d.out))
    if (!o.contains("record")) objs.push_back(std::move(o));
  std::map<std::string, int> st;
  for (const auto& o : objs) st[o["status"].get<std::string>()]++;
  EXPECT_EQ(st["crc"], 1);
  EXPECT_EQ(st["length"], 1);
  EXPECT_EQ(st["repeat"], 1);
  EXPECT_EQ(st["unknown id"], 2);
  EXPECT_EQ(st["stale"], 1);
  // Gaps: after the crc frame and after the length frame (neither counts as received), after the
  // dropped frame, and at the reordered pair (39 before 38: 39 is a gap, 38 then stale).
  EXPECT_EQ(st["counter gap"], 4) << d.out;
  EXPECT_EQ(static_cast<std::size_t>(st["ok"] + st["crc"] + st["length"] + st["repeat"] + st["unknown id"] +
                                     st["stale"] + st["counter gap"]),
            objs.size());
  EXPECT_NE(d.err.find(": expected '(' timestamp"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find(": odd number of hex digits in data"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find(": line longer than 4096 characters"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("malformed lines 3"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("duplicated 1, corrupt 2, unknown 2"), std::string::npos) << d.err;
  for (const auto& o : objs) {
    if (o["status"] == "unknown id") {
      EXPECT_TRUE(o["message"].is_null());
      EXPECT_TRUE(o["signals"].empty());
    }
    if (o["status"] == "length") {
      EXPECT_TRUE(o["signals"].empty());
    }
  }
}

TEST(CanDecode, GarbageNeverCrashesOrHangs) {
  std::mt19937 rng(5);
  std::string garbage;
  for (int i = 0; i < 200000; ++i) garbage.push_back(static_cast<char>(rng() & 0xFF));
  std::string near_miss;
  const char* alphabet = "()0123456789.#R ABCDEFcan\n";
  for (int i = 0; i < 200000; ++i) near_miss.push_back(alphabet[rng() % 26]);
  for (const std::string& text : {garbage, near_miss, std::string()}) {
    const std::string in = write_file("garbage.log", text);
    for (const char* fmt : {"jsonl", "csv", "wits", "table", "none"}) {
      const RunResult d = run(kDecode + " --candump " + in + " --stats --format " + fmt, 20);
      EXPECT_EQ(d.exit_code, 0) << fmt << ": " << d.err.substr(0, 300);
    }
  }
  const RunResult d =
      run("cat " + write_file("g2.log", near_miss) + " | " + kDecode + " --candump - --format jsonl");
  EXPECT_EQ(d.exit_code, 0);
}

TEST(CanDecode, CsvWitsAndTableFormats) {
  const std::string log = sim_log("fmt.log", 300);
  const RunResult csv = run(kDecode + " --candump " + log + " --format csv");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  const Csv c = parse_csv(csv.out);
  ASSERT_EQ(c.header,
            (std::vector<std::string>{"t_s", "iface", "id", "node", "message", "status", "signal", "value"}));
  ASSERT_GT(c.rows.size(), 100u);
  EXPECT_EQ(c.str(0, "message"), "MWD_FastToolface");
  EXPECT_EQ(c.str(0, "signal"), "E2E_CRC");

  // WITS record 07 comes from survey records only: the continuous stream gives none.
  const std::string stream = write_file("fmt_stream.log", stream_only(read_file(log)));
  RunResult w = run(kDecode + " --candump " + stream + " --format wits --stats");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_EQ(w.out, "");
  EXPECT_NE(w.err.find("survey records 0, incomplete dropped 0"), std::string::npos) << w.err;
  // The stream with two survey records (GTF at 45 deg, then MTF) of node 2 among it.
  std::int64_t t_us = 1700000001000000LL;
  std::string text = read_file(stream);
  text += survey_lines(
      2, 0, {7, 45.0, 123.456, 210.5, false, 80, 1, 48000, 60, 0.01, 0.1, 0.2, 100.5, 5, 625, {}}, t_us);
  text += survey_lines(
      2, 1, {8, 2.5, 10.002, 33.3, true, 80, 1, 48000, 60, 0.01, 0.1, 0.2, 110.5, 5, 625, {}}, t_us);
  w = run(kDecode + " --candump " + write_file("fmt_rec.log", text) + " --format wits");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const auto wl = lines_of(w.out);
  ASSERT_EQ(wl.size(), 16u) << w.out;
  EXPECT_EQ(wl[0], "&&\r");
  EXPECT_EQ(wl[1], "07047\r");
  EXPECT_EQ(wl[2], "0705231114\r");  // 1700000001 s: 2023-11-14 22:13:21 UTC
  EXPECT_EQ(wl[3], "0706221321\r");
  EXPECT_EQ(wl[4], "071345.000\r");
  EXPECT_EQ(wl[5], "0714123.456\r");
  EXPECT_EQ(wl[6], "0717210.500\r");  // gravity toolface
  EXPECT_EQ(wl[7], "!!\r");
  EXPECT_EQ(wl[9], "07048\r");
  EXPECT_EQ(wl[12], "07132.500\r");
  EXPECT_EQ(wl[13], "071410.002\r");
  EXPECT_EQ(wl[14], "071633.300\r");  // magnetic toolface

  const RunResult t = run(kDecode + " --candump " + log + " --format table");
  ASSERT_EQ(t.exit_code, 0);
  EXPECT_NE(t.out.find("MWD_StreamAngles"), std::string::npos);
  EXPECT_NE(t.out.find("Inclination="), std::string::npos);
}

TEST(CanDecode, WitsTcpServerStreamsToAClient) {
  // The simulated stream with 20 survey records of node 1 after it.
  std::string text = read_file(sim_log("wits_sim.log", 300));
  std::int64_t t = 1700000010000000LL;
  for (unsigned k = 0; k < 20; ++k)
    text +=
        survey_lines(1, static_cast<std::uint8_t>(k & 15u),
                     {k + 1, 30, 40, 50, false, 80, 1, 48000, 60, 0.01, 0.1, 0.2, 100.5 + k, 5, 625, {}}, t);
  const std::string log = write_file("wits.log", text);
  const int port = 20000 + static_cast<int>(getpid() % 20000);
  const std::string err = temp_dir() + "/wits_srv.err";
  std::FILE* srv = popen((  // NOLINT(cert-env33-c): the test runs the tool under test through the shell by design
                          "timeout -s KILL 30 " + kDecode + " --candump " + log +
                          " --format wits --wits-tcp " + std::to_string(port) + " 2>" + err)
                             .c_str(),
                         "r");
  ASSERT_NE(srv, nullptr);
  int fd = -1;
  for (int i = 0; i < 100 && fd < 0; ++i) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      fd = -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ASSERT_GE(fd, 0) << read_file(err);
  std::string got;
  char buf[4096];
  for (ssize_t n = 0; (n = ::read(fd, buf, sizeof buf)) > 0;) got.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  EXPECT_EQ(pclose(srv), 0) << read_file(err);
  EXPECT_EQ(got.substr(0, 4), "&&\r\n");
  EXPECT_EQ(std::count(got.begin(), got.end(), '!'), 2 * 20);  // a record per survey record
  EXPECT_NE(got.find("\r\n071330.000\r\n"), std::string::npos);
  EXPECT_NE(got.find("\r\n070420\r\n"), std::string::npos);
}

TEST(CanDecode, MissingInterfaceAndUsageErrors) {
  const RunResult r = run(kDecode + " --can vcan0 --format jsonl", 10);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(
      r.err.find(
          "no such CAN interface vcan0 (create it with: ip link add dev vcan0 type vcan && ip link set up "
          "vcan0)"),
      std::string::npos)
      << r.err;
  EXPECT_EQ(run(kDecode + " --format jsonl").exit_code, 2);
  EXPECT_EQ(run(kDecode + " --candump /nonexistent.log").exit_code, 2);
  EXPECT_EQ(run(kDecode + " --candump - --format xml").exit_code, 2);
}

TEST(CanDecode, MemoryStaysFlat) {
  // The same traffic, 100k and 1M lines: the peak RSS must not grow with the input.
  can::TxQueue<64> q;
  can::Scheduler<64> s(0, can::Rates{});
  mwd::fw::FrameResult fr;
  can::Health h;
  std::string small, big;
  std::size_t n = 0;
  for (std::int64_t t = 0; n < 1000000; t += 1000000) {
    fr.tf_deg = static_cast<double>(n % 360);
    s.tick(t, &fr, h, nullptr, q);
    can::Frame f;
    while (q.pop(f) && n < 1000000) {
      const std::string l = candump_line(f, 1700000000000000LL + t / 1000) + "\n";
      if (n < 100000) small += l;
      big += l;
      ++n;
    }
  }
  const std::string ps = write_file("mem_small.log", small), pb = write_file("mem_big.log", big);
  auto rss_kb = [&](const std::string& path) {
    const std::string tf = temp_dir() + "/rss.txt";
    const RunResult r = run("/usr/bin/time -f %M -o " + tf + " " + kDecode + " --candump " + path +
                            " --format jsonl --stats > /dev/null");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return std::stol(read_file(tf));
  };
  const long a = rss_kb(ps), b = rss_kb(pb);
  std::printf("max RSS: 100k lines %ld kB, 1M lines %ld kB\n", a, b);
  EXPECT_LT(b, a * 5 / 4 + 1024);
}

TEST(CanDecode, WriteDbcWitsOptionAndDiagnosticsLimit) {
  // --write-dbc writes the committed DBC, byte for byte; an unwritable path is an I/O error.
  const std::string dbc = temp_dir() + "/out.dbc";
  RunResult r = run(kDecode + " --write-dbc " + dbc);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(dbc), read_file(kSrc + "/firmware/can/mwd_probe.dbc"));
  r = run(kDecode + " --write-dbc /nonexistent/dir/out.dbc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot write '/nonexistent/dir/out.dbc'"), std::string::npos) << r.err;
  // --wits-tcp serves only the WITS format.
  const std::string log = sim_log("opt.log", 50);
  r = run(kDecode + " --candump " + log + " --format csv --wits-tcp 5000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--wits-tcp needs --format wits"), std::string::npos) << r.err;
  // A port already listened on: an error, not a hang.
  const int busy = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(busy, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ASSERT_EQ(::bind(busy, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(busy, 1), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(busy, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const int port = ntohs(a.sin_port);
  r = run(kDecode + " --candump " + log + " --format wits --wits-tcp " + std::to_string(port), 20);
  ::close(busy);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot serve WITS on 127.0.0.1:" + std::to_string(port)), std::string::npos) << r.err;
  // --max-diagnostics N: N malformed lines reported by number, then one note, then only counted.
  const std::string bad = write_file("diag.log", "junk 1\njunk 2\njunk 3\njunk 4\njunk 5\n");
  r = run(kDecode + " --candump " + bad + " --format none --stats --max-diagnostics 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("mwd-decode: line 1: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mwd-decode: line 2: "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("mwd-decode: line 3: "), std::string::npos) << r.err;
  const std::string note = "further malformed lines are only counted (--stats)";
  const std::size_t at = r.err.find(note);
  EXPECT_NE(at, std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(note, at + 1), std::string::npos) << "the note is printed once";
  EXPECT_NE(r.err.find("lines 5, frames 0, malformed lines 5"), std::string::npos) << r.err;
}

TEST(CanDecode, SurveyAndDynamicsRecordsInEveryFormatAndTheirCsvFiles) {
  // The simulated stream (node 0), then node 3's records: survey 1 complete, survey 2 without its
  // Field frame (dropped), survey 3 complete (MTF, flags), survey 4 with a corrupted Spread frame
  // (dropped); dynamics: two pairs, one MWD_Dynamics without its MWD_DynamicsVib (dropped), a pair.
  std::string text = stream_only(read_file(sim_log("rec_sim.log", 300)));
  std::int64_t t = 1700000012000000LL;
  const Survey s1{1,      12.3456, 234.5678, 101.2345, false,    85.37, 1.00012, 48123.46,
                  62.347, 0.0123,  0.4567,   1.2345,   1234.567, 5.04,  625,     {"SQC_G_TOTAL", "SQC_DIP"}};
  Survey s3 = s1;
  s3.number = 3;
  s3.mtf = true;
  s3.inc = 2.001;
  s3.sqc = {"SQC_STABILITY", "SQC_TEMP_RANGE", "SQC_UNCALIBRATED", "SQC_AZI_UNDEFINED"};
  s3.tend = 1300.01;
  Survey s2 = s1, s4 = s1;
  s2.number = 2;
  s4.number = 4;
  text += survey_lines(3, 0, s1, t);
  text += survey_lines(3, 1, s2, t, 2);  // without its Field frame
  text += survey_lines(3, 2, s3, t);
  std::string bad = survey_lines(3, 3, s4, t);
  const std::size_t spread = bad.find(" 18D00133#");
  ASSERT_NE(spread, std::string::npos);
  bad[spread + 10 + 9] = bad[spread + 10 + 9] == '0' ? '1' : '0';  // a data bit of its byte 4
  text += bad;
  const Dyn d1{2, 1, 123.4, 80.3, -0.7, 0.87, 1.2345, 0.4321, 17}, d2{0, 3, 0, 0, 0, 0, 0.0105, 0.002, 0};
  text += dynamics_lines(3, 0, d1, t);
  text += dynamics_lines(3, 1, d2, t, false);  // its Vib lost
  text += dynamics_lines(3, 2, d2, t);
  const std::string log = write_file("rec.log", text);
  const std::string sv = temp_dir() + "/rec_surveys.csv", dy = temp_dir() + "/rec_dynamics.csv";
  static_cast<void>(std::remove(sv.c_str()));  // may not exist yet
  static_cast<void>(std::remove(dy.c_str()));  // may not exist yet

  // jsonl: a line per record after its closing frame's line.
  RunResult r = run(kDecode + " --candump " + log + " --format jsonl --stats --surveys-out " + sv +
                    " --dynamics-out " + dy);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("survey records 2, incomplete dropped 2; dynamics records 2, incomplete dropped 1"),
            std::string::npos)
      << r.err;
  const auto objs = parse_jsonl(r.out);
  std::vector<nlohmann::json> recs;
  for (std::size_t i = 0; i < objs.size(); ++i) {
    if (!objs[i].contains("record")) continue;
    recs.push_back(objs[i]);
    ASSERT_GT(i, 0u);
    const std::string closing = objs[i]["record"] == "survey" ? "MWD_SurveyRecQc" : "MWD_DynamicsVib";
    EXPECT_EQ(objs[i - 1]["message"], closing);
    EXPECT_EQ(objs[i - 1]["t_s"], objs[i]["t_s"]);
  }
  ASSERT_EQ(recs.size(), 4u);
  const auto& j1 = recs[0];
  EXPECT_EQ(j1["record"], "survey");
  EXPECT_EQ(j1["iface"], "can0");
  EXPECT_EQ(j1["node"], 3);
  EXPECT_EQ(j1["survey"], 1);
  EXPECT_NEAR(j1["inc_deg"].get<double>(), s1.inc, 0.001);
  EXPECT_NEAR(j1["azi_deg"].get<double>(), s1.azi, 0.002);
  EXPECT_NEAR(j1["tf_deg"].get<double>(), s1.tf, 0.002);
  EXPECT_EQ(j1["tf_type"], "GTF");
  EXPECT_NEAR(j1["gtotal_g"].get<double>(), s1.g, 0.0001);
  EXPECT_NEAR(j1["btotal_nT"].get<double>(), s1.b, 0.1);
  EXPECT_NEAR(j1["dip_deg"].get<double>(), s1.dip, 0.01);
  EXPECT_NEAR(j1["temp_c"].get<double>(), s1.temp, 0.1);
  EXPECT_NEAR(j1["inc_sd_deg"].get<double>(), s1.inc_sd, 0.001);
  EXPECT_NEAR(j1["tf_sd_deg"].get<double>(), s1.tf_sd, 0.005);
  EXPECT_NEAR(j1["azi_sd_deg"].get<double>(), s1.azi_sd, 0.005);
  EXPECT_NEAR(j1["t_end_s"].get<double>(), s1.tend, 0.01);
  EXPECT_NEAR(j1["t_start_s"].get<double>(), s1.tend - s1.span, 0.11);
  EXPECT_EQ(j1["frames"], 625);
  EXPECT_EQ(j1["flags"], mwd::algo::kFlagGTotal | mwd::algo::kFlagDip);
  EXPECT_EQ(j1["flag_names"], "G_TOTAL|DIP");
  const auto& j3 = recs[1];
  EXPECT_EQ(j3["survey"], 3);
  EXPECT_EQ(j3["tf_type"], "MTF");
  EXPECT_EQ(j3["flag_names"], "AZI_UNDEFINED|STABILITY|TEMP_RANGE|UNCALIBRATED");
  EXPECT_EQ(j3["flags"], mwd::algo::kFlagAziUndefined | (1u << 9) | mwd::algo::kFlagTempRange |
                             mwd::algo::kFlagUncalibrated);
  const auto& jd = recs[2];
  EXPECT_EQ(jd["record"], "dynamics");
  EXPECT_EQ(jd["node"], 3);
  EXPECT_EQ(jd["state"], "ROTATING");
  EXPECT_EQ(jd["flow"], "ON");
  EXPECT_NEAR(jd["rpm"].get<double>(), d1.rpm, 0.1);
  EXPECT_NEAR(jd["rpm_min"].get<double>(), d1.rpm_min, 0.1);
  EXPECT_NEAR(jd["rpm_max"].get<double>(), d1.rpm_max, 0.1);
  EXPECT_NEAR(jd["stick_slip"].get<double>(), d1.ss, 0.01);
  EXPECT_NEAR(jd["lat_vib_g"].get<double>(), d1.lat, 0.0005);
  EXPECT_NEAR(jd["ax_vib_g"].get<double>(), d1.ax, 0.0005);
  EXPECT_EQ(jd["shocks"], 17);
  EXPECT_EQ(recs[3]["state"], "STATIC");
  EXPECT_EQ(recs[3]["flow"], "NO_INPUT");

  // The CSV files: exactly the headers of mwd-sim's, a row per record, every LSB kept.
  const Csv cs = parse_csv(read_file(sv));
  EXPECT_EQ(
      read_file(sv).substr(0, read_file(sv).find('\n') + 1),
      "survey,t_start_s,t_end_s,frames,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,temp_c,inc_sd_deg,"
      "azi_sd_deg,tf_sd_deg,flags,flag_names\n");
  ASSERT_EQ(cs.rows.size(), 2u);
  EXPECT_EQ(cs.rows[0], (std::vector<std::string>{"1", "1229.57", "1234.57", "625", "12.346", "234.568",
                                                  "101.234", "1.0001", "48123.5", "62.35", "85.4", "0.012",
                                                  "1.235", "0.455", "5", "G_TOTAL|DIP"}));
  EXPECT_EQ(cs.str(1, "survey"), "3");
  EXPECT_EQ(cs.str(1, "inc_deg"), "2.001");
  EXPECT_EQ(cs.str(1, "t_end_s"), "1300.01");
  EXPECT_EQ(cs.str(1, "flag_names"), "AZI_UNDEFINED|STABILITY|TEMP_RANGE|UNCALIBRATED");
  const std::string dtext = read_file(dy);
  EXPECT_EQ(dtext.substr(0, dtext.find('\n') + 1),
            "t_s,state,rpm,rpm_min,rpm_max,stick_slip,lat_vib_g,ax_vib_g,shocks\n");
  const Csv cd = parse_csv(dtext);
  ASSERT_EQ(cd.rows.size(), 2u);
  // t_s: the closing frame's candump time minus the simulator's epoch 1700000000 s.
  const std::size_t at = r.out.find("{\"t_s\":", r.out.rfind('\n', r.out.find("\"record\":\"dynamics\"")));
  ASSERT_NE(at, std::string::npos);
  const std::string vib_t = r.out.substr(at + 7, r.out.find(',', at) - at - 7);  // 1700000012.xxxxxx
  ASSERT_EQ(vib_t.substr(0, 8), "17000000") << vib_t;
  EXPECT_EQ(cd.str(0, "t_s"), vib_t.substr(8)) << vib_t;
  EXPECT_NEAR(cd.num(0, "t_s"), jd["t_s"].get<double>() - 1700000000.0, 1e-6);
  EXPECT_EQ(cd.rows[0], (std::vector<std::string>{cd.str(0, "t_s"), "ROTATING", "123.4", "80.3", "-0.7",
                                                  "0.87", "1.2345", "0.432", "17"}));
  EXPECT_EQ(cd.str(1, "state"), "STATIC");
  EXPECT_EQ(cd.str(1, "lat_vib_g"), "0.0105");

  // csv (long): a row per field of each record.
  r = run(kDecode + " --candump " + log + " --format csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv c = parse_csv(r.out);
  std::map<std::string, int> rows;
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    const std::string m = c.str(i, "message");
    if (m != "SURVEY_RECORD" && m != "DYNAMICS_RECORD") continue;
    rows[m]++;
    EXPECT_EQ(c.str(i, "node"), "3");
    EXPECT_EQ(c.str(i, "id"), "");
    EXPECT_EQ(c.str(i, "status"), "ok");
  }
  EXPECT_EQ(rows["SURVEY_RECORD"], 2 * 17);
  EXPECT_EQ(rows["DYNAMICS_RECORD"], 2 * 9);
  EXPECT_NE(r.out.find(",can0,,3,SURVEY_RECORD,ok,inc_deg,12.346\n"), std::string::npos);
  EXPECT_NE(r.out.find(",can0,,3,SURVEY_RECORD,ok,flag_names,G_TOTAL|DIP\n"), std::string::npos);
  EXPECT_NE(r.out.find(",can0,,3,DYNAMICS_RECORD,ok,state,ROTATING\n"), std::string::npos);

  // table: the survey records and the dynamics apart from the stream.
  r = run(kDecode + " --candump " + log + " --format table");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("survey records: 2 complete, 2 dropped (incomplete)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("     3       3     2.001   234.568   101.234 MTF   AZI_UNDEFINED|STABILITY"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("dynamics records: 2 complete, 1 dropped (incomplete)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("node  3  STATIC   flow NO_INPUT"), std::string::npos) << r.out;

  // wits: the two complete survey records, nothing from the stream.
  r = run(kDecode + " --candump " + log + " --format wits");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '&'), 2 * 2);
  EXPECT_NE(r.out.find("&&\r\n07041\r\n"), std::string::npos);
  EXPECT_NE(r.out.find("&&\r\n07043\r\n"), std::string::npos);

  // --format none still writes the files.
  static_cast<void>(std::remove(sv.c_str()));  // may not exist yet
  r = run(kDecode + " --candump " + log + " --format none --surveys-out " + sv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(parse_csv(read_file(sv)).rows.size(), 2u);
}

TEST(CanDecode, ARefusedRunWritesNoRecordFile) {
  const std::string log = sim_log("refuse.log", 50);
  const std::string sv = temp_dir() + "/refused_surveys.csv", dy = temp_dir() + "/refused_dynamics.csv";
  auto none_written = [&](const std::string& args, const std::string& why) {
    static_cast<void>(std::remove(sv.c_str()));  // may not exist yet
    static_cast<void>(std::remove(dy.c_str()));  // may not exist yet
    const RunResult r = run(kDecode + " " + args + " --surveys-out " + sv + " --dynamics-out " + dy, 20);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << args << ": " << r.err;
    EXPECT_NE(::access(sv.c_str(), F_OK), 0) << args;
    EXPECT_NE(::access(dy.c_str(), F_OK), 0) << args;
  };
  none_written("--candump " + log + " --format xml", "--format");
  none_written("--candump " + log + " --format csv --wits-tcp 5000", "--wits-tcp needs --format wits");
  none_written("--candump /nonexistent.log", "cannot open --candump '/nonexistent.log'");
  none_written("--can vcan0", "no such CAN interface vcan0");
  none_written("--format jsonl", "give --candump FILE|- or --can IFACE");
  // The same file twice, or the input: refused.
  RunResult r = run(kDecode + " --candump " + log + " --surveys-out " + sv + " --dynamics-out " + sv);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is also the --dynamics-out file"), std::string::npos) << r.err;
  EXPECT_NE(::access(sv.c_str(), F_OK), 0);
  // An unwritable file: an I/O error before any output.
  r = run(kDecode + " --candump " + log + " --format jsonl --surveys-out /nonexistent/dir/s.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot write '/nonexistent/dir/s.csv'"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  // A run without records writes the headers only.
  r = run(kDecode + " --candump " + write_file("refuse_stream.log", stream_only(read_file(log))) +
          " --format none --surveys-out " + sv + " --dynamics-out " + dy);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(
      read_file(sv),
      "survey,t_start_s,t_end_s,frames,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,temp_c,inc_sd_deg,"
      "azi_sd_deg,tf_sd_deg,flags,flag_names\n");
  EXPECT_EQ(read_file(dy), "t_s,state,rpm,rpm_min,rpm_max,stick_slip,lat_vib_g,ax_vib_g,shocks\n");
}

TEST(CanDecode, RecordFilesEqualMwdSimsWithinOneLsb) {
  // mwd-sim's own --surveys-out / --dynamics-out against mwd-decode's from the simulated bus: the
  // same rows, column by column within one LSB of the message signal (the value clamped to its
  // range first); t_start_s within TEnd's + Span's LSB; the dynamics t_s (period end on the probe's
  // clock vs the closing frame's candump time - 1700000000 s) within the transmission delay, 50 ms.
  using M = can::Msg;
  const std::map<std::string, std::pair<M, const char*>> lsb_of = {
      {"t_end_s", {M::kSurveyRecTime, "TEnd"}},       {"inc_deg", {M::kSurveyRecAngles, "Inclination"}},
      {"azi_deg", {M::kSurveyRecAngles, "Azimuth"}},  {"tf_deg", {M::kSurveyRecToolface, "Toolface"}},
      {"gtotal_g", {M::kSurveyRecField, "GTotal"}},   {"btotal_nT", {M::kSurveyRecField, "BTotal"}},
      {"dip_deg", {M::kSurveyRecSpread, "Dip"}},      {"temp_c", {M::kSurveyRecToolface, "Temperature"}},
      {"inc_sd_deg", {M::kSurveyRecSpread, "IncSd"}}, {"azi_sd_deg", {M::kSurveyRecQc, "AziSd"}},
      {"tf_sd_deg", {M::kSurveyRecSpread, "TfSd"}},   {"rpm", {M::kDynamics, "Rpm"}},
      {"rpm_min", {M::kDynamics, "RpmMin"}},          {"rpm_max", {M::kDynamics, "RpmMax"}},
      {"stick_slip", {M::kDynamicsVib, "StickSlip"}}, {"lat_vib_g", {M::kDynamicsVib, "LatVib"}},
      {"ax_vib_g", {M::kDynamicsVib, "AxVib"}}};
  auto compare = [&](const std::string& sim_csv, const std::string& dec_csv, std::size_t min_rows) {
    const Csv a = parse_csv(read_file(sim_csv)), b = parse_csv(read_file(dec_csv));
    EXPECT_EQ(a.header, b.header);
    ASSERT_EQ(a.rows.size(), b.rows.size()) << dec_csv;
    EXPECT_GE(a.rows.size(), min_rows) << sim_csv;
    int compared = 0;
    for (std::size_t i = 0; i < a.rows.size(); ++i) {
      for (const std::string& col : a.header) {
        SCOPED_TRACE(sim_csv + " row " + std::to_string(i) + " " + col);
        const auto it = lsb_of.find(col);
        if (it != lsb_of.end()) {
          const can::MessageDef& d = can::def(it->second.first);
          const can::SignalDef& s = d.sig[can::signal_index(d, it->second.second)];
          const double want = std::min(std::max(a.num(i, col), s.min), s.max);
          EXPECT_NEAR(b.num(i, col), want, s.factor * 1.000001) << a.str(i, col) << " vs " << b.str(i, col);
        } else if (col == "t_start_s") {
          EXPECT_NEAR(b.num(i, col), a.num(i, col), 0.01 + 0.1 + 1e-9);
        } else if (col == "t_s") {
          EXPECT_NEAR(b.num(i, col), a.num(i, col), 0.05);
          EXPECT_GE(b.num(i, col), a.num(i, col));
        } else {  // survey, frames, flags, flag_names, state, shocks: equal
          EXPECT_EQ(b.str(i, col), a.str(i, col));
        }
        ++compared;
      }
    }
    std::printf("%s: %zu rows, %d fields compared\n", dec_csv.c_str(), a.rows.size(), compared);
  };
  const std::string dir = temp_dir() + "/";
  for (const auto& [name, args, surveys, periods] :
       std::vector<std::tuple<std::string, std::string, std::size_t, std::size_t>>{
           {"st", "--frames 3000 --profile static", 1, 20},
           {"ss", "--frames 1500 --profile stick_slip --rps 1 --freq-hz 0.5", 0, 10}}) {
    const RunResult r =
        run(kSim + " run " + args + " --format none --can-log " + dir + name + ".log --surveys-out " + dir +
            name + "_sim_s.csv --dynamics-out " + dir + name + "_sim_d.csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const RunResult d =
        run(kDecode + " --candump " + dir + name + ".log --format none --stats --surveys-out " + dir + name +
            "_dec_s.csv --dynamics-out " + dir + name + "_dec_d.csv");
    ASSERT_EQ(d.exit_code, 0) << d.err;
    EXPECT_NE(d.err.find("incomplete dropped 0; dynamics records"), std::string::npos) << d.err;
    compare(dir + name + "_sim_s.csv", dir + name + "_dec_s.csv", surveys);
    compare(dir + name + "_sim_d.csv", dir + name + "_dec_d.csv", periods);
  }
}
