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

// ---- vibration ---------------------------------------------------------------------------------
struct VibRow {
  double lat_g, ax_g, rpm;
  int variant;
  double worst_lat_rel, worst_ax_rel;  ///< worst |measured / realised − 1| over the periods
  double inc_rms, azi_rms, tf_rms;     ///< the frames' errors meanwhile (deg)
};

std::vector<VibRow> bench_vibration(bool quick, std::uint64_t seed) {
  std::vector<VibRow> rows;
  const std::vector<double> levels = quick ? std::vector<double>{0.05, 0.3} : std::vector<double>{0.05, 0.1, 0.2, 0.3};
  const std::vector<int> variants = quick ? std::vector<int>{1} : std::vector<int>{1, 4};
  const std::vector<double> rpms = quick ? std::vector<double>{120} : std::vector<double>{60, 180};
  for (double rpm : rpms)
    for (int v : variants)
      for (double lat : levels)
        for (double ax : {0.0, lat}) {
          sim::RunConfig cfg = base_config(v, 0.001, seed);
          sim::Segment seg;
          seg.duration_s = quick ? 6 : 10;
          seg.profile = sim::Profile::kRotate;
          seg.rps = rpm / 60.0;
          seg.vib_lat_g = lat;
          seg.vib_ax_g = ax;
          cfg.sc.timeline = {seg};
          cfg.frames = cfg.sc.timeline_frames(cfg.slot_s * cfg.seq.count);
          sim::RunResult rr;
          if (sim::run_scenario(cfg, rr)) continue;
          VibRow row{lat, ax, rpm, v, 0, 0, rr.err.inc.rms(), rr.err.azi.rms(), rr.err.tf.rms()};
          // Periods 2 .. n−1: the first holds the track's start, the last ends with the run.
          for (std::size_t k = 1; k + 1 < rr.dir.dynamics.size() && k < rr.vib_truth.size(); ++k) {
            const double tl = rr.vib_truth[k].lat_vib_g(), ta = rr.vib_truth[k].ax_vib_g();
            row.worst_lat_rel = std::max(row.worst_lat_rel, std::fabs(rr.dir.dynamics[k].lat_vib_g / tl - 1));
            if (ax > 0) row.worst_ax_rel = std::max(row.worst_ax_rel, std::fabs(rr.dir.dynamics[k].ax_vib_g / ta - 1));
          }
          rows.push_back(row);
        }
  return rows;
}

// ---- timeline ----------------------------------------------------------------------------------
struct TimelineResult {
  std::vector<fw::SurveyRecord> surveys;
  std::vector<sim::SegmentState> segs;
  fw::SurveyCounters counters;
  bool placement_ok = false;
  std::string placement;
  double worst_inc = 0, worst_azi = 0, worst_tf = 0;  ///< |survey − truth| (deg)
  double frame_inc = 0, frame_azi = 0, frame_tf = 0;  ///< the frames' RMS error at rest, for comparison
};

