// mwd-sim run as a user meets it: the binary, its frames CSV, sample log, truth file and summary,
// checked against replay (one code path), against an analytic model of the multiplexed ADC computed
// here (DOMAIN.md §3), against injected faults, calibration blobs, seeds and bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "../common/test_util.hpp"
#include "mwd/algo/flags.hpp"
#include "mwd/algo/static_solution.hpp"
#include "mwd/board/host_board.hpp"

using namespace mwd::test;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kD2R = kPi / 180.0;
constexpr double kR2D = 180.0 / kPi;
const std::string kSim = MWD_SIM_EXE;

std::string path(const std::string& name) { return temp_dir() + "/" + name; }

RunResult sim(const std::string& args, int timeout_s = 60) { return run(kSim + " " + args, timeout_s); }

/// `mwd-sim run` without dynamic correction (method none): the raw, skewed static solution that the
/// model of DOMAIN.md §3 describes. (The run's default method is a correction.)
RunResult sim_run(const std::string& args, int timeout_s = 60) { return sim("run --method none " + args, timeout_s); }

bool has_flag(const Csv& csv, std::size_t row, const char* name) {
  const std::string names = "|" + csv.str(row, "flag_names") + "|";
  return names.find("|" + std::string(name) + "|") != std::string::npos;
}

std::uint32_t flags_of(const Csv& csv, std::size_t row) {
  return static_cast<std::uint32_t>(std::strtoul(csv.str(row, "flags").c_str(), nullptr, 10));
}

void expect_no_nan(const std::string& text, const std::string& what) {
  std::string low = text;
  std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  EXPECT_EQ(low.find("nan"), std::string::npos) << what;
  EXPECT_EQ(low.find("inf"), std::string::npos) << what;
}

struct Counters {
  unsigned long long conversions = 0, late = 0, dropped = 0, saturated = 0, overruns = 0;
  bool found = false;
};

/// Reads `label` and the unsigned decimal number after it at the start of s, and moves s past them.
bool take_field(std::string_view& s, std::string_view label, unsigned long long& v) {
  if (s.substr(0, label.size()) != label) return false;
  s.remove_prefix(label.size());
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc()) return false;
  s.remove_prefix(static_cast<std::size_t>(end - s.data()));
  return true;
}

/// The sampler counters of the run summary ("sampler: conversions N, late N, dropped N, ...").
Counters parse_counters(const std::string& summary) {
  Counters c;
  const std::size_t at = summary.find("sampler:");
  if (at == std::string::npos) return c;
  std::string_view s(summary);
  s.remove_prefix(at);
  c.found = take_field(s, "sampler: conversions ", c.conversions) && take_field(s, ", late ", c.late) &&
            take_field(s, ", dropped ", c.dropped) && take_field(s, ", saturated ", c.saturated) &&
            take_field(s, ", overruns ", c.overruns);
  return c;
}

std::size_t count_lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

const std::vector<std::string> kOrder[4] = {
    {"gx", "gy", "gz", "mx", "my", "mz", "vsup", "temp"},
    {"gx", "gy", "mx", "my", "gz", "mz", "vsup", "temp"},
    {"gx", "mx", "gy", "my", "gz", "mz", "vsup", "temp"},
    {"gx", "mx", "gy", "my", "gz", "mz"},
};

int position(const std::vector<std::string>& order, const std::string& ch) {
  for (std::size_t i = 0; i < order.size(); ++i)
    if (order[i] == ch) return static_cast<int>(i);
  return -1;
}

