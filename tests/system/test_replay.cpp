// mwd-sim replay as a user meets it: the binary, on sample logs this test writes from the forward
// model (not by mwd-sim), and on every kind of malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../common/test_util.hpp"
#include "mwd/algo/static_solution.hpp"

using namespace mwd::test;

namespace {

constexpr double kD2R = 0.017453292519943295769;
const std::string kSim = MWD_SIM_EXE;

struct Pose {
  double inc, azi, tf;
};

/// Writes a sample log of static poses, one frame per pose, with channel order `order`.
std::string make_log(const std::vector<Pose>& poses, double B, double dip, const std::vector<std::string>& order,
                     double slot_s = 0.001) {
  std::string s = "# written by test_replay from the forward model of DOMAIN.md\nt_s,channel,value\n";
  double t = 0;
  char buf[128];
  for (const Pose& p : poses) {
    mwd::algo::Vec3<double> g, m;
    mwd::algo::forward_model<double>(p.inc * kD2R, p.azi * kD2R, p.tf * kD2R, dip * kD2R, g, m);
    for (const auto& ch : order) {
      double v = 0;
      if (ch == "gx") v = g.x();
      if (ch == "gy") v = g.y();
      if (ch == "gz") v = g.z();
      if (ch == "mx") v = m.x() * B;
      if (ch == "my") v = m.y() * B;
      if (ch == "mz") v = m.z() * B;
      if (ch == "vsup") v = 24.0;
      if (ch == "temp") v = 80.0;
      static_cast<void>(std::snprintf(buf, sizeof buf, "%.6f,%s,%.10g\n", t, ch.c_str(), v));  // fits
      s += buf;
      t += slot_s;
    }
  }
  return s;
}

const std::vector<std::string> kV1 = {"gx", "gy", "gz", "mx", "my", "mz", "vsup", "temp"};
const std::vector<std::string> kV4 = {"gx", "mx", "gy", "my", "gz", "mz"};

std::vector<Pose> random_poses(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Pose> p;
  p.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p.push_back({6.0 + 168.0 * u(rng), 360.0 * u(rng), 360.0 * u(rng)});
  return p;
}

void expect_no_nan(const std::string& text) {
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("inf"), std::string::npos);
}

}  // namespace

TEST(Replay, FramesMatchTheForwardModel) {
  for (const auto* order : {&kV1, &kV4}) {
    const auto poses = random_poses(200, 7);
    const std::string in = write_file("poses.csv", make_log(poses, 48000.0, 65.0, *order));
    const RunResult r = run(kSim + " replay --method none --input " + in + " --btotal-nT 48000 --dip-deg 65");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Csv csv = parse_csv(r.out);
    const std::vector<std::string> want = {"t_s", "inc_deg", "azi_deg", "tf_deg", "gtotal_g",
                                           "btotal_nT", "dip_deg", "tf_type", "flags"};
    ASSERT_GE(csv.header.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(csv.header[i], want[i]);
    ASSERT_EQ(csv.rows.size(), poses.size());
    double max_err = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      EXPECT_EQ(csv.str(i, "flags"), "0") << i;
      EXPECT_EQ(csv.str(i, "tf_type"), "GTF");
      EXPECT_NEAR(csv.num(i, "t_s"), static_cast<double>(i) * 0.001 * static_cast<double>(order->size()), 1e-9);
      max_err = std::max({max_err, std::fabs(csv.num(i, "inc_deg") - poses[i].inc),
                          ang_diff_deg(csv.num(i, "azi_deg"), poses[i].azi),
                          ang_diff_deg(csv.num(i, "tf_deg"), poses[i].tf)});
      EXPECT_NEAR(csv.num(i, "gtotal_g"), 1.0, 1e-6);
      EXPECT_NEAR(csv.num(i, "btotal_nT"), 48000.0, 1e-3);
      EXPECT_NEAR(csv.num(i, "dip_deg"), 65.0, 1e-5);
    }
    EXPECT_LT(max_err, 1e-3);
  }
}

TEST(Replay, NearVerticalReportsMtfAndQcFlagsShow) {
  const std::string in = write_file("vert.csv", make_log({{2.0, 30.0, 40.0}, {0.0, 30.0, 40.0}, {45, 10, 20}},
                                                         50000.0, 60.0, kV1));
  // Reference B-total deliberately 1000 nT off: every frame must carry B_TOTAL.
  const RunResult r = run(kSim + " replay --method none --input " + in + " --btotal-nT 51000 --dip-deg 60");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(r.out);
  ASSERT_EQ(csv.rows.size(), 3u);
  EXPECT_EQ(csv.str(0, "tf_type"), "MTF");
  EXPECT_EQ(csv.str(1, "tf_type"), "MTF");
  EXPECT_NEAR(ang_diff_deg(csv.num(1, "tf_deg"), 70.0), 0.0, 1e-3);  // α + φ at θ = 0
  EXPECT_EQ(csv.str(2, "tf_type"), "GTF");
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NE(csv.str(i, "flag_names").find("B_TOTAL"), std::string::npos);
  EXPECT_NE(csv.str(1, "flag_names").find("AZI_UNDEFINED"), std::string::npos);
}

