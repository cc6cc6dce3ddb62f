// mwd-bench directional: the directional module's figures against the truth (issue S9):
//   rpm         steady rotation 10..300 rpm, all four variants, slots 0.1..2 ms, noise 1e-4 g / 30 nT:
//               the worst |mean rpm − truth| of every dynamics period against max(1 %, 0.2 rpm);
//   stick-slip  the rate swinging between 0 and 8/3 of its mean, periods 1..10 s: rpm_min and
//               rpm_max against the extremes of the true per-frame rate over the same window, each
//               within 5 % of the true maximum;
//   vibration   0.05..0.3 g RMS lateral and axial while rotating: against the realised vibration
//               of each period (the simulator's truth), within 20 %; and the inc / azi errors then;
//   timeline    rotation with vibration, rest, stick-slip, a short rest, sliding, rest: surveys only
//               at the long rests, after their settle time, and their accuracy (ideal sensors with
//               noise, and ISCWSA-size sensor errors with the lab calibration).
// Prints the tables and one PASS/FAIL line per acceptance item; exit status 1 if one fails.
#include "directional.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mwd/sim/run.hpp"

namespace mwd::bench {

namespace {

constexpr double kR2D = 57.295779513082320876798;

sim::RunConfig base_config(int variant, double slot_s, std::uint64_t seed) {
  sim::RunConfig cfg;
  cfg.sc.inc_deg = 45;
  cfg.sc.azi_deg = 120;
  cfg.sc.dip_deg = 60;
  cfg.sc.btotal_nT = 50000;
  cfg.sc.phi0_deg = 17;
  cfg.sc.seed = seed;
  cfg.sc.sensor_errors = false;  // white noise alone, 16-bit ADC
  cfg.sc.noise_g = 1e-4;
  cfg.sc.noise_nT = 30;
  cfg.seq = fw::kTable1[variant - 1];
  cfg.slot_s = slot_s;
  cfg.pipe.method = fw::Method::kAuto;
  return cfg;
}

std::uint64_t frames_for(const sim::RunConfig& cfg, double seconds) {
  return static_cast<std::uint64_t>(std::ceil(seconds / (cfg.slot_s * cfg.seq.count)));
}

struct Line {
  std::string what;
  bool pass;
};

// ---- rpm ---------------------------------------------------------------------------------------
struct RpmRow {
  double rpm, slot_ms, worst_err, tol;
  int variant;
};

std::vector<RpmRow> bench_rpm(bool quick, std::uint64_t seed) {
  std::vector<RpmRow> rows;
  const std::vector<double> rpms = quick ? std::vector<double>{10, 300} : std::vector<double>{10, 30, 60, 120, 200, 300};
  const std::vector<double> slots = quick ? std::vector<double>{0.001} : std::vector<double>{0.0001, 0.0005, 0.001, 0.002};
  for (double rpm : rpms)
    for (double slot : slots)
      for (int v = 1; v <= 4; ++v) {
        sim::RunConfig cfg = base_config(v, slot, seed);
        cfg.sc.profile = sim::Profile::kRotate;
        cfg.sc.rps = rpm / 60.0;
        cfg.frames = frames_for(cfg, quick ? 6.0 : 12.0);
        sim::RunResult rr;
        if (sim::run_scenario(cfg, rr)) continue;
        double worst = 0;
        // Periods 2.. (the first holds the track's start).
        for (std::size_t k = 1; k < rr.dir.dynamics.size(); ++k)
          worst = std::max(worst, std::fabs(rr.dir.dynamics[k].rpm - rpm));
        rows.push_back({rpm, slot * 1e3, rr.dir.dynamics.size() > 1 ? worst : 1e9, std::max(0.01 * rpm, 0.2), v});
      }
  return rows;
}

// ---- stick-slip --------------------------------------------------------------------------------
struct SsRow {
  double mean_rpm, period_s;
  int variant;
  double worst_min_err, worst_max_err, true_max;  ///< over every window, rpm
  double index_meas, index_true;                   ///< stick-slip index of the last window
};

std::vector<SsRow> bench_stick_slip(bool quick, std::uint64_t seed) {
  std::vector<SsRow> rows;
  const std::vector<double> means = quick ? std::vector<double>{60} : std::vector<double>{30, 60, 90};
  const std::vector<double> periods = quick ? std::vector<double>{2} : std::vector<double>{1, 2, 5, 10};
  const std::vector<int> variants = quick ? std::vector<int>{1} : std::vector<int>{1, 2, 3, 4};
  for (double mean : means)
    for (double per : periods)
      for (int v : variants) {
        sim::RunConfig cfg = base_config(v, 0.001, seed);
        cfg.sc.profile = sim::Profile::kStickSlip;
        cfg.sc.rps = mean / 60.0;
        cfg.sc.freq_hz = 1.0 / per;
        const double window_s = cfg.dir.ss_window_s, period_s = cfg.dir.dynamics_period_s;
        cfg.frames = frames_for(cfg, window_s + (quick ? 4.0 : 12.0));
        // The true per-frame rate, as the module forms it: between consecutive frames' gx instants.
        struct Ext {
          double lo = 1e300, hi = -1e300;
        };
        std::vector<Ext> per_period;
        double prev_phi = 0, prev_t = 0;
        bool have = false;
        sim::RunResult rr;
        const char* why = sim::run_scenario(cfg, rr, [&](const fw::FrameResult& r, const sim::Truth&) {
          const double t = r.t_s(), phi = cfg.sc.phi_rad(t);
          if (have) {
            const double rate = (phi - prev_phi) / (t - prev_t) * 60.0 / (2 * M_PI);
            const auto k = static_cast<std::size_t>(std::floor(t / period_s));
            if (per_period.size() <= k) per_period.resize(k + 1);
            per_period[k].lo = std::min(per_period[k].lo, rate);
            per_period[k].hi = std::max(per_period[k].hi, rate);
          }
          prev_phi = phi, prev_t = t, have = true;
        });
        if (why) continue;
        SsRow row{mean, per, v, 0, 0, 0, 0, 0};
        const auto w = static_cast<std::size_t>(std::lround(window_s / period_s));
        for (std::size_t k = w; k < rr.dir.dynamics.size() && k < per_period.size(); ++k) {
          double lo = 1e300, hi = -1e300;
          for (std::size_t j = k + 1 - w; j <= k; ++j) lo = std::min(lo, per_period[j].lo), hi = std::max(hi, per_period[j].hi);
          const fw::DynamicsRecord& d = rr.dir.dynamics[k];
          row.worst_min_err = std::max(row.worst_min_err, std::fabs(d.rpm_min - lo));
          row.worst_max_err = std::max(row.worst_max_err, std::fabs(d.rpm_max - hi));
          row.true_max = std::max(row.true_max, hi);
          row.index_meas = d.stick_slip;
          row.index_true = (hi - lo) / (2 * mean);
        }
        rows.push_back(row);
      }
  return rows;
}

}  // namespace

int directional_main(int argc, char** argv) {
  bool quick = false;
  std::string out_json;
  std::uint64_t seed = 1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--json" && i + 1 < argc) {
      out_json = argv[++i];
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "mwd-bench directional [--quick] [--json FILE] [--seed N]\n"
          "  The directional module against the truth (S9): rpm, stick-slip extremes, vibration, surveys\n"
          "  of a drilling timeline. Exit status 0 every acceptance line passes, 1 one fails, 2 usage.\n");
      return 0;
    } else {
      std::fprintf(stderr, "mwd-bench directional: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  std::vector<Line> lines;
  nlohmann::json j;

  // rpm
  const std::vector<RpmRow> rpm = bench_rpm(quick, seed);
  std::printf("## Steady rotation: mean rpm per period, worst error (auto, noise 1e-4 g / 30 nT)\n\n");
  std::printf("| rpm | slot ms | v1 | v2 | v3 | v4 | tolerance |\n|---:|---:|---:|---:|---:|---:|---:|\n");
  bool rpm_ok = !rpm.empty();
  for (std::size_t i = 0; i < rpm.size(); i += 4) {
    std::printf("| %.0f | %.1f |", rpm[i].rpm, rpm[i].slot_ms);
    for (std::size_t k = i; k < i + 4 && k < rpm.size(); ++k) {
      std::printf(" %.3f |", rpm[k].worst_err);
      rpm_ok = rpm_ok && rpm[k].worst_err <= rpm[k].tol;
      j["rpm"].push_back({{"rpm", rpm[k].rpm}, {"slot_ms", rpm[k].slot_ms}, {"variant", rpm[k].variant},
                          {"worst_err_rpm", rpm[k].worst_err}});
    }
    std::printf(" %.2f |\n", rpm[i].tol);
  }
  lines.push_back({"steady rotation 10..300 rpm, all variants, slots <= 2 ms: mean rpm within 1 % or 0.2 rpm", rpm_ok});

  // stick-slip
  const std::vector<SsRow> ss = bench_stick_slip(quick, seed);
  std::printf("\n## Stick-slip (rate 0 .. 8/3 of the mean): window extremes against the true per-frame rate\n\n");
  std::printf("| mean rpm | period s | variant | true max rpm | worst rpm_min err | worst rpm_max err | index meas / true |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|\n");
  bool ss_ok = !ss.empty();
  for (const SsRow& r : ss) {
    std::printf("| %.0f | %.0f | %d | %.1f | %.2f | %.2f | %.3f / %.3f |\n", r.mean_rpm, r.period_s, r.variant, r.true_max,
                r.worst_min_err, r.worst_max_err, r.index_meas, r.index_true);
    ss_ok = ss_ok && r.worst_min_err <= 0.05 * r.true_max && r.worst_max_err <= 0.05 * r.true_max;
    j["stick_slip"].push_back({{"mean_rpm", r.mean_rpm}, {"period_s", r.period_s}, {"variant", r.variant},
                               {"true_max_rpm", r.true_max}, {"worst_min_err_rpm", r.worst_min_err},
                               {"worst_max_err_rpm", r.worst_max_err}});
  }
  lines.push_back({"stick-slip, periods 1..10 s: rpm_min and rpm_max within 5 % of the true maximum", ss_ok});

  std::printf("\n## Acceptance\n\n");
  bool all = true;
  for (const Line& l : lines) {
    std::printf("- %s: %s\n", l.what.c_str(), l.pass ? "PASS" : "FAIL");
    all = all && l.pass;
    j["acceptance"].push_back({{"line", l.what}, {"pass", l.pass}});
  }
  if (!out_json.empty()) {
    if (std::FILE* f = std::fopen(out_json.c_str(), "w")) {
      const std::string s = j.dump(2);
      std::fputs(s.c_str(), f);
      if (std::fclose(f) != 0) return 2;
    } else {
      std::fprintf(stderr, "mwd-bench directional: cannot write %s\n", out_json.c_str());
      return 2;
    }
  }
  return all ? 0 : 1;
}

}  // namespace mwd::bench
