// mwd-probe-host in the host suite: the MCU images' processing (fw::Probe with the cortex-m4f float
// and cortex-m0 fixed-point scalars, firmware/app/table_setup.hpp) fed the simulator's raw-frame
// log of the code table's scenario (tests/mcu/regen_code_table.sh). The MCU tests compare the
// images with this program under QEMU; here it is checked against mwd-sim itself and mwd-decode,
// and its error paths as a user meets them.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <string>

#include "../common/test_util.hpp"

using namespace mwd::test;

namespace {

const std::string kSim = MWD_SIM_EXE;
const std::string kProbeHost = MWD_PROBE_HOST_EXE;
const std::string kDecode = MWD_DECODE_EXE;

// The code table's scenario (tests/mcu/regen_code_table.sh).
const std::string kTableArgs =
    " --variant 1 --profile sine --amp-deg 30 --freq-hz 3 --inc-deg 45 --azi-deg 120 --dip-deg 60"
    " --btotal-nT 50000 --frames 240 --seed 11";

struct Table {
  std::string raw, blob, sim_frames;
};

/// mwd-sim's raw log, lab calibration blob and (double) frames of the table scenario, made once.
const Table& table() {
  static const Table t = [] {
    Table x{temp_dir() + "/ph_raw.csv", temp_dir() + "/ph_blob.bin", temp_dir() + "/ph_sim_frames.csv"};
    const RunResult r = run(kSim + " run" + kTableArgs + " --format none --raw-out " + x.raw +
                            " --write-calib-blob " + x.blob + " --frames-out " + x.sim_frames);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return x;
  }();
  return t;
}

std::string hash_of(const std::string& out) {
  std::smatch m;
  static const std::regex re("result_hash \\S+ \\S+ ([0-9A-F]{16})");
  return std::regex_search(out, m, re) ? m[1].str() : "";
}

}  // namespace

TEST(ProbeHost, BothBoardsReproduceTheSimulatorsFramesFromItsRawLog) {
  const Table& t = table();
  const Csv sim = parse_csv(read_file(t.sim_frames));
  ASSERT_EQ(sim.rows.size(), 240u);
  for (const std::string board : {"cortex-m4f", "cortex-m0"}) {
    SCOPED_TRACE(board);
    const std::string frames = temp_dir() + "/ph_frames_" + board + ".csv";
    const RunResult r = run(kProbeHost + " --board " + board + " --raw " + t.raw + " --calib-blob " + t.blob +
                            " --frames-out " + frames);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_NE(r.out.find("frames " + board + " auto 240\n"), std::string::npos) << r.out;
    EXPECT_EQ(hash_of(r.out).size(), 16u) << r.out;
    const Csv ph = parse_csv(read_file(frames));
    EXPECT_EQ(ph.header, sim.header);
    ASSERT_EQ(ph.rows.size(), sim.rows.size());
    double worst = 0;
    for (std::size_t i = 0; i < sim.rows.size(); ++i) {
      EXPECT_EQ(ph.str(i, "seq"), sim.str(i, "seq"));
      EXPECT_EQ(ph.str(i, "t_s"), sim.str(i, "t_s"));
      EXPECT_EQ(ph.str(i, "flags"), sim.str(i, "flags")) << "frame " << i;
      EXPECT_EQ(ph.str(i, "tf_type"), sim.str(i, "tf_type")) << "frame " << i;
      for (const char* a : {"inc_deg", "azi_deg", "tf_deg", "dip_deg"})
        worst = std::max(worst, ang_diff_deg(ph.num(i, a), sim.num(i, a)));
      EXPECT_NEAR(ph.num(i, "gtotal_g"), sim.num(i, "gtotal_g"), 1e-5);
      EXPECT_NEAR(ph.num(i, "btotal_nT"), sim.num(i, "btotal_nT"), 1.0);
    }
    // float and Q31.32 against double: well inside the 0.1 deg of the accuracy tables.
    EXPECT_LT(worst, 0.01) << board;
  }
}

TEST(ProbeHost, DefaultBlobIsTheCodeTablesAndTheHashIsDeterministic) {
  const Table& t = table();
  // The code table is current (test mcu_code_table_current), so its blob is the simulator's.
  const RunResult a = run(kProbeHost + " --board cortex-m0 --raw " + t.raw);
  const RunResult b = run(kProbeHost + " --board cortex-m0 --raw - --calib-blob " + t.blob + " < " + t.raw);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_FALSE(hash_of(a.out).empty()) << a.out;
  EXPECT_EQ(a.out, b.out);
  const RunResult m4 = run(kProbeHost + " --board cortex-m4f --raw " + t.raw);
  ASSERT_EQ(m4.exit_code, 0) << m4.err;
  EXPECT_NE(hash_of(m4.out), hash_of(a.out)) << "float and fixed point cannot give the same bits";
}