TEST(Replay, TableFormatIsReadable) {
  const std::string in = write_file("t.csv", make_log(random_poses(3, 1), 50000.0, 60.0, kV1));
  const RunResult r = run(kSim + " replay --method none --format table --input " + in);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("inc_deg"), std::string::npos);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 4);
}

TEST(Replay, StdinAndStdout) {
  const std::string in = write_file("s.csv", make_log(random_poses(5, 2), 50000.0, 60.0, kV1));
  const std::string out = temp_dir() + "/s_out.csv";
  const RunResult r = run("cat " + in + " | " + kSim + " replay --method none --input - --output " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(parse_csv(read_file(out)).rows.size(), 5u);
}

TEST(Replay, BadOptionsAreUsageErrors) {
  const std::string in = write_file("o.csv", make_log(random_poses(2, 3), 50000.0, 60.0, kV1));
  for (const std::string& opts : {std::string("--method nonsense"), std::string("--btotal-nT -5"),
                                  std::string("--dip-deg 95"), std::string("--gtotal-g nan"),
                                  std::string("--format xml"), std::string("--bogus")}) {
    const RunResult r = run(kSim + " replay --method none --input " + in + " " + opts);
    EXPECT_EQ(r.exit_code, 2) << opts;
    EXPECT_FALSE(r.err.empty()) << opts;
    EXPECT_EQ(r.out.find("t_s,"), std::string::npos) << opts;
  }
  const RunResult r = run(kSim + " replay --input /nonexistent/file.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos);
}

TEST(Replay, MalformedInputsNeverCrashOrNan) {
  const std::string good = make_log(random_poses(4, 5), 50000.0, 60.0, kV1);
  const std::size_t third_frame = [&] {
    std::size_t p = 0;
    for (int i = 0; i < 2 + 8 * 2; ++i) p = good.find('\n', p) + 1;  // comment, header, 2 frames
    return p;
  }();
  struct Case {
    const char* name;
    std::string text;
    int exit_code;
    std::size_t frames;  ///< frames written (0 for fatal)
  };
  std::string garbage;
  std::mt19937 rng(9);
  for (int i = 0; i < 20000; ++i) garbage.push_back(static_cast<char>(rng() & 0xFF));
  std::vector<Case> cases = {
      {"wrong header", "time,ch,v\n" + good.substr(good.find('\n', good.find('\n') + 1) + 1), 2, 0},
      {"binary garbage", garbage, 2, 0},
      {"garbage after two frames", good.substr(0, third_frame) + garbage, 3, 0},
      // A bad line between two frames flags the next one: no frame of its own.
      {"unknown channel", good.substr(0, third_frame) + "0.0161,gq,1\n" + good.substr(third_frame), 3, 4},
      {"non-numeric", good.substr(0, third_frame) + "0.0161,gx,abc\n" + good.substr(third_frame), 3, 4},
      {"nan", good.substr(0, third_frame) + "0.0161,mx,NaN\n" + good.substr(third_frame), 3, 4},
      {"absurd", good.substr(0, third_frame) + "0.0161,mx,1e300\n" + good.substr(third_frame), 3, 4},
      {"truncated last line", good.substr(0, good.size() - 5), 3, 4},
      {"time backwards", good.substr(0, third_frame) + "0.0001,gx,0.1\n" + good.substr(third_frame), 3, 5},
      {"empty", "", 2, 0},
  };
  for (const auto& c : cases) {
    const std::string in = write_file("bad.csv", c.text);
    const RunResult r = run(kSim + " replay --method none --input " + in, 20);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.name << ": " << r.err;
    expect_no_nan(r.out);
    const std::string first_err = r.err.substr(0, r.err.find('\n'));
    EXPECT_NE(first_err.find("line "), std::string::npos) << c.name << ": " << r.err;
    const Csv csv = parse_csv(r.out);
    if (c.exit_code == 2) {
      EXPECT_TRUE(csv.rows.empty()) << c.name;
      continue;
    }
    if (c.frames) {
      EXPECT_EQ(csv.rows.size(), c.frames) << c.name;
    }
    // Frames untouched by the bad line stay clean: nothing already good is lost.
    std::size_t clean = 0;
    for (std::size_t i = 0; i < csv.rows.size(); ++i) clean += csv.str(i, "flags") == "0";
    EXPECT_GE(clean, c.frames ? c.frames - 1 : 2u) << c.name;
  }
}
