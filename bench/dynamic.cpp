// mwd-bench dynamic: RMS and max errors of inclination, toolface and azimuth for every correction
// method × the four Table 1 variants × torsion profiles × slot times, noise-free and with
// ISCWSA-size noise, against `none` and against a simultaneous-sampling ADC on the same scenario.
#include "dynamic.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "mwd/sim/run.hpp"

namespace mwd::bench {

namespace {

struct Motion {
  std::string label;
  sim::Profile profile;
  double amp_deg, freq_hz, rps;
  double amp2_deg = 10, freq2_hz = 5.3;  ///< two_sine's second component
  /// The highest frequency in the motion (Hz) and, for stick-slip, its peak rate (rpm).
  double top_hz() const { return profile == sim::Profile::kTwoSine ? std::max(freq_hz, freq2_hz) : freq_hz; }
  double peak_rpm() const { return rps * 60.0 * 8.0 / 3.0; }
};

struct Case {
  Motion motion;
  int variant;
  double slot_s;
  bool noise;
};

struct Outcome {
  sim::ErrorStats e;
  bool ok = false;
};

const char* kMethods[] = {"none", "seed", "resample", "track", "smooth", "auto"};
constexpr int kNumMethods = 6;
constexpr int kAutoIndex = kNumMethods - 1;  // "auto" is last: the acceptance lines judge it

std::vector<Motion> motions(bool quick) {
  std::vector<Motion> m;
  const std::vector<double> freqs = quick ? std::vector<double>{0.5, 5} : std::vector<double>{0.5, 1, 2, 5};
  const std::vector<double> amps = quick ? std::vector<double>{30} : std::vector<double>{5, 30, 45};
  for (double f : freqs)
    for (double a : amps)
      m.push_back({"sine " + std::to_string(static_cast<int>(a)) + "deg " + std::to_string(f).substr(0, 3) + "Hz",
                   sim::Profile::kSine, a, f, 0});
  m.push_back({"two_sine 30deg 2Hz + 10deg 5.3Hz", sim::Profile::kTwoSine, 30, 2, 0});
  // The slow slots' ranges (5 ms: components <= 5 Hz; 10 ms: <= 2 Hz).
  m.push_back({"two_sine 30deg 2Hz + 10deg 5Hz", sim::Profile::kTwoSine, 30, 2, 0, 10, 5});
  m.push_back({"two_sine 30deg 1Hz + 10deg 2Hz", sim::Profile::kTwoSine, 30, 1, 0, 10, 2});
  for (double r : quick ? std::vector<double>{3} : std::vector<double>{0.5, 1, 3})
    m.push_back({"rotate " + std::to_string(r).substr(0, 3) + "rev/s", sim::Profile::kRotate, 0, 0, r});
  // stick-slip: peaks at 8/3 of the mean; 300 and 600 rpm peaks, 0.5 Hz.
  m.push_back({"stick_slip 300rpm peaks 0.5Hz", sim::Profile::kStickSlip, 0, 0.5, 300.0 / 60.0 * 3.0 / 8.0});
  m.push_back({"stick_slip 600rpm peaks 0.5Hz", sim::Profile::kStickSlip, 0, 0.5, 600.0 / 60.0 * 3.0 / 8.0});
  m.push_back({"static", sim::Profile::kStatic, 0, 0, 0});
  return m;
}

Outcome run_one(const Case& c, const char* method, bool simultaneous, std::uint64_t seed) {
  sim::RunConfig cfg;
  cfg.sc.profile = c.motion.profile;
  cfg.sc.amp_deg = c.motion.amp_deg;
  cfg.sc.freq_hz = c.motion.freq_hz;
  cfg.sc.rps = c.motion.rps;
  cfg.sc.amp2_deg = c.motion.amp2_deg;
  cfg.sc.freq2_hz = c.motion.freq2_hz;
  cfg.sc.phi0_deg = 17.0;
  cfg.sc.inc_deg = 45;
  cfg.sc.azi_deg = 120;
  cfg.sc.dip_deg = 60;
  cfg.sc.btotal_nT = 50000;
  cfg.sc.seed = seed;
  if (c.noise) {
    cfg.sc.sensor_errors = false;  // white noise alone, 16-bit ADC
    cfg.sc.noise_g = 1e-4;
    cfg.sc.noise_nT = 30;
  } else {
    cfg.sc.ideal = true;
  }
  cfg.seq = fw::kTable1[c.variant - 1];
  cfg.slot_s = c.slot_s;
  // At least 4 s of motion (two periods of the slowest torsion) and 300 frames.
  const double frame_s = c.slot_s * cfg.seq.count;
  cfg.frames = std::max<std::uint64_t>(300, static_cast<std::uint64_t>(std::ceil(4.0 / frame_s)));
  cfg.simultaneous = simultaneous;
  (void)fw::method_from_name(method, cfg.pipe.method);
  sim::RunResult rr;
  Outcome o;
  o.ok = sim::run_scenario(cfg, rr) == nullptr;
  o.e = rr.err;
  return o;
}

double ratio(double a, double b) { return b > 1e-12 ? a / b : (a > 1e-12 ? 1e9 : 1.0); }

/// The slow slots' acceptance range: at 5 ms sine <= 5 Hz at <= 45 deg, two_sine with both
/// components <= 5 Hz, rotate <= 3 rev/s, stick-slip peaks <= 600 rpm; at 10 ms the same with
/// 2 Hz and 300 rpm.
bool in_slow_range(const Motion& m, double slot_s) {
  if (slot_s < 0.0049) return false;
  const bool ten = slot_s > 0.0099;
  const double top_hz = ten ? 2.01 : 5.01;
  switch (m.profile) {
    case sim::Profile::kSine: return m.freq_hz <= top_hz && m.amp_deg <= 45.5;
    case sim::Profile::kTwoSine: return m.top_hz() <= top_hz;
    case sim::Profile::kRotate: return m.rps <= 3.01;
    case sim::Profile::kStickSlip: return m.peak_rpm() <= (ten ? 300.5 : 600.5);
    default: return true;
  }
}

}  // namespace

int dynamic_main(int argc, char** argv) {
  std::string out_json = "bench_dynamic.json";
  bool quick = false;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::uint64_t seed = 1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc) {
      out_json = argv[++i];
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--jobs" && i + 1 < argc) {
      jobs = static_cast<int>(std::clamp(std::strtol(argv[++i], nullptr, 10), 1L, 1024L));
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: mwd-bench dynamic [--json FILE] [--quick] [--jobs N] [--seed N]\n"
          "  Runs every method x Table 1 variant x profile x slot time, noise-free and with noise,\n"
          "  prints Markdown tables and writes all figures to FILE (default bench_dynamic.json).\n"
          "  Exit status 3 when an acceptance line of auto fails (2 usage error, 1 output not written).\n");
      return 0;
    } else {
      std::fprintf(stderr, "mwd-bench dynamic: unknown option '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  const std::vector<double> slots = quick ? std::vector<double>{0.001, 0.002, 0.005, 0.01} : std::vector<double>{0.0001, 0.0005, 0.001, 0.002, 0.005, 0.01};
  std::vector<Case> cases;
  for (bool noise : {false, true})
    for (const Motion& m : motions(quick))
      for (int v = 1; v <= 4; ++v)
        for (double s : slots) cases.push_back({m, v, s, noise});

  // Per case: every method, plus the simultaneous-sampling limit (method none, zero skew).
  std::vector<std::array<Outcome, kNumMethods + 1>> res(cases.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= cases.size()) return;
      for (int k = 0; k < kNumMethods; ++k) res[i][static_cast<std::size_t>(k)] = run_one(cases[i], kMethods[k], false, seed);
      res[i][kNumMethods] = run_one(cases[i], "none", true, seed);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(jobs));
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  nlohmann::json js;
  js["cases"] = nlohmann::json::array();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    nlohmann::json jc = {{"motion", c.motion.label}, {"variant", c.variant}, {"slot_s", c.slot_s}, {"noise", c.noise}};
    auto stats = [](const sim::ErrorStats& e) {
      return nlohmann::json{{"inc_rms_deg", e.inc.rms()}, {"inc_max_deg", e.inc.max_abs}, {"tf_rms_deg", e.tf.rms()},
                            {"tf_max_deg", e.tf.max_abs}, {"azi_rms_deg", e.azi.rms()}, {"azi_max_deg", e.azi.max_abs},
                            {"frames", e.frames}, {"excluded", e.excluded}, {"non_finite", e.non_finite}};
    };
    jc["simultaneous"] = stats(res[i][kNumMethods].e);
    for (int k = 0; k < kNumMethods; ++k) {
      const auto& e = res[i][static_cast<std::size_t>(k)].e;
      nlohmann::json jm = stats(e);
      const auto& none = res[i][0].e;
      const auto& sim = res[i][kNumMethods].e;
      jm["ratio_to_none"] = {{"inc", ratio(e.inc.rms(), none.inc.rms())}, {"tf", ratio(e.tf.rms(), none.tf.rms())},
                             {"azi", ratio(e.azi.rms(), none.azi.rms())}};
      jm["ratio_to_simultaneous"] = {{"inc", ratio(e.inc.rms(), sim.inc.rms())}, {"tf", ratio(e.tf.rms(), sim.tf.rms())},
                                     {"azi", ratio(e.azi.rms(), sim.azi.rms())}};
      jc[kMethods[k]] = jm;
    }
    js["cases"].push_back(jc);
  }

  // --- Markdown summaries ---
  // 1. Noise-free, slots <= 2 ms: worst case over variants and slots, per motion and method.
  std::printf("## Noise-free (ideal sensors), slots 0.1-2 ms, all four variants: worst case per motion\n\n");
  std::printf("Cells: RMS toolface / azimuth error as %% of `none` (lower is better; 2%% = a 98%% cut); last column: auto's\n"
              "worst RMS inclination error as a fraction of none's.\n\n");
  std::printf("| motion | none RMS tf / azi (deg) |");
  for (int k = 1; k < kNumMethods; ++k) std::printf(" %s tf / azi %% |", kMethods[k]);
  std::printf(" auto inc / none |\n|---|---:|");
  for (int k = 1; k < kNumMethods; ++k) std::printf("---:|");
  std::printf("---:|\n");
  bool pass_cut = true, pass_inc = true, pass_nan = true, pass_static = true, pass_noise = true;
  std::vector<std::string> fails;
  for (const Motion& m : motions(quick)) {
    double none_tf = 0, none_azi = 0;
    std::array<double, kNumMethods> wtf{}, wazi{}, winc{};
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      if (c.noise || c.motion.label != m.label || c.slot_s > 0.00201) continue;
      const auto& none = res[i][0].e;
      none_tf = std::max(none_tf, none.tf.rms());
      none_azi = std::max(none_azi, none.azi.rms());
      for (int k = 1; k < kNumMethods; ++k) {
        const auto& e = res[i][static_cast<std::size_t>(k)].e;
        const auto ks = static_cast<std::size_t>(k);
        wtf[ks] = std::max(wtf[ks], ratio(e.tf.rms(), none.tf.rms()));
        wazi[ks] = std::max(wazi[ks], ratio(e.azi.rms(), none.azi.rms()));
        winc[ks] = std::max(winc[ks], ratio(e.inc.rms(), none.inc.rms() + 1e-9));
        if (e.non_finite) pass_nan = false;
        if (k == kAutoIndex && m.profile != sim::Profile::kStatic) {
          const bool accept_motion = !(m.profile == sim::Profile::kSine && (m.amp_deg > 30.5 || m.freq_hz > 5.01));
          if (accept_motion && (ratio(e.tf.rms(), none.tf.rms()) > 0.02 || ratio(e.azi.rms(), none.azi.rms()) > 0.02)) {
            pass_cut = false;
            fails.push_back(m.label + " v" + std::to_string(c.variant) + " slot " + std::to_string(c.slot_s));
          }
          if (e.inc.rms() > none.inc.rms() * 1.0000001 + 1e-9) pass_inc = false;
        }
        if (k == kAutoIndex && m.profile == sim::Profile::kStatic &&
            (std::fabs(e.tf.rms() - none.tf.rms()) > 0.01 || std::fabs(e.azi.rms() - none.azi.rms()) > 0.01 ||
             std::fabs(e.inc.rms() - none.inc.rms()) > 0.01 || e.tf.max_abs > none.tf.max_abs + 0.01))
          pass_static = false;
      }
    }
    std::printf("| %s | %.3f / %.3f |", m.label.c_str(), none_tf, none_azi);
    for (int k = 1; k < kNumMethods; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      std::printf(" %.2f / %.2f |", 100 * wtf[ks], 100 * wazi[ks]);
    }
    std::printf(" %.3f |\n", winc[static_cast<std::size_t>(kAutoIndex)]);
  }

  // 2. With noise: ratio to the simultaneous-sampling limit, worst over variants and slots <= 2 ms.
  std::printf("\n## With noise (1e-4 g, 30 nT per conversion, 16-bit ADC), slots 0.1-2 ms: RMS / simultaneous-sampling RMS, worst case\n\n");
  std::printf("Cells: RMS inclination / toolface / azimuth error as a multiple of the simultaneous-sampling ADC's on\n"
              "the same scenario (1.00 = the physical limit).\n\n");
  std::printf("| motion | simultaneous RMS inc / tf / azi (deg) |");
  for (int k = 0; k < kNumMethods; ++k) std::printf(" %s |", kMethods[k]);
  std::printf("\n|---|---:|");
  for (int k = 0; k < kNumMethods; ++k) std::printf("---:|");
  std::printf("\n");
  for (const Motion& m : motions(quick)) {
    std::array<double, kNumMethods> winc{}, wtf{}, wazi{};
    double stf = 0, sazi = 0, sinc = 0;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      if (!c.noise || c.motion.label != m.label || c.slot_s > 0.00201) continue;
      const auto& sim = res[i][kNumMethods].e;
      stf = std::max(stf, sim.tf.rms());
      sazi = std::max(sazi, sim.azi.rms());
      sinc = std::max(sinc, sim.inc.rms());
      for (int k = 0; k < kNumMethods; ++k) {
        const auto ks = static_cast<std::size_t>(k);
        const auto& e = res[i][ks].e;
        winc[ks] = std::max(winc[ks], ratio(e.inc.rms(), sim.inc.rms()));
        wtf[ks] = std::max(wtf[ks], ratio(e.tf.rms(), sim.tf.rms()));
        wazi[ks] = std::max(wazi[ks], ratio(e.azi.rms(), sim.azi.rms()));
        if (e.non_finite) pass_nan = false;
      }
      const auto& a = res[i][kAutoIndex].e;
      const auto& nn = res[i][0].e;
      if (m.profile == sim::Profile::kStatic &&
          (std::fabs(a.tf.rms() - nn.tf.rms()) > 0.01 || std::fabs(a.azi.rms() - nn.azi.rms()) > 0.01 ||
           std::fabs(a.inc.rms() - nn.inc.rms()) > 0.01))
        pass_static = false;
      if (ratio(a.inc.rms(), sim.inc.rms()) > 1.1 || ratio(a.tf.rms(), sim.tf.rms()) > 1.1 ||
          ratio(a.azi.rms(), sim.azi.rms()) > 1.1) {
        pass_noise = false;
        fails.push_back("noise " + m.label + " v" + std::to_string(c.variant) + " slot " + std::to_string(c.slot_s));
      }
    }
    std::printf("| %s | %.4f / %.4f / %.4f |", m.label.c_str(), sinc, stf, sazi);
    for (int k = 0; k < kNumMethods; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      std::printf(" %.2f / %.2f / %.2f |", winc[ks], wtf[ks], wazi[ks]);
    }
    std::printf("\n");
  }

  // 3. The thesis' method next to its claim: median cut of the RMS errors.
  auto median_cut = [&](int k, bool noise, int which) {
    std::vector<double> v;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (cases[i].noise != noise || cases[i].motion.profile == sim::Profile::kStatic) continue;
      const auto& e = res[i][static_cast<std::size_t>(k)].e;
      const auto& n = res[i][0].e;
      const double r = which == 0 ? ratio(e.inc.rms(), n.inc.rms()) : which == 1 ? ratio(e.tf.rms(), n.tf.rms()) : ratio(e.azi.rms(), n.azi.rms());
      v.push_back(100.0 * (1.0 - r));
    }
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  std::printf("\n## Median reduction of RMS error against `none`, all dynamic cases, slots 0.1-10 ms (thesis claims 10-15%% for its method)\n\n");
  std::printf("| method | noise-free inc | noise-free tf | noise-free azi | noisy inc | noisy tf | noisy azi |\n|---|---:|---:|---:|---:|---:|---:|\n");
  for (int k = 1; k < kNumMethods; ++k)
    std::printf("| %s | %.1f%% | %.1f%% | %.1f%% | %.1f%% | %.1f%% | %.1f%% |\n", kMethods[k], median_cut(k, false, 0),
                median_cut(k, false, 1), median_cut(k, false, 2), median_cut(k, true, 0), median_cut(k, true, 1),
                median_cut(k, true, 2));

  // 4. Slow converters (5 and 10 ms slots) over their acceptance range: noise-free cut against
  // none, and with noise the ratio to the simultaneous-sampling ADC.
  bool pass_slow_cut = true, pass_slow_noise = true, pass_slow_tf = true;
  std::vector<std::string> open_cases;
  std::printf("\n## Slow converters, slots 5 and 10 ms, all four variants: worst case per motion in range\n\n");
  std::printf("Cells: noise-free RMS tf / azi as %% of `none`; with noise RMS inc / tf / azi as a multiple of the\n"
              "simultaneous-sampling ADC's. Ranges: 5 ms sine <= 5 Hz at <= 45 deg, two_sine <= 5 Hz, rotate <= 3 rev/s,\n"
              "stick-slip peaks <= 600 rpm; 10 ms the same at 2 Hz and 300 rpm (a dash: out of range).\n\n");
  std::printf("| motion | slot | track noise-free | smooth noise-free | auto noise-free | track noisy | smooth noisy | auto noisy |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  const int kTrackIndex = 3, kSmoothIndex = 4;
  for (const Motion& m : motions(quick))
    for (double slot : {0.005, 0.01}) {
      if (!in_slow_range(m, slot)) continue;
      std::array<double, kNumMethods> ftf{}, fazi{}, ninc{}, ntf{}, nazi{};
      bool any = false;
      for (std::size_t i = 0; i < cases.size(); ++i) {
        const Case& c = cases[i];
        if (c.motion.label != m.label || std::fabs(c.slot_s - slot) > 1e-6) continue;
        any = true;
        const auto& none = res[i][0].e;
        const auto& sim = res[i][kNumMethods].e;
        for (int k = 0; k < kNumMethods; ++k) {
          const auto ks = static_cast<std::size_t>(k);
          const auto& e = res[i][ks].e;
          if (e.non_finite) pass_nan = false;
          if (!c.noise) {
            if (m.profile == sim::Profile::kStatic) continue;
            ftf[ks] = std::max(ftf[ks], ratio(e.tf.rms(), none.tf.rms()));
            fazi[ks] = std::max(fazi[ks], ratio(e.azi.rms(), none.azi.rms()));
          } else {
            ninc[ks] = std::max(ninc[ks], ratio(e.inc.rms(), sim.inc.rms()));
            ntf[ks] = std::max(ntf[ks], ratio(e.tf.rms(), sim.tf.rms()));
            nazi[ks] = std::max(nazi[ks], ratio(e.azi.rms(), sim.azi.rms()));
          }
        }
        const auto& a = res[i][kAutoIndex].e;
        const std::string where = m.label + " v" + std::to_string(c.variant) + " slot " + std::to_string(c.slot_s);
        if (!c.noise && m.profile != sim::Profile::kStatic &&
            (ratio(a.tf.rms(), none.tf.rms()) > 0.02 || ratio(a.azi.rms(), none.azi.rms()) > 0.02)) {
          pass_slow_cut = false;
          fails.push_back("slow " + where);
        }
        if (c.noise && (ratio(a.inc.rms(), sim.inc.rms()) > 1.1 || ratio(a.azi.rms(), sim.azi.rms()) > 1.1)) {
          pass_slow_noise = false;
          fails.push_back("slow noise inc/azi " + where);
        }
        if (c.noise && ratio(a.tf.rms(), sim.tf.rms()) > 1.5) {
          pass_slow_tf = false;
          open_cases.push_back("slow noise tf " + where + " (" + std::to_string(ratio(a.tf.rms(), sim.tf.rms())).substr(0, 4) + "x)");
        }
      }
      if (!any) continue;
      std::printf("| %s | %g ms |", m.label.c_str(), slot * 1e3);
      for (int k : {kTrackIndex, kSmoothIndex, kAutoIndex}) {
        const auto ks = static_cast<std::size_t>(k);
        if (m.profile == sim::Profile::kStatic)
          std::printf(" - |");
        else
          std::printf(" %.2f / %.2f |", 100 * ftf[ks], 100 * fazi[ks]);
      }
      for (int k : {kTrackIndex, kSmoothIndex, kAutoIndex}) {
        const auto ks = static_cast<std::size_t>(k);
        std::printf(" %.2f / %.2f / %.2f |", ninc[ks], ntf[ks], nazi[ks]);
      }
      std::printf("\n");
    }

  std::printf("\n## Acceptance (auto)\n\n");
  std::printf("- noise-free, >= 98%% cut of RMS tf and azi (sine <= 5 Hz at <= 30 deg, two_sine, rotate <= 3 rev/s, stick_slip; slots <= 2 ms; all variants): %s\n", pass_cut ? "PASS" : "FAIL");
  std::printf("- inclination never worse than none (noise-free): %s\n", pass_inc ? "PASS" : "FAIL");
  std::printf("- with noise, RMS inc/tf/azi <= 1.1 x simultaneous sampling (slots <= 2 ms): %s\n", pass_noise ? "PASS" : "FAIL");
  std::printf("- static scenario changed by <= 0.01 deg (RMS, noise-free and noisy): %s\n", pass_static ? "PASS" : "FAIL");
  std::printf("- slow slots (5 and 10 ms, in range), noise-free, >= 98%% cut of RMS tf and azi: %s\n", pass_slow_cut ? "PASS" : "FAIL");
  std::printf("- slow slots (5 and 10 ms, in range), with noise, RMS inc and azi <= 1.1 x simultaneous sampling: %s\n",
              pass_slow_noise ? "PASS" : "FAIL");
  // Not yet met everywhere (docs/performance.md): printed, not part of the exit status.
  std::printf("- (open) slow slots, with noise, RMS tf <= 1.5 x simultaneous sampling: %s\n", pass_slow_tf ? "PASS" : "FAIL");
  for (std::size_t i = 0; i < open_cases.size() && i < 20; ++i) std::printf("  - open: %s\n", open_cases[i].c_str());
  std::printf("- no non-finite frame: %s\n", pass_nan ? "PASS" : "FAIL");
  for (std::size_t i = 0; i < fails.size() && i < 40; ++i) std::printf("  - failing: %s\n", fails[i].c_str());
  js["acceptance"] = {{"cut_98", pass_cut}, {"inc_not_worse", pass_inc}, {"noise_1p1", pass_noise}, {"static", pass_static}, {"no_nan", pass_nan},
                     {"slow_cut_98", pass_slow_cut}, {"slow_noise_inc_azi", pass_slow_noise},
                     {"slow_noise_tf_open", pass_slow_tf}};
  if (std::FILE* f = std::fopen(out_json.c_str(), "w")) {
    const std::string t = js.dump(1);
    const bool written = std::fputs(t.c_str(), f) >= 0;
    if (std::fclose(f) != 0 || !written) {
      std::fprintf(stderr, "mwd-bench: cannot write %s\n", out_json.c_str());
      return 1;
    }
    std::printf("\nall figures: %s (%zu cases x %d methods + simultaneous)\n", out_json.c_str(), cases.size(), kNumMethods);
  }
  // A failed acceptance line is a failed run (ctest bench_dynamic_acceptance relies on it).
  return pass_cut && pass_inc && pass_noise && pass_static && pass_nan && pass_slow_cut && pass_slow_noise ? 0 : 3;
}

}  // namespace mwd::bench
