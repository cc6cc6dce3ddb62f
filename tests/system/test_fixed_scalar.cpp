// `--scalar fixed` (Q31.32) against `--scalar double` (S4 acceptance): the same scenario, the same
// seed, the frames CSVs compared frame by frame. inc, azi and tf within 0.005° on every frame whose
// solution is defined; static, sine 5 Hz 30° and rotation 3 rev/s; methods none and auto; poll
// variants 1 and 4; with and without --ideal. And replay of a sample log with both scalars.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "../common/test_util.hpp"
#include "mwd/algo/flags.hpp"

using namespace mwd::test;

namespace {

const std::string kSim = MWD_SIM_EXE;
constexpr double kTolDeg = 0.005;

std::string path(const std::string& name) { return temp_dir() + "/" + name; }

std::uint32_t flags_of(const Csv& csv, std::size_t row) {
  return static_cast<std::uint32_t>(std::strtoul(csv.str(row, "flags").c_str(), nullptr, 10));
}

struct MaxDiff {
  double inc = 0, azi = 0, tf = 0;
  std::size_t compared = 0, flag_mismatch = 0;
};

MaxDiff compare(const Csv& a, const Csv& b) {
  MaxDiff m;
  EXPECT_EQ(a.rows.size(), b.rows.size());
  const std::uint32_t undefined = mwd::algo::kFlagGInvalid | mwd::algo::kFlagMInvalid | mwd::algo::kFlagTfUndefined |
                                  mwd::algo::kFlagAziUndefined;
  for (std::size_t i = 0; i < a.rows.size() && i < b.rows.size(); ++i) {
    EXPECT_EQ(a.str(i, "seq"), b.str(i, "seq"));
    const std::uint32_t fa = flags_of(a, i), fb = flags_of(b, i);
    if (fa != fb) ++m.flag_mismatch;
    if ((fa | fb) & undefined) continue;
    EXPECT_EQ(a.str(i, "tf_type"), b.str(i, "tf_type")) << "row " << i;
    ++m.compared;
    m.inc = std::max(m.inc, ang_diff_deg(a.num(i, "inc_deg"), b.num(i, "inc_deg")));
    m.azi = std::max(m.azi, ang_diff_deg(a.num(i, "azi_deg"), b.num(i, "azi_deg")));
    m.tf = std::max(m.tf, ang_diff_deg(a.num(i, "tf_deg"), b.num(i, "tf_deg")));
  }
  return m;
}

Csv run_frames(const std::string& args, const std::string& scalar, const std::string& tag) {
  const std::string out = path("fixed_" + tag + "_" + scalar + ".csv");
  const RunResult r = run(kSim + " run " + args + " --scalar " + scalar + " --frames-out " + out, 120);
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  return parse_csv(read_file(out));
}

}  // namespace

TEST(FixedScalar, RunMatchesDouble) {
  const char* profiles[][2] = {{"static", "--profile static"},
                               {"sine5", "--profile sine --freq-hz 5 --amp-deg 30"},
                               {"rot3", "--profile rotate --rps 3"}};
  int n = 0;
  for (const auto& p : profiles) {
    for (const char* method : {"none", "auto"}) {
      for (int variant : {1, 4}) {
        for (const char* ideal : {"", " --ideal"}) {
          const std::string args = std::string(p[1]) + " --method " + method + " --variant " +
                                   std::to_string(variant) + ideal + " --frames 300 --seed 1";
          const std::string tag = std::to_string(n++);
          const Csv d = run_frames(args, "double", tag);
          const Csv f = run_frames(args, "fixed", tag);
          ASSERT_GT(d.rows.size(), 200u) << args;
          const MaxDiff m = compare(d, f);
          std::printf("fixed vs double: %-45s max inc %.1e azi %.1e tf %.1e deg (%zu frames, %zu flag differences)\n",
                      args.c_str(), m.inc, m.azi, m.tf, m.compared, m.flag_mismatch);
          EXPECT_GT(m.compared, 200u) << args;
          EXPECT_LE(m.inc, kTolDeg) << args;
          EXPECT_LE(m.azi, kTolDeg) << args;
          EXPECT_LE(m.tf, kTolDeg) << args;
          // QC flags are thresholds: a value within a few LSB of one may land either side.
          EXPECT_LE(m.flag_mismatch, 3u) << args;
        }
      }
    }
  }
}

TEST(FixedScalar, ReplayMatchesDouble) {
  // A sample log from the simulated probe (sensor errors, noise, sine torsion), then replayed.
  const std::string log = path("fixed_replay_samples.csv");
  const RunResult g = run(kSim + " run --profile sine --freq-hz 5 --amp-deg 30 --frames 200 --samples " + log, 60);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  for (const char* method : {"none", "auto"}) {
    Csv out[2];
    int i = 0;
    for (const char* scalar : {"double", "fixed"}) {
      std::string cmd = kSim;
      cmd.append(" replay --method ").append(method).append(" --scalar ").append(scalar).append(" --input ").append(log);
      const RunResult r = run(cmd, 60);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      out[i++] = parse_csv(r.out);
    }
    ASSERT_GT(out[0].rows.size(), 150u);
    const MaxDiff m = compare(out[0], out[1]);
    std::printf("replay fixed vs double (%s): max inc %.1e azi %.1e tf %.1e deg (%zu frames)\n", method, m.inc, m.azi,
                m.tf, m.compared);
    EXPECT_LE(m.inc, kTolDeg);
    EXPECT_LE(m.azi, kTolDeg);
    EXPECT_LE(m.tf, kTolDeg);
  }
}

TEST(FixedScalar, BadScalarIsAUsageError) {
  EXPECT_EQ(run(kSim + " run --scalar half --frames 1").exit_code, 2);
  EXPECT_EQ(run(kSim + " replay --scalar half --input /dev/null").exit_code, 2);
}