double wrap180(double d) {
  d = std::fmod(d, 360.0);
  if (d >= 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return d;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// A.1 One code path: run's frames == replay of run's sample log, byte for byte.

TEST(Run, ReplayOfTheSampleLogReproducesTheFramesByteForByte) {
  struct Case {
    std::string name, args;
    std::size_t frames;
    std::vector<const char*> must_flag;  ///< flags the frames must show (the case is not trivial)
  };
  const std::string faults =
      " --fault stuck:gy:0.1:0.3 --fault drop:mx:0.2:0.25 --fault saturate:gz:0.3:0.32 --fault spike:my:0.4"
      " --fault late:gx:0.5:0.55 --fault brownout:vsup:0.6:0.7";
  const std::vector<Case> cases = {
      {"variant 1", "--variant 1", 300, {}},
      {"variant 2", "--variant 2", 300, {}},
      {"variant 3", "--variant 3 --btotal-nT 48000 --dip-deg 65", 300, {}},
      {"variant 4", "--variant 4 --btotal-nT 61000 --dip-deg -40", 300, {}},
      {"ideal", "--ideal", 300, {}},
      {"custom order", "--order gx,mx,gy,my,gz,mz,temp", 300, {}},
      {"sine", "--profile sine --freq-hz 3 --amp-deg 40", 300, {}},
      {"two_sine", "--profile two_sine", 300, {}},
      {"rotate", "--profile rotate --rps 2.5", 300, {}},
      {"stick_slip", "--profile stick_slip --rps 1.5 --freq-hz 0.7", 300, {}},
      {"faults", faults, 200, {"STUCK", "MISSING", "SATURATED", "SPIKE", "LATE", "BROWNOUT"}},
  };
  for (const Case& c : cases) {
    std::string b = "50000", d = "60";
    if (c.args.find("--btotal-nT 48000") != std::string::npos) b = "48000", d = "65";
    if (c.args.find("--btotal-nT 61000") != std::string::npos) b = "61000", d = "-40";
    const std::string S = path("a1_samples.csv"), F = path("a1_frames.csv");
    const RunResult r = sim_run(c.args + " --frames " + std::to_string(c.frames) + " --samples " + S +
                            " --frames-out " + F + " --format none");
    ASSERT_EQ(r.exit_code, 0) << c.name << ": " << r.err;
    const std::string frames = read_file(F);
    ASSERT_EQ(count_lines(frames), c.frames + 1) << c.name;
    const RunResult rep = sim("replay --method none --input " + S + " --btotal-nT " + b + " --dip-deg " + d);
    EXPECT_EQ(rep.exit_code, 0) << c.name << ": " << rep.err;
    EXPECT_EQ(rep.out, frames) << c.name;
    const Csv csv = parse_csv(frames);
    for (const char* flag : c.must_flag) {
      bool seen = false;
      for (std::size_t i = 0; i < csv.rows.size(); ++i) seen = seen || has_flag(csv, i, flag);
      EXPECT_TRUE(seen) << c.name << ": no frame flagged " << flag;
    }
  }
}

TEST(Run, ReplayReproducesTheFramesForEveryCorrectionMethod) {
  // The methods the binary offers, from its own help ("Dynamic-error correction: none|seed|...").
  const RunResult help = sim("run --help");
  ASSERT_EQ(help.exit_code, 0);
  const std::string key = "Dynamic-error correction: ";
  const std::size_t at = help.out.find(key);
  ASSERT_NE(at, std::string::npos) << help.out;
  std::string list = help.out.substr(at + key.size());
  const std::size_t list_end = list.find_first_of(" \n");
  if (list_end != std::string::npos) list.resize(list_end);
  std::vector<std::string> methods;
  for (std::size_t p = 0; p <= list.size();) {
    const std::size_t e = std::min(list.find('|', p), list.size());
    if (e > p) methods.push_back(list.substr(p, e - p));
    p = e + 1;
  }
  ASSERT_FALSE(methods.empty());
  EXPECT_EQ(methods.front(), "none");
  for (const std::string& m : methods) {
    for (const std::string& args : {std::string("--variant 1 --profile sine"), std::string("--variant 4 --profile rotate"),
                                    std::string("--profile stick_slip --fault drop:mx:0.2:0.25 --fault spike:gy:0.4")}) {
      const std::string S = path("a1m_samples.csv"), F = path("a1m_frames.csv");
      const RunResult r = sim("run --method " + m + " " + args + " --frames 250 --samples " + S + " --frames-out " + F +
                              " --format none");
      ASSERT_EQ(r.exit_code, 0) << m << " " << args << ": " << r.err;
      const std::string frames = read_file(F);
      ASSERT_EQ(count_lines(frames), 251u) << m << " " << args << ": one frame out per frame in";
      const RunResult rep = sim("replay --method " + m + " --input " + S);
      EXPECT_EQ(rep.exit_code, 0) << m << ": " << rep.err;
      EXPECT_EQ(rep.out, frames) << "method " << m << " " << args;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// A.2 The analytic model of the multiplexed ADC (DOMAIN.md §3), computed here.

namespace {

struct Motion {
  bool rotate = false;
  double phi0_deg = 0, amp_deg = 30, freq_hz = 2, rps = 1;
  double phi_rad(double t) const {
    if (rotate) return phi0_deg * kD2R + 2 * kPi * rps * t;
    return phi0_deg * kD2R + amp_deg * kD2R * std::sin(2 * kPi * freq_hz * t);
  }
};

struct ModelFrame {
  double inc_deg, azi_deg, tf_deg;
};

/// Each channel of frame n sampled at n·T_frame + k·slot (k its slot), from the forward model at
/// that instant's toolface; then the static solution on those skewed vectors.
std::vector<ModelFrame> model_frames(const std::vector<std::string>& order, double slot_s, std::size_t frames,
                                     const Motion& mo, double inc_deg, double azi_deg, double dip_deg) {
  std::vector<ModelFrame> out;
  const double T = slot_s * static_cast<double>(order.size());
  const std::vector<std::string> names = {"gx", "gy", "gz", "mx", "my", "mz"};
  for (std::size_t n = 0; n < frames; ++n) {
    double v[6] = {};
    for (std::size_t k = 0; k < order.size(); ++k) {
      const int ci = position(names, order[k]);
      if (ci < 0) continue;
      const double t = static_cast<double>(n) * T + static_cast<double>(k) * slot_s;
      mwd::algo::Vec3<double> g, m;
      mwd::algo::forward_model<double>(inc_deg * kD2R, azi_deg * kD2R, mo.phi_rad(t), dip_deg * kD2R, g, m);
      v[ci] = ci < 3 ? g(ci) : m(ci - 3);
    }
    const mwd::algo::Vec3<double> g(v[0], v[1], v[2]), m(v[3], v[4], v[5]);
    const auto s = mwd::algo::solve_static<double>(g, m, mwd::algo::SolverConfig<double>{});
    out.push_back({s.inc_rad * kR2D, s.azi_rad * kR2D, s.tf_rad * kR2D});
  }
  return out;
}

/// Runs mwd-sim on the ideal board and checks every frame against the model; then the RMS of the
/// toolface and inclination errors against the first-order formulas.
void check_against_model(const std::string& label, const std::string& motion_args, const Motion& mo, int variant,
                         double* rms_tf_formula_out = nullptr) {
  constexpr std::size_t kFrames = 1000;
  constexpr double kInc = 45, kAzi = 120, kDip = 60, kSlot = 0.001;
  const std::string F = path("a2_frames.csv");
  const RunResult r = sim_run("--ideal " + motion_args + " --slot-s 0.001 --variant " + std::to_string(variant) +
                          " --inc-deg 45 --azi-deg 120 --dip-deg 60 --btotal-nT 50000 --frames " +
                          std::to_string(kFrames) + " --frames-out " + F + " --format none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(read_file(F));
  ASSERT_EQ(csv.rows.size(), kFrames);
  const std::vector<std::string>& order = kOrder[variant - 1];
  const std::vector<ModelFrame> want = model_frames(order, kSlot, kFrames, mo, kInc, kAzi, kDip);
  const double T = kSlot * static_cast<double>(order.size());
  const int pos_gy = position(order, "gy");

  double max_dev = 0;
  double ss_tf = 0, ss_tf_formula = 0, ss_inc = 0, ss_inc_formula = 0;
  for (std::size_t n = 0; n < kFrames; ++n) {
    const double t_gx = static_cast<double>(n) * T;
    ASSERT_NEAR(csv.num(n, "t_s"), t_gx, 1e-9) << label << " frame " << n;
    ASSERT_EQ(csv.str(n, "tf_type"), "GTF");
    const double d_inc = std::fabs(csv.num(n, "inc_deg") - want[n].inc_deg);
    const double d_azi = ang_diff_deg(csv.num(n, "azi_deg"), want[n].azi_deg);
    const double d_tf = ang_diff_deg(csv.num(n, "tf_deg"), want[n].tf_deg);
    EXPECT_LT(d_inc, 1e-5) << label << " frame " << n;
    EXPECT_LT(d_azi, 1e-5) << label << " frame " << n;
    EXPECT_LT(d_tf, 1e-5) << label << " frame " << n;
    max_dev = std::max({max_dev, d_inc, d_azi, d_tf});

    // First order: gx read at t, gy at t + pos_gy·slot, the body turned by μ in between.
    const double phi = mo.phi_rad(t_gx);
    const double mu = mo.phi_rad(t_gx + pos_gy * kSlot) - phi;
    const double tf_err = wrap180(csv.num(n, "tf_deg") - phi * kR2D);
    const double tf_formula = mu * std::cos(phi) * std::cos(phi) * kR2D;
    const double inc_err = csv.num(n, "inc_deg") - kInc;
    const double inc_formula = mu / 4 * std::sin(2 * kInc * kD2R) * std::sin(2 * phi) * kR2D;
    ss_tf += tf_err * tf_err;
    ss_tf_formula += tf_formula * tf_formula;
    ss_inc += inc_err * inc_err;
    ss_inc_formula += inc_formula * inc_formula;
  }
  const double N = static_cast<double>(kFrames);
  const double rms_tf = std::sqrt(ss_tf / N), rms_tf_f = std::sqrt(ss_tf_formula / N);
  const double rms_inc = std::sqrt(ss_inc / N), rms_inc_f = std::sqrt(ss_inc_formula / N);
  std::printf("[A.2] %-26s variant %d: max |mwd-sim - model| %.2e deg; RMS toolface error %.6f deg (formula "
              "mu*cos^2(phi) %.6f deg, rel. diff %+.3f%%); RMS inclination error %.6f deg (formula "
              "(mu/4)*sin(2theta)*sin(2phi) %.6f deg, rel. diff %+.3f%%)\n",
              label.c_str(), variant, max_dev, rms_tf, rms_tf_f, 100 * (rms_tf / rms_tf_f - 1), rms_inc, rms_inc_f,
              100 * (rms_inc / rms_inc_f - 1));
  std::fflush(stdout);
  EXPECT_GT(rms_tf_f, 0.01) << label;  // the dynamic error is there to be measured
  EXPECT_GT(rms_inc_f, 0.002) << label;
  EXPECT_NEAR(rms_tf / rms_tf_f, 1.0, 0.03) << label;
  EXPECT_NEAR(rms_inc / rms_inc_f, 1.0, 0.03) << label;
  if (rms_tf_formula_out) *rms_tf_formula_out = rms_tf_f;
}

}  // namespace

TEST(RunModel, SineTorsionMatchesTheAnalyticModelAndTheFirstOrderFormulas) {
  Motion mo;  // f = 2 Hz, A = 30°, φ0 = 0
  for (int v = 1; v <= 4; ++v) {
    SCOPED_TRACE("variant " + std::to_string(v));
    check_against_model("sine 2 Hz 30 deg", "--profile sine --freq-hz 2 --amp-deg 30 --phi0-deg 0", mo, v);
  }
}

TEST(RunModel, RotationMatchesTheAnalyticModelAndTheFirstOrderFormulas) {
  Motion mo;
  mo.rotate = true;
  mo.rps = 1;
  for (int v = 1; v <= 4; ++v) {
    SCOPED_TRACE("variant " + std::to_string(v));
    double rms_formula = 0;
    check_against_model("rotate 1 rev/s", "--profile rotate --rps 1 --phi0-deg 0", mo, v, &rms_formula);
    if (v == 1) {
      // μ = 360°·1 rev/s·1 ms = 0.36°; RMS of μ·cos²φ over whole turns = μ·sqrt(3/8).
      std::printf("[A.2] rotate 1 rev/s variant 1: mu = 0.36 deg, mu*sqrt(3/8) = %.6f deg\n", 0.36 * std::sqrt(3.0 / 8.0));
      EXPECT_NEAR(rms_formula, 0.36 * std::sqrt(3.0 / 8.0), 1e-4);
      EXPECT_NEAR(rms_formula, 0.2205, 1e-4);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// A.3 Faults: each raises its own flag, on the frames of its window and nowhere else.

namespace {

constexpr std::int64_t kSlotNs = 1'000'000;
constexpr std::int64_t kFrameNs = 8 * kSlotNs;  // variant 1
constexpr std::size_t kFaultFrames = 250;       // 2 s

const char* const kFaultFlagNames[] = {"STUCK", "MISSING", "SATURATED", "SPIKE", "LATE", "BROWNOUT", "TEMP_RANGE"};

/// Instant (ns) of channel `ch` in frame n, variant 1.
std::int64_t inst_ns(std::size_t n, const std::string& ch) {
  return static_cast<std::int64_t>(n) * kFrameNs + position(kOrder[0], ch) * kSlotNs;
}

bool in_window(std::int64_t t_ns, double t0_s, double t1_s) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  return t >= t0_s && t < t1_s;
}

struct FaultRun {
  Csv csv;
  Counters counters;
};

FaultRun fault_run(const std::string& args, std::size_t frames = kFaultFrames) {
  FaultRun fr;
  const std::string F = path("a3_frames.csv");
  const RunResult r = sim_run("--profile static --frames " + std::to_string(frames) + " " + args +
                          " --frames-out " + F + " --format summary");
  EXPECT_EQ(r.exit_code, 0) << args << ": " << r.err;
  fr.csv = parse_csv(read_file(F));
  EXPECT_EQ(fr.csv.rows.size(), frames) << args;
  fr.counters = parse_counters(r.out);
  EXPECT_TRUE(fr.counters.found) << args << ": no sampler counters in the summary:\n" << r.out;
  return fr;
}

/// The flag (name column and decimal bit agree) on exactly the frames `want(n)` says.
template <class Want>
void expect_flag_exactly(const Csv& csv, const char* name, std::uint32_t bit, Want want, const std::string& what) {
  std::size_t flagged = 0;
  for (std::size_t n = 0; n < csv.rows.size(); ++n) {
    const bool by_name = has_flag(csv, n, name);
    EXPECT_EQ(by_name, (flags_of(csv, n) & bit) != 0) << what << " frame " << n;
    EXPECT_EQ(by_name, want(n)) << what << ": frame " << n << " (t " << csv.str(n, "t_s") << ") flags "
                                << csv.str(n, "flag_names");
    flagged += by_name;
  }
  EXPECT_GT(flagged, 0u) << what << ": the flag never appeared";
}

}  // namespace

TEST(RunFaults, CleanStaticRunRaisesNoFaultFlagAndNoCounter) {
  const FaultRun fr = fault_run("", 1000);
  ASSERT_EQ(fr.csv.rows.size(), 1000u);
  for (std::size_t n = 0; n < fr.csv.rows.size(); ++n)
    for (const char* name : kFaultFlagNames) EXPECT_FALSE(has_flag(fr.csv, n, name)) << "frame " << n << " " << name;
  EXPECT_EQ(fr.counters.late, 0u);
  EXPECT_EQ(fr.counters.dropped, 0u);
  EXPECT_EQ(fr.counters.saturated, 0u);
  EXPECT_EQ(fr.counters.overruns, 0u);
  EXPECT_EQ(fr.counters.conversions, 8000u);
}

TEST(RunFaults, StuckChannelIsFlaggedStuckInsideItsWindowOnly) {
  const FaultRun fr = fault_run("--fault stuck:gy:0.5:1.0");
  // The converter holds gy's last good code; stuck after 16 identical codes (host board): from about
  // the 16th frame of the window (a frame or two earlier when the noisy codes just before the window
  // happen to equal the held one) to its end. After the window the code moves again: no STUCK once
  // past the window by a few frames (noise may repeat the held code once or twice).
  const double kMargin = 5 * 0.008;
  std::size_t first_in = 0, first_flagged = 0;
  bool found_in = false, found_flag = false;
  for (std::size_t n = 0; n < fr.csv.rows.size(); ++n) {
    const std::int64_t t = inst_ns(n, "gy");
    const bool in = in_window(t, 0.5, 1.0);
    if (in && !found_in) first_in = n, found_in = true;
    const bool st = has_flag(fr.csv, n, "STUCK");
    if (st && !found_flag) first_flagged = n, found_flag = true;
    if (!in_window(t, 0.5, 1.0 + kMargin)) {
      EXPECT_FALSE(st) << "frame " << n << " (t " << fr.csv.str(n, "t_s") << ") well outside the window";
    }
    if (in && found_flag) {
      EXPECT_TRUE(st) << "frame " << n << ": STUCK must persist to the end of the window";
    }
    EXPECT_EQ(st, (flags_of(fr.csv, n) & mwd::algo::kFlagStuck) != 0);
  }
  ASSERT_TRUE(found_flag);
  EXPECT_GE(first_flagged, first_in + 10);
  EXPECT_LE(first_flagged, first_in + 15);
  EXPECT_EQ(fr.counters.late + fr.counters.dropped + fr.counters.saturated, 0u);
}

TEST(RunFaults, DroppedConversionsAreMissingAndCounted) {
  const FaultRun fr = fault_run("--fault drop:mx:0.5:0.6");
  std::size_t expect_dropped = 0;
  for (std::size_t n = 0; n < kFaultFrames; ++n) expect_dropped += in_window(inst_ns(n, "mx"), 0.5, 0.6);
  expect_flag_exactly(fr.csv, "MISSING", mwd::algo::kFlagMissing,
                      [](std::size_t n) { return in_window(inst_ns(n, "mx"), 0.5, 0.6); }, "drop:mx");
  EXPECT_EQ(fr.counters.dropped, expect_dropped);
  EXPECT_GT(fr.counters.dropped, 0u);
  EXPECT_EQ(fr.counters.late + fr.counters.saturated, 0u);
  EXPECT_EQ(fr.counters.conversions, kFaultFrames * 8 - expect_dropped);
}

TEST(RunFaults, SaturatedChannelIsFlaggedAndCounted) {
  const FaultRun fr = fault_run("--fault saturate:gz:0.5:0.6");
  std::size_t expect_sat = 0;
  for (std::size_t n = 0; n < kFaultFrames; ++n) expect_sat += in_window(inst_ns(n, "gz"), 0.5, 0.6);
  expect_flag_exactly(fr.csv, "SATURATED", mwd::algo::kFlagSaturated,
                      [](std::size_t n) { return in_window(inst_ns(n, "gz"), 0.5, 0.6); }, "saturate:gz");
  EXPECT_EQ(fr.counters.saturated, expect_sat);
  EXPECT_GT(fr.counters.saturated, 0u);
  EXPECT_EQ(fr.counters.late + fr.counters.dropped, 0u);
}

TEST(RunFaults, SpikeIsFlaggedOnItsOneFrame) {
  const FaultRun fr = fault_run("--fault spike:my:0.5");
  // The first my conversion at t >= 0.5 s gets the spike; only that frame.
  std::size_t spike_frame = kFaultFrames;
  for (std::size_t n = 0; n < kFaultFrames && spike_frame == kFaultFrames; ++n)
    if (in_window(inst_ns(n, "my"), 0.5, 1e30)) spike_frame = n;
  ASSERT_LT(spike_frame, kFaultFrames);
  expect_flag_exactly(fr.csv, "SPIKE", mwd::algo::kFlagSpike, [&](std::size_t n) { return n == spike_frame; },
                      "spike:my");
  EXPECT_EQ(fr.counters.late + fr.counters.dropped + fr.counters.saturated, 0u);
}

TEST(RunFaults, LateConversionsAreFlaggedAndCounted) {
  const FaultRun fr = fault_run("--fault late:gx:0.5:0.6");
  std::size_t expect_late = 0;
  for (std::size_t n = 0; n < kFaultFrames; ++n) expect_late += in_window(inst_ns(n, "gx"), 0.5, 0.6);
  expect_flag_exactly(fr.csv, "LATE", mwd::algo::kFlagLate,
                      [](std::size_t n) { return in_window(inst_ns(n, "gx"), 0.5, 0.6); }, "late:gx");
  EXPECT_EQ(fr.counters.late, expect_late);
  EXPECT_GT(fr.counters.late, 0u);
  EXPECT_EQ(fr.counters.dropped + fr.counters.saturated, 0u);
  // A late conversion keeps its true instant (0.3 ms late); the schedule does not drift.
  for (std::size_t n = 0; n < kFaultFrames; ++n) {
    const double t = static_cast<double>(inst_ns(n, "gx")) * 1e-9;
    const double late = in_window(inst_ns(n, "gx"), 0.5, 0.6) ? 0.0003 : 0.0;
    EXPECT_NEAR(fr.csv.num(n, "t_s"), t + late, 1e-9) << "frame " << n;
  }
}

TEST(RunFaults, BrownoutIsFlaggedInsideItsWindowOnly) {
  const FaultRun fr = fault_run("--fault brownout:vsup:0.5:0.6");
  expect_flag_exactly(fr.csv, "BROWNOUT", mwd::algo::kFlagBrownout,
                      [](std::size_t n) { return in_window(inst_ns(n, "vsup"), 0.5, 0.6); }, "brownout:vsup");
  EXPECT_EQ(fr.counters.late + fr.counters.dropped + fr.counters.saturated, 0u);
}

TEST(RunFaults, TemperatureOutsideTheCalibratedRangeIsFlagged) {
  {
    const FaultRun fr = fault_run("--temp-c 190");
    expect_flag_exactly(fr.csv, "TEMP_RANGE", mwd::algo::kFlagTempRange, [](std::size_t) { return true; },
                        "temp 190");
  }
  {
    // 165 °C rising 10 °C/s: crosses the 175 °C top of the calibrated range at t = 1 s.
    const FaultRun fr = fault_run("--temp-c 165 --temp-rate-c-s 10");
    for (std::size_t n = 0; n < fr.csv.rows.size(); ++n) {
      const double t = fr.csv.num(n, "t_s");
      if (t < 0.9) {
        EXPECT_FALSE(has_flag(fr.csv, n, "TEMP_RANGE")) << "frame " << n;
      }
      if (t > 1.1) {
        EXPECT_TRUE(has_flag(fr.csv, n, "TEMP_RANGE")) << "frame " << n;
      }
    }
  }
  {
    // −25 °C: below the bottom of the range.
    const FaultRun fr = fault_run("--temp-c -25");
    expect_flag_exactly(fr.csv, "TEMP_RANGE", mwd::algo::kFlagTempRange, [](std::size_t) { return true; },
                        "temp -25");
  }
}

// ---------------------------------------------------------------------------------------------
// A.4 Calibration blobs.

TEST(RunCalibration, IntactBlobIsUsedAndEveryBadBlobIsRefusedGracefully) {
  const std::string B = path("blob.bin"), F0 = path("cal_lab.csv"), F = path("cal_frames.csv");
  const RunResult w = sim_run("--frames 200 --write-calib-blob " + B + " --frames-out " + F0 + " --format none");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const std::string blob = read_file(B);
  ASSERT_EQ(blob.size(), 300u);
  EXPECT_EQ(blob.substr(0, 4), "MWDC");

  // Intact: no UNCALIBRATED, and the very frames of the lab calibration (the same bytes booted).
  {
    const RunResult r = sim_run("--frames 200 --calib-blob " + B + " --frames-out " + F + " --format summary");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err.find("refused"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("calibration: blob ok"), std::string::npos) << r.out;
    const std::string text = read_file(F);
    const Csv csv = parse_csv(text);
    ASSERT_EQ(csv.rows.size(), 200u);
    for (std::size_t n = 0; n < csv.rows.size(); ++n) EXPECT_FALSE(has_flag(csv, n, "UNCALIBRATED")) << n;
    EXPECT_EQ(text, read_file(F0));
  }

  struct Bad {
    std::string name, bytes;
  };
  std::vector<Bad> bad;
  for (std::size_t at : {0u, 5u, 7u, 12u, 100u, 200u, 299u}) {
    std::string b = blob;
    b[at] = static_cast<char>(b[at] ^ 0xFF);
    bad.push_back({"byte " + std::to_string(at) + " flipped", b});
  }
  for (std::size_t len : {299u, 150u, 8u, 3u, 0u}) bad.push_back({"truncated to " + std::to_string(len), blob.substr(0, len)});
  std::mt19937 rng(42);
  for (std::size_t len : {300u, 1000u}) {
    std::string b;
    for (std::size_t i = 0; i < len; ++i) b.push_back(static_cast<char>(rng() & 0xFF));
    bad.push_back({"random " + std::to_string(len) + " bytes", b});
  }
  for (const Bad& c : bad) {
    const std::string P = write_file("bad_blob.bin", c.bytes);
    const RunResult r = sim_run("--frames 200 --calib-blob " + P + " --frames-out " + F + " --format summary");
    EXPECT_EQ(r.exit_code, 0) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("refused"), std::string::npos) << c.name << ": stderr '" << r.err << "'";
    const std::string text = read_file(F);
    const Csv csv = parse_csv(text);
    ASSERT_EQ(csv.rows.size(), 200u) << c.name;
    for (std::size_t n = 0; n < csv.rows.size(); ++n) {
      EXPECT_TRUE(has_flag(csv, n, "UNCALIBRATED")) << c.name << " frame " << n;
      EXPECT_NE(flags_of(csv, n) & mwd::algo::kFlagUncalibrated, 0u) << c.name << " frame " << n;
    }
    expect_no_nan(text, c.name);
    expect_no_nan(r.out, c.name + " (summary)");
  }
}

// ---------------------------------------------------------------------------------------------
// A.5 Reproducibility.

TEST(RunSeed, SameSeedSameSampleLogDifferentSeedDifferent) {
  const std::string S1 = path("seed1.csv"), S2 = path("seed2.csv"), S3 = path("seed3.csv");
  for (const auto& [file, seed] : {std::pair<std::string, int>{S1, 7}, {S2, 7}, {S3, 8}}) {
    const RunResult r = sim_run("--frames 300 --profile two_sine --seed " + std::to_string(seed) + " --samples " +
                            file + " --format none");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const std::string a = read_file(S1), b = read_file(S2), c = read_file(S3);
  ASSERT_EQ(count_lines(a), 300u * 8u + 1u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  ASSERT_EQ(count_lines(c), count_lines(a));
  // Same schedule, different noise and sensor errors: the instants agree, the values do not.
  const Csv ca = parse_csv(a), cc = parse_csv(c);
  std::size_t same_values = 0;
  for (std::size_t i = 0; i < ca.rows.size(); ++i) {
    EXPECT_EQ(ca.str(i, "t_s"), cc.str(i, "t_s"));
    same_values += ca.str(i, "value") == cc.str(i, "value");
  }
  EXPECT_LT(same_values, ca.rows.size() / 10);
}

// ---------------------------------------------------------------------------------------------
// A.6 The truth file.

namespace {

nlohmann::json read_json(const std::string& p) {
  return nlohmann::json::parse(read_file(p), nullptr, false);
}

double phi_from_truth_deg(const nlohmann::json& j, double t) {
  return j["phi0_deg"].get<double>() + j["amp_deg"].get<double>() * std::sin(2 * kPi * j["freq_hz"].get<double>() * t);
}

}  // namespace

TEST(RunTruth, TruthFileDescribesTheRunAndPredictsTheToolface) {
  const std::string J = path("truth.json"), F = path("truth_frames.csv");
  const std::vector<std::string> order = {"gy", "gz", "gx", "mx", "my", "mz", "vsup", "temp"};
  const RunResult r = sim_run("--ideal --profile sine --phi0-deg 40 --amp-deg 25 --freq-hz 1.5 --slot-s 0.002"
                          " --order gy,gz,gx,mx,my,mz,vsup,temp --frames 500 --truth " + J + " --frames-out " + F +
                          " --format none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = read_json(J);
  ASSERT_FALSE(j.is_discarded()) << read_file(J);
  for (const char* key : {"profile", "phi0_deg", "amp_deg", "freq_hz", "slot_s", "frame_period_s", "order"})
    ASSERT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["profile"], "sine");
  EXPECT_DOUBLE_EQ(j["phi0_deg"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["amp_deg"].get<double>(), 25.0);
  EXPECT_DOUBLE_EQ(j["freq_hz"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["slot_s"].get<double>(), 0.002);
  EXPECT_NEAR(j["frame_period_s"].get<double>(), 0.016, 1e-15);
  EXPECT_EQ(j["order"].get<std::vector<std::string>>(), order);

  // From the JSON alone: the gx instant of frame n and φ there; the frames' tf differs from it by the
  // skew error, whose first-order value is μ·cos²φ with μ = φ(t_gy) − φ(t_gx) (gy read 2 slots
  // BEFORE gx in this order), and never by more than |μ|.
  const Csv csv = parse_csv(read_file(F));
  ASSERT_EQ(csv.rows.size(), 500u);
  const auto jorder = j["order"].get<std::vector<std::string>>();
  const double slot = j["slot_s"].get<double>(), T = j["frame_period_s"].get<double>();
  const double k_gx = position(jorder, "gx"), k_gy = position(jorder, "gy");
  double max_err = 0, max_mu = 0;
  for (std::size_t n = 0; n < csv.rows.size(); ++n) {
    const double t_gx = static_cast<double>(n) * T + k_gx * slot;
    const double t_gy = static_cast<double>(n) * T + k_gy * slot;
    ASSERT_NEAR(csv.num(n, "t_s"), t_gx, 1e-9) << n;
    const double phi = phi_from_truth_deg(j, t_gx);
    const double mu = phi_from_truth_deg(j, t_gy) - phi;
    const double err = wrap180(csv.num(n, "tf_deg") - phi);
    const double c = std::cos(phi * kD2R);
    EXPECT_LE(std::fabs(err), std::fabs(mu) * 1.01 + 1e-5) << "frame " << n;
    EXPECT_NEAR(err, mu * c * c, 0.02 * std::fabs(mu) + 1e-5) << "frame " << n;
    max_err = std::max(max_err, std::fabs(err));
    max_mu = std::max(max_mu, std::fabs(mu));
  }
  EXPECT_GT(max_err, 0.5 * max_mu);  // the skew error is real, not zero
  EXPECT_GT(max_mu, 0.5);

  // Ideal and static: the truth's φ is the frames' tf exactly.
  for (const std::string& motion : {std::string("--profile sine --amp-deg 0 --phi0-deg 217.5"),
                                    std::string("--profile static --phi0-deg 33.25")}) {
    const RunResult rs = sim_run("--ideal " + motion + " --frames 100 --truth " + J + " --frames-out " + F +
                             " --format none");
    ASSERT_EQ(rs.exit_code, 0) << rs.err;
    const nlohmann::json js = read_json(J);
    ASSERT_FALSE(js.is_discarded());
    const Csv cs = parse_csv(read_file(F));
    ASSERT_EQ(cs.rows.size(), 100u);
    const double Ts = js["frame_period_s"].get<double>();
    for (std::size_t n = 0; n < cs.rows.size(); ++n) {
      const double t = static_cast<double>(n) * Ts;
      const double phi = js["profile"] == "static" ? js["phi0_deg"].get<double>() : phi_from_truth_deg(js, t);
      EXPECT_LT(ang_diff_deg(cs.num(n, "tf_deg"), phi), 1e-5) << motion << " frame " << n;
      EXPECT_NEAR(cs.num(n, "inc_deg"), js["inc_deg"].get<double>(), 1e-5) << motion;
      EXPECT_LT(ang_diff_deg(cs.num(n, "azi_deg"), js["azi_deg"].get<double>()), 1e-5) << motion;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// A.7 Options.

TEST(RunOptions, BadOptionsAreUsageErrors) {
  const std::string bad_json = write_file("bad_scenario.json", "{\"profile\": \"rotate\", \"rps\": 2,");
  const std::string unknown_key = write_file("unknown_scenario.json", "{\"profile\": \"rotate\", \"wobble\": 3}");
  const std::string wrong_type = write_file("wrong_type.json", "{\"rps\": \"fast\"}");
  const std::string F = path("opt_frames.csv");
  // A slot shorter than one ADC conversion (half of the host board's; 0.05 ms with a 0.1 ms conversion).
  char shorter_than_conversion[64];
  static_cast<void>(std::snprintf(shorter_than_conversion, sizeof shorter_than_conversion, "--slot-s %.9f",
                                  0.5e-9 * static_cast<double>(mwd::board::kHostBoard.conversion_ns)));  // fits
  const std::vector<std::string> cases = {
      "--variant 7",
      "--variant 0",
      "--order gx,gy",
      "--order gx,gx,gy,gz,mx,my,mz",
      "--order gx,gy,gz,mx,my,mz,qq",
      "--slot-s 0",
      "--slot-s -1",
      shorter_than_conversion,
      "--frames 0",
      "--inc-deg 200",
      "--inc-deg -1",
      "--profile wobble",
      "--fault melt:gx",
      "--fault stuck:qq",
      "--fault stuck",
      "--calib-blob /nonexistent/blob.bin",
      "--scenario " + bad_json,
      "--scenario " + unknown_key,
      "--scenario " + wrong_type,
      "--scenario /nonexistent/scenario.json",
  };
  for (const std::string& c : cases) {
    static_cast<void>(std::remove(F.c_str()));  // may not exist yet
    const std::string frames = c.find("--frames") == std::string::npos ? "--frames 10 " : "";
    const RunResult r = sim_run(frames + c + " --frames-out " + F);
    EXPECT_EQ(r.exit_code, 2) << c << "\nstdout: " << r.out << "\nstderr: " << r.err;
    EXPECT_FALSE(r.err.empty()) << c;
    EXPECT_EQ(parse_csv(read_file(F)).rows.size(), 0u) << c << ": frames written despite the error";
    EXPECT_EQ(r.out.find("sampler:"), std::string::npos) << c << ": ran despite the error";
  }
}

TEST(RunOptions, ScenarioFileIsHonouredAndExplicitFlagsOverrideIt) {
  const std::string S = write_file("scenario.json", "{\"profile\":\"rotate\",\"rps\":2,\"frames\":50}");
  const std::string F = path("scn_frames.csv");
  // 2 rev/s, 8 ms frames: the toolface advances 5.76° a frame (1 rev/s, the default, would be 2.88°;
  // the sine default would swing back and forth).
  auto check_rotation = [](const Csv& csv, const std::string& what) {
    for (std::size_t n = 1; n < csv.rows.size(); ++n) {
      const double step = wrap180(csv.num(n, "tf_deg") - csv.num(n - 1, "tf_deg"));
      EXPECT_NEAR(step, 5.76, 0.75) << what << " frame " << n;
    }
  };
  {
    const RunResult r = sim_run("--ideal --scenario " + S + " --frames-out " + F);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("profile rotate"), std::string::npos) << r.out;
    const Csv csv = parse_csv(read_file(F));
    EXPECT_EQ(csv.rows.size(), 50u);
    check_rotation(csv, "file");
  }
  {
    const RunResult r = sim_run("--ideal --scenario " + S + " --frames 20 --frames-out " + F);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Csv csv = parse_csv(read_file(F));
    EXPECT_EQ(csv.rows.size(), 20u);
    check_rotation(csv, "--frames 20");
  }
  {
    // A number from the file, overridden by its flag; the other keys of the file still apply.
    const std::string S2 = write_file("scenario2.json", "{\"profile\":\"rotate\",\"rps\":2,\"frames\":30,\"inc_deg\":30}");
    const RunResult r = sim_run("--ideal --scenario " + S2 + " --inc-deg 70 --frames-out " + F);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Csv csv = parse_csv(read_file(F));
    ASSERT_EQ(csv.rows.size(), 30u);
    for (std::size_t n = 0; n < csv.rows.size(); ++n) EXPECT_NEAR(csv.num(n, "inc_deg"), 70.0, 0.5) << n;
    check_rotation(csv, "--inc-deg 70");
    const RunResult r2 = sim_run("--ideal --scenario " + S2 + " --frames-out " + F);
    ASSERT_EQ(r2.exit_code, 0) << r2.err;
    const Csv csv2 = parse_csv(read_file(F));
    ASSERT_EQ(csv2.rows.size(), 30u);
    for (std::size_t n = 0; n < csv2.rows.size(); ++n) EXPECT_NEAR(csv2.num(n, "inc_deg"), 30.0, 0.5) << n;
  }
}
