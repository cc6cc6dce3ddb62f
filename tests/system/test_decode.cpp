// mwd-decode and `mwd-sim run --can-log` as a user meets them: the simulated probe's bus decoded
// by mwd-decode and by a third-party tool (canmatrix) on the DBC; damaged logs; the output formats;
// the WITS TCP server; memory staying flat.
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
               raw[] = {100}, mode[] = {0};
  for (const auto& [code, params, n] : std::vector<std::tuple<can::CommandCode, const double*, std::size_t>>{
           {can::CommandCode::kSetReferenceField, ref, 2},
           {can::CommandCode::kSetReferenceGravity, g, 1},
           {can::CommandCode::kSetRates, rates, 3},
           {can::CommandCode::kSetPollSequence, v, 1},
           {can::CommandCode::kSetMethod, m, 1},
           {can::CommandCode::kSetRawDiag, raw, 1},
           {can::CommandCode::kSetMode, mode, 1},
           {can::CommandCode::kRequestSurvey, nullptr, 0}})
    text += candump_line(can::make_command(0, ctr++, code, params, n), t += 1000) + "\n";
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
    if (o["message"] == "MWD_SurveyAngles") mtf |= o["signals"]["TF_Type"] == 1;
  EXPECT_TRUE(mtf);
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
  const auto objs = parse_jsonl(d.out);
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

  const RunResult w = run(kDecode + " --candump " + log + " --format wits");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const auto wl = lines_of(w.out);
  ASSERT_GT(wl.size(), 8u);
  EXPECT_EQ(wl[0], "&&\r");
  EXPECT_EQ(wl[1], "07040\r");
  EXPECT_EQ(wl[2].substr(0, 4), "0705");
  EXPECT_EQ(wl[4].substr(0, 4), "0713");
  EXPECT_NEAR(std::stod(wl[4].substr(4)), 45.0, 1.0);
  EXPECT_EQ(wl[5].substr(0, 4), "0714");
  EXPECT_EQ(wl[6].substr(0, 4), "0717");  // gravity toolface at 45 deg inclination
  EXPECT_EQ(wl[7], "!!\r");

  const RunResult t = run(kDecode + " --candump " + log + " --format table");
  ASSERT_EQ(t.exit_code, 0);
  EXPECT_NE(t.out.find("MWD_SurveyAngles"), std::string::npos);
  EXPECT_NE(t.out.find("Inclination="), std::string::npos);
}

TEST(CanDecode, WitsTcpServerStreamsToAClient) {
  const std::string log = sim_log("wits.log", 300);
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
  EXPECT_GE(std::count(got.begin(), got.end(), '!'), 2 * 20);  // a record per survey, 10 Hz for 2.4 s
  EXPECT_NE(got.find("\r\n0713"), std::string::npos);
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