/// Rotation with vibration, 12 s quiet, stick-slip, a quiet 4 s (shorter than settle + average),
/// sliding, 12 s quiet: surveys at the two long rests only.
TimelineResult bench_timeline(bool sensor_errors, int variant, std::uint64_t seed) {
  sim::RunConfig cfg = base_config(variant, 0.001, seed);
  cfg.sc.sensor_errors = sensor_errors;
  auto seg = [](double d, sim::Profile p, bool flow) {
    sim::Segment s;
    s.duration_s = d;
    s.profile = p;
    s.flow = flow;
    return s;
  };
  sim::Segment drill = seg(20, sim::Profile::kRotate, true);
  drill.rps = 2;
  drill.vib_lat_g = 0.2;
  drill.vib_ax_g = 0.1;
  sim::Segment ss = seg(20, sim::Profile::kStickSlip, true);
  ss.rps = 1.5;
  ss.freq_hz = 0.25;
  sim::Segment slide = seg(10, sim::Profile::kSine, true);
  slide.amp_deg = 10;
  slide.freq_hz = 0.2;
  cfg.sc.timeline = {drill, seg(12, sim::Profile::kStatic, false), ss, seg(4, sim::Profile::kStatic, false), slide,
                     seg(12, sim::Profile::kStatic, false)};
  cfg.frames = cfg.sc.timeline_frames(cfg.slot_s * cfg.seq.count);
  TimelineResult t;
  t.segs = cfg.sc.segments();
  sim::AngleStats fi, fa, ft;
  sim::RunResult rr;
  const char* why = sim::run_scenario(cfg, rr, [&](const fw::FrameResult& r, const sim::Truth& tr) {
    const std::size_t k = sim::segment_index_at(t.segs, r.t_s());
    if (t.segs[k].profile == sim::Profile::kStatic && r.t_s() > t.segs[k].start_s + 1 && !(r.flags & sim::kExcludeFromStats)) {
      fi.add(sim::inc_error_deg(r, tr));
      fa.add(sim::azi_error_deg(r, tr));
      ft.add(sim::tf_error_deg(r, tr));
    }
  });
  if (why) {
    t.placement = why;
    return t;
  }
  t.surveys = rr.dir.surveys;
  t.counters = rr.dir.counters;
  t.frame_inc = fi.rms(), t.frame_azi = fa.rms(), t.frame_tf = ft.rms();
  // Exactly one survey in each quiet segment at least settle + average long, after its settle time.
  const double need = cfg.dir.settle_s + cfg.dir.average_s;
  std::size_t want = 0, got_in_place = 0;
  for (const sim::SegmentState& s : t.segs) {
    if (s.profile != sim::Profile::kStatic) continue;
    std::size_t n = 0;
    for (const fw::SurveyRecord& r : t.surveys) {
      const double t0 = 1e-9 * static_cast<double>(r.t_start_ns), t1 = 1e-9 * static_cast<double>(r.t_end_ns);
      if (t0 >= s.start_s + cfg.dir.settle_s && t1 < s.end_s) ++n;
    }
    if (s.end_s - s.start_s >= need) {
      ++want;
      got_in_place += n == 1;
    } else if (n != 0) {
      got_in_place = 1000;  // a survey where none may be
    }
  }
  t.placement_ok = got_in_place == want && t.surveys.size() == want;
  t.placement = std::to_string(t.surveys.size()) + " surveys, " + std::to_string(want) + " long quiet periods";
  for (const fw::SurveyRecord& r : t.surveys) {
    const double tm = 0.5e-9 * static_cast<double>(r.t_start_ns + r.t_end_ns);
    auto wrap = [](double d) { return d - 360.0 * std::floor((d + 180.0) / 360.0); };
    t.worst_inc = std::max(t.worst_inc, std::fabs(r.inc_deg - cfg.sc.inc_rad(tm) * kR2D));
    t.worst_azi = std::max(t.worst_azi, std::fabs(wrap(r.azi_deg - cfg.sc.azi_rad(tm) * kR2D)));
    t.worst_tf = std::max(t.worst_tf, std::fabs(wrap(r.tf_deg - cfg.sc.phi_rad(tm) * kR2D)));
  }
  return t;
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

  // vibration
  const std::vector<VibRow> vib = bench_vibration(quick, seed);
  std::printf("\n## Vibration while rotating: measured / realised RMS per period, worst deviation; frame errors meanwhile\n\n");
  std::printf("| rpm | variant | lateral g | axial g | worst lateral dev | worst axial dev | RMS inc / azi / tf (deg) |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|\n");
  bool vib_ok = !vib.empty();
  double inc03 = 0, azi03 = 0;
  for (const VibRow& r : vib) {
    std::printf("| %.0f | %d | %.2f | %.2f | %.1f %% | %s | %.3f / %.3f / %.3f |\n", r.rpm, r.variant, r.lat_g, r.ax_g,
                100 * r.worst_lat_rel, r.ax_g > 0 ? (std::to_string(100 * r.worst_ax_rel).substr(0, 4) + " %").c_str() : "-",
                r.inc_rms, r.azi_rms, r.tf_rms);
    vib_ok = vib_ok && r.worst_lat_rel <= 0.2 && r.worst_ax_rel <= 0.2;
    if (r.lat_g >= 0.3 - 1e-9) inc03 = std::max(inc03, r.inc_rms), azi03 = std::max(azi03, r.azi_rms);
    j["vibration"].push_back({{"rpm", r.rpm}, {"variant", r.variant}, {"lat_g", r.lat_g}, {"ax_g", r.ax_g},
                              {"worst_lat_dev", r.worst_lat_rel}, {"worst_ax_dev", r.worst_ax_rel},
                              {"inc_rms_deg", r.inc_rms}, {"azi_rms_deg", r.azi_rms}, {"tf_rms_deg", r.tf_rms}});
  }
  lines.push_back({"vibration 0.05..0.3 g RMS: lateral and axial within 20 % of the realised truth", vib_ok});
  std::printf("\nwhile rotating under 0.3 g lateral vibration: frame RMS inc error up to %.3f deg, azi %.3f deg\n", inc03,
              azi03);

  // timeline
  std::printf("\n## Timeline: drill with vibration, 12 s rest, stick-slip, 4 s rest, slide, 12 s rest\n\n");
  std::printf("| sensors | variant (seed) | surveys | short / moved / faulted | worst survey err inc / azi / tf (deg) | frames at rest RMS inc / azi / tf |\n");
  std::printf("|---|---:|---|---|---:|---:|\n");
  bool place_ok = true, acc_ok = true;
  for (bool errors : {false, true}) {
    for (int v : quick ? std::vector<int>{1} : std::vector<int>{1, 2, 3, 4}) {
      // Each ISCWSA-size row another simulated sensor (seed), the noise-only rows the same one.
      const TimelineResult t = bench_timeline(errors, v, errors ? seed + static_cast<std::uint64_t>(v) - 1 : seed);
      std::printf("| %s | %d (%llu) | %s | %u / %u / %u | %.4f / %.4f / %.4f | %.4f / %.4f / %.4f |\n",
                  errors ? "ISCWSA-size errors, lab calibration" : "noise only", v,
                  static_cast<unsigned long long>(errors ? seed + static_cast<std::uint64_t>(v) - 1 : seed), t.placement.c_str(),
                  t.counters.short_periods, t.counters.moved, t.counters.faulted, t.worst_inc, t.worst_azi, t.worst_tf,
                  t.frame_inc, t.frame_azi, t.frame_tf);
      place_ok = place_ok && t.placement_ok;
      if (!errors) acc_ok = acc_ok && t.worst_inc <= 0.01 && t.worst_azi <= 0.05 && t.worst_tf <= 0.05;
      j["timeline"].push_back({{"sensor_errors", errors}, {"variant", v}, {"surveys", t.surveys.size()},
                               {"placement_ok", t.placement_ok}, {"worst_inc_deg", t.worst_inc},
                               {"worst_azi_deg", t.worst_azi}, {"worst_tf_deg", t.worst_tf},
                               {"short", t.counters.short_periods}, {"moved", t.counters.moved},
                               {"faulted", t.counters.faulted}});
    }
  }
  lines.push_back({"timeline: exactly one survey per long quiet period, none elsewhere, each after its settle time", place_ok});
  lines.push_back({"timeline, noise 1e-4 g / 30 nT, otherwise ideal: |inc| <= 0.01, |azi| <= 0.05, |tf| <= 0.05 deg", acc_ok});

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