TEST(ProbeHost, EveryMethodRunsAndIsNamedInTheOutput) {
  const Table& t = table();
  std::string prev_hash;
  for (const char* m : {"none", "seed", "resample", "track", "auto"}) {
    const RunResult r = run(kProbeHost + " --method " + m + " --raw " + t.raw);
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    EXPECT_NE(r.out.find(std::string("result_hash cortex-m4f ") + m + " "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(std::string("frames cortex-m4f ") + m + " 240"), std::string::npos) << r.out;
    if (std::string(m) == "seed") {
      EXPECT_NE(hash_of(r.out), prev_hash) << "seed must correct what none does not";
    }
    prev_hash = hash_of(r.out);
  }
}

TEST(ProbeHost, CanLogDecodesCleanlyWithMwdDecode) {
  const Table& t = table();
  const std::string can = temp_dir() + "/ph_can.log";
  ASSERT_EQ(run(kProbeHost + " --board cortex-m0 --raw " + t.raw + " --can-log " + can).exit_code, 0);
  const std::string log = read_file(can);
  // candump -L: "(sec.usec) can0 ID#DATA"
  const std::regex line_re("\\(\\d+\\.\\d{6}\\) can0 [0-9A-F]{3,8}#[0-9A-F]*");
  std::istringstream in(log);
  std::string l;
  std::size_t n = 0;
  while (std::getline(in, l)) {
    ++n;
    EXPECT_TRUE(std::regex_match(l, line_re)) << l;
  }
  EXPECT_GT(n, 200u);
  const RunResult d = run(kDecode + " --candump " + can + " --format none --stats");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NE(d.err.find("frames " + std::to_string(n) + ", malformed lines 0"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("ok " + std::to_string(n) + ", crc 0"), std::string::npos) << d.err;
}

TEST(ProbeHost, RefusedCalibrationBlobRunsUncalibratedWithAWarning) {
  const Table& t = table();
  const std::string blob = read_file(t.blob);
  ASSERT_GT(blob.size(), 16u);
  const std::string cut = write_file("ph_cut_blob.bin", blob.substr(0, blob.size() / 2));
  const RunResult r = run(kProbeHost + " --raw " + t.raw + " --calib-blob " + cut);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("calibration blob refused ("), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("running uncalibrated"), std::string::npos) << r.err;
  const RunResult good = run(kProbeHost + " --raw " + t.raw + " --calib-blob " + t.blob);
  EXPECT_NE(hash_of(r.out), hash_of(good.out));
}

TEST(ProbeHost, UsageAndInputErrorsExitWithStatus2) {
  const Table& t = table();
  RunResult r = run(kProbeHost + " --method bogus --raw " + t.raw);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown --method 'bogus' (one of none|seed|resample|track|smooth|auto)"), std::string::npos)
      << r.err;
  r = run(kProbeHost + " --raw /nonexistent/raw.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open --raw '/nonexistent/raw.csv'"), std::string::npos) << r.err;
  r = run(kProbeHost + " --raw " + t.raw + " --calib-blob /nonexistent/blob.bin");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open --calib-blob"), std::string::npos) << r.err;
  r = run(kProbeHost + " --raw " + t.raw + " --frames-out /nonexistent/dir/f.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot create --frames-out"), std::string::npos) << r.err;
  r = run(kProbeHost + " --raw " + t.raw + " --can-log /nonexistent/dir/c.log");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot create --can-log"), std::string::npos) << r.err;
  r = run(kProbeHost + " --board cortex-m3 --raw " + t.raw);
  EXPECT_EQ(r.exit_code, 2) << r.err;  // a usage error, as every tool's (CLI11's own code was 105)
  r = run(kProbeHost + " --bogus --raw " + t.raw);
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(ProbeHost, MalformedRawRowsAreRefusedWithTheLineAndTheField) {
  const Table& t = table();
  const std::string raw = read_file(t.raw);
  const std::size_t first_nl = raw.find('\n');
  const std::string header = raw.substr(0, first_nl + 1);
  const std::size_t second_nl = raw.find('\n', first_nl + 1);
  const std::string row = raw.substr(first_nl + 1, second_nl - first_nl);  // "0,0,255,...\n"
  struct Case {
    std::string row, why;
  };
  const std::string tail = row.substr(row.find(',') + 1);  // after seq
  const Case cases[] = {
      {"-1," + tail, "bad seq"},
      {"x," + tail, "bad seq"},
      {"0,4294967296," + tail.substr(tail.find(',') + 1), "bad flags"},
      {"0,0,256," + tail.substr(tail.find(',', tail.find(',') + 1) + 1), "bad present mask"},
      {"0,0,255,2147483648,0,0\n", "bad code"},
      {"0,0,255,1,zz,0\n", "bad t_ns"},
      {"0,0,255,1,0,-3\n", "bad channel flags"},
      {"0,0,255,1;0,0\n", "bad code"},
  };
  for (const Case& c : cases) {
    // Line 1 header, line 2 a comment, line 3 a blank line, line 4 a good row, line 5 the bad one.
    const std::string in = write_file("ph_bad.csv", header + "# comment\n\n" + row + c.row);
    const RunResult r = run(kProbeHost + " --raw " + in);
    EXPECT_EQ(r.exit_code, 2) << c.row;
    EXPECT_NE(r.err.find("line 5: " + c.why + "; not a raw-frame log row"), std::string::npos)
        << c.row << " -> " << r.err;
  }
  const std::string long_line = write_file("ph_long.csv", header + std::string(2000, '1') + "\n");
  const RunResult r = run(kProbeHost + " --raw " + long_line);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 2: longer than 1023 bytes; not a raw-frame log"), std::string::npos) << r.err;
}
