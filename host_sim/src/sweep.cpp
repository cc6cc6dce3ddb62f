// mwd-sim sweep: a grid of simulated runs → RMS and max errors per method, as CSV and JSON, and
// gnuplot plots (error against toolface at 2 Hz, against frequency, against slot time).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <sys/stat.h>
#include <thread>

#include <nlohmann/json.hpp>

#include "mwd/sim/cli.hpp"
#include "mwd/sim/out_file.hpp"

namespace mwd::sim {

namespace {

struct Point {
  double freq_hz = 0, amp_deg = 0, slot_s = 0, inc_deg = 0, phase_deg = 0;
  int variant = 0;
  std::string method;
};

struct PointResult {
  Point p;
  ErrorStats e;
  bool ok = false;
  bool stopped = false;  ///< not run, or ended early, by a stop signal: left out of the tables
  std::string error;
};

bool parse_shard(const std::string& s, int& k, int& n) {
  const std::size_t slash = s.find('/');
  if (slash == std::string::npos) return false;
  char* end = nullptr;
  const long kk = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + slash) return false;
  const long nn = std::strtol(s.c_str() + slash + 1, &end, 10);
  if (*end != '\0' || nn < 1 || kk < 1 || kk > nn || nn > 100000) return false;
  k = static_cast<int>(kk);
  n = static_cast<int>(nn);
  return true;
}

void write_plot(const std::string& dir, const std::string& name, const std::string& title, const std::string& xlabel,
                const std::string& data, const std::string& series_note) {
  const std::string gp = dir + "/" + name + ".gp";
  OutFile out;
  std::string why;
  if (!out.open(gp, why)) {
    std::fprintf(stderr, "mwd-sim sweep: cannot create %s: %s\n", gp.c_str(), why.c_str());
    return;
  }
  std::FILE* f = out.get();
  std::fprintf(f,
               "set terminal pngcairo size 900,560 noenhanced\nset output '%s/%s.png'\nset title '%s'\n"
               "set xlabel '%s'\nset ylabel 'RMS error (deg)'\nset grid\nset key outside right\n"
               "%s\n",
               dir.c_str(), name.c_str(), title.c_str(), xlabel.c_str(), data.c_str());
  if (!out.commit(why)) {
    std::fprintf(stderr, "mwd-sim sweep: cannot write %s: %s\n", gp.c_str(), why.c_str());
    return;
  }
  (void)series_note;
  if (!run_gnuplot(gp, true)) std::fprintf(stderr, "mwd-sim sweep: gnuplot failed for %s (is gnuplot installed?)\n", gp.c_str());
}

}  // namespace

CLI::App* add_sweep_subcommand(CLI::App& app, SweepCli& sc) {
  CLI::App* s = app.add_subcommand("sweep", "Grid of simulated runs: RMS/max errors per method, CSV, JSON, plots");
  s->add_option("--out-dir", sc.out_dir, "Output folder (sweep.csv, sweep.json, *.png)")->capture_default_str();
  s->add_option("--freqs-hz", sc.freqs_hz, "Torsion frequencies (Hz)")->capture_default_str();
  s->add_option("--amps-deg", sc.amps_deg, "Torsion amplitudes (deg)")->capture_default_str();
  s->add_option("--slots-s", sc.slots_s, "Slot times (s)")->capture_default_str();
  s->add_option("--variants", sc.variants, "Table 1 variants")->check(CLI::Range(1, 4))->capture_default_str();
  s->add_option("--incs-deg", sc.incs_deg, "Inclinations (deg)")->capture_default_str();
  s->add_option("--phases-deg", sc.phases_deg, "Toolface phases phi0 (deg)")->capture_default_str();
  s->add_option("--methods", sc.methods, "Methods to compare")->capture_default_str();
  s->add_option("--profile", sc.profile, "sine|two_sine|rotate|stick_slip|static")
      ->check(CLI::IsMember({"static", "sine", "two_sine", "rotate", "stick_slip"}))
      ->capture_default_str();
  s->add_option("--rps", sc.rps, "rotate/stick_slip: (mean) rev/s")->capture_default_str();
  s->add_option("--azi-deg", sc.azi_deg, "Azimuth (deg)")->capture_default_str();
  s->add_option("--dip-deg", sc.dip_deg, "Dip (deg)")->capture_default_str();
  s->add_option("--btotal-nT", sc.btotal_nT, "B-total (nT)")->capture_default_str();
  s->add_option("--frames", sc.frames, "Frames per run")->capture_default_str();
  s->add_option("--seed", sc.seed, "Seed")->capture_default_str();
  s->add_flag("--ideal", sc.ideal, "Ideal sensors");
  s->add_flag("!--no-plots", sc.plots, "Do not draw PNG plots");
  s->add_flag("!--no-progress", sc.progress, "No progress bar");
  s->add_option("--jobs", sc.jobs, "Worker threads")->check(CLI::Range(1, 256))->capture_default_str();
  s->add_option("--shard", sc.shard, "Run shard K of N of the grid (K/N, 1-based), e.g. a job array index")
      ->capture_default_str();
  return s;
}

int sweep_main(SweepCli& sc) {
  const char* me = "mwd-sim sweep";
  int shard_k = 1, shard_n = 1;
  if (!parse_shard(sc.shard, shard_k, shard_n)) {
    std::fprintf(stderr, "%s: --shard must be K/N with 1 <= K <= N\n", me);
    return 2;
  }
  Profile profile{};
  if (!profile_from_name(sc.profile, profile)) {
    std::fprintf(stderr, "%s: unknown --profile\n", me);
    return 2;
  }
  for (const std::string& m : sc.methods) {
    fw::Method mm{};
    if (!fw::method_from_name(m, mm)) {
      std::fprintf(stderr, "%s: unknown method '%s' in --methods\n", me, m.c_str());
      return 2;
    }
  }
  std::vector<Point> grid;
  for (const auto& m : sc.methods)
    for (int v : sc.variants)
      for (double sl : sc.slots_s)
        for (double f : sc.freqs_hz)
          for (double a : sc.amps_deg)
            for (double inc : sc.incs_deg)
              for (double ph : sc.phases_deg) grid.push_back({f, a, sl, inc, ph, v, m});
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < grid.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(shard_n)) == shard_k - 1) mine.push_back(i);
  auto config_of = [&](const Point& p) {
    RunConfig cfg;
    cfg.sc.profile = profile;
    cfg.sc.freq_hz = p.freq_hz;
    cfg.sc.amp_deg = p.amp_deg;
    cfg.sc.inc_deg = p.inc_deg;
    cfg.sc.phi0_deg = p.phase_deg;
    cfg.sc.azi_deg = sc.azi_deg;
    cfg.sc.dip_deg = sc.dip_deg;
    cfg.sc.btotal_nT = sc.btotal_nT;
    cfg.sc.rps = sc.rps;
    cfg.sc.ideal = sc.ideal;
    cfg.sc.seed = sc.seed;
    cfg.slot_s = p.slot_s;
    cfg.frames = sc.frames;
    if (p.variant >= 1 && p.variant <= 4) cfg.seq = fw::kTable1[p.variant - 1];
    (void)fw::method_from_name(p.method, cfg.pipe.method);
    return cfg;
  };
  // Every point is checked before the output directory is made: a refused sweep writes nothing.
  for (std::size_t i : mine) {
    const Point& p = grid[i];
    const char* why = p.variant < 1 || p.variant > 4 ? "--variants must be within 1..4" : check_run_config(config_of(p));
    if (why) {
      std::fprintf(stderr, "%s: %s (point: method %s, variant %d, slot %g s, %g Hz, %g deg, inc %g, phase %g)\n", me,
                   why, p.method.c_str(), p.variant, p.slot_s, p.freq_hz, p.amp_deg, p.inc_deg, p.phase_deg);
      return 2;
    }
  }
  if (mkdir(sc.out_dir.c_str(), 0755) != 0 && errno != EEXIST) {
    std::fprintf(stderr, "%s: cannot create --out-dir '%s'\n", me, sc.out_dir.c_str());
    return 2;
  }

  std::vector<PointResult> results(mine.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex io;
  const bool bar = sc.progress && isatty(STDERR_FILENO);
  auto worker = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= mine.size() || stop_requested()) return;
      const Point& p = grid[mine[j]];
      RunConfig cfg = config_of(p);
      cfg.stop = stop_signal;
      RunResult rr;
      PointResult& pr = results[j];
      pr.p = p;
      if (const char* why = run_scenario(cfg, rr)) {
        pr.error = why;
      } else if (rr.stopped_by != 0) {
        pr.stopped = true;
      } else {
        pr.ok = true;
        pr.e = rr.err;
      }
      const std::size_t d = ++done;
      if (bar) {
        std::lock_guard<std::mutex> lk(io);
        const int w = 40;
        const int fill = static_cast<int>(static_cast<double>(w) * static_cast<double>(d) / static_cast<double>(mine.size()));
        std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu runs", fill, "########################################", w - fill, "", d,
                     mine.size());
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(sc.jobs));
  for (int i = 0; i < sc.jobs; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (bar) std::fprintf(stderr, "\n");

  const std::string suffix = shard_n > 1 ? "_" + std::to_string(shard_k) + "of" + std::to_string(shard_n) : "";
  const std::string csv_path = sc.out_dir + "/sweep" + suffix + ".csv";
  OutFile csv_file, json_file;
  const std::string json_path = sc.out_dir + "/sweep" + suffix + ".json";
  std::string why;
  if (!csv_file.open(csv_path, why) || !json_file.open(json_path, why)) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", me, csv_file.is_open() ? json_path.c_str() : csv_path.c_str(),
                 why.c_str());
    return 2;
  }
  std::FILE* csv = csv_file.get();
  std::size_t written = 0;
  std::fprintf(csv,
               "method,variant,slot_s,freq_hz,amp_deg,inc_deg,phase_deg,profile,frames,inc_rms_deg,inc_max_deg,"
               "azi_rms_deg,azi_max_deg,tf_rms_deg,tf_max_deg,excluded,non_finite\n");
  nlohmann::json js = nlohmann::json::array();
  int failures = 0;
  for (const PointResult& r : results) {
    if (!r.ok) {
      if (r.stopped || (r.error.empty() && stop_requested())) continue;  // stopped: not a failed point
      ++failures;
      std::fprintf(stderr, "%s: point failed: %s\n", me, r.error.c_str());
      continue;
    }
    std::fprintf(csv, "%s,%d,%g,%g,%g,%g,%g,%s,%llu,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%llu,%llu\n", r.p.method.c_str(),
                 r.p.variant, r.p.slot_s, r.p.freq_hz, r.p.amp_deg, r.p.inc_deg, r.p.phase_deg, sc.profile.c_str(),
                 static_cast<unsigned long long>(r.e.frames), r.e.inc.rms(), r.e.inc.max_abs, r.e.azi.rms(),
                 r.e.azi.max_abs, r.e.tf.rms(), r.e.tf.max_abs, static_cast<unsigned long long>(r.e.excluded),
                 static_cast<unsigned long long>(r.e.non_finite));
    js.push_back({{"method", r.p.method}, {"variant", r.p.variant}, {"slot_s", r.p.slot_s}, {"freq_hz", r.p.freq_hz},
                  {"amp_deg", r.p.amp_deg}, {"inc_deg", r.p.inc_deg}, {"phase_deg", r.p.phase_deg},
                  {"profile", sc.profile}, {"frames", r.e.frames},
                  {"inc", {{"rms_deg", r.e.inc.rms()}, {"max_deg", r.e.inc.max_abs}}},
                  {"azi", {{"rms_deg", r.e.azi.rms()}, {"max_deg", r.e.azi.max_abs}}},
                  {"tf", {{"rms_deg", r.e.tf.rms()}, {"max_deg", r.e.tf.max_abs}}},
                  {"excluded", r.e.excluded}, {"non_finite", r.e.non_finite}});
    ++written;
  }
  const std::string t = js.dump(1);
  std::fputs(t.c_str(), json_file.get());
  std::fputc('\n', json_file.get());
  const std::string failed = commit_all({&csv_file, &json_file}, {"sweep CSV", "sweep JSON"}, {csv_path, json_path});
  if (!failed.empty()) {
    std::fprintf(stderr, "%s: cannot write %s\n", me, failed.c_str());
    return 2;
  }
  if (stop_requested()) {
    std::fprintf(stderr, "%s: stopped by %s: %zu of %zu runs finished, written to %s, %s\n", me, stop_signal_name(),
                 written, results.size(), csv_path.c_str(), json_path.c_str());
    return stop_exit_status();
  }
  std::printf("%s: %zu runs (shard %d/%d of %zu) -> %s, %s\n", me, results.size(), shard_k, shard_n, grid.size(),
              csv_path.c_str(), json_path.c_str());

  if (sc.plots && shard_n == 1) {
    // Each plot varies one dimension; the others are held at their first grid value (the toolface
    // plot at 2 Hz if the grid has it, like the thesis' Fig. 6). One line per method and variant,
    // written as inline data so gnuplot needs nothing else; log scale, the corrected errors are
    // orders of magnitude below the uncorrected ones.
    double f_tf = sc.freqs_hz.front();
    for (double f : sc.freqs_hz)
      if (std::fabs(f - 2.0) < 1e-9) f_tf = 2.0;
    auto same = [](double a, double b) { return std::fabs(a - b) < 1e-12; };
    enum class Axis { kPhase, kFreq, kSlot };
    auto plot = [&](const std::string& name, const std::string& title, const std::string& xlabel, Axis axis, bool azi) {
      std::string data, cmd = "plot ";
      int idx = 0;
      for (const auto& m : sc.methods)
        for (int v : sc.variants) {
          std::vector<std::pair<double, double>> pts;
          for (const PointResult& r : results) {
            if (!r.ok || r.p.method != m || r.p.variant != v || !same(r.p.amp_deg, sc.amps_deg.front()) ||
                !same(r.p.inc_deg, sc.incs_deg.front()))
              continue;
            const bool f_ok = axis == Axis::kFreq || same(r.p.freq_hz, axis == Axis::kPhase ? f_tf : sc.freqs_hz.front());
            const bool s_ok = axis == Axis::kSlot || same(r.p.slot_s, sc.slots_s.front());
            const bool p_ok = axis == Axis::kPhase || same(r.p.phase_deg, sc.phases_deg.front());
            if (!(f_ok && s_ok && p_ok)) continue;
            const double x = axis == Axis::kPhase ? r.p.phase_deg : axis == Axis::kFreq ? r.p.freq_hz : r.p.slot_s * 1e3;
            const double y = azi ? r.e.azi.rms() : r.e.tf.rms();
            pts.emplace_back(x, y > 1e-7 ? y : 1e-7);  // log scale: clamp exact zeros
          }
          std::sort(pts.begin(), pts.end());
          data += "$d" + std::to_string(idx) + " << EOD\n";
          for (const auto& pt : pts) {
            char line[64];
            static_cast<void>(std::snprintf(line, sizeof line, "%.9g %.6g\n", pt.first, pt.second));  // fits: 2 numbers
            data += line;
          }
          data += "EOD\n";
          cmd += (idx ? ", \\\n  " : "") + std::string("$d") + std::to_string(idx) + " using 1:2 with linespoints title '" +
                 m + " v" + std::to_string(v) + "'";
          ++idx;
        }
      write_plot(sc.out_dir, name, title, xlabel, data + "set logscale y\nset format y '%.0e'\nset yrange [5e-8:*]\n" + cmd, "");
    };
    char title[200];
    // A title cut at 200 characters is still a title.
    static_cast<void>(std::snprintf(title, sizeof title, "RMS toolface error vs toolface phase at %g Hz, %g deg, %g ms slots", f_tf,
                  sc.amps_deg.front(), sc.slots_s.front() * 1e3));
    plot("tf_error_vs_toolface", title, "toolface phase phi0 (deg)", Axis::kPhase, false);
    // A title cut at 200 characters is still a title.
    static_cast<void>(std::snprintf(title, sizeof title, "RMS toolface error vs torsion frequency, %g deg, %g ms slots", sc.amps_deg.front(), sc.slots_s.front() * 1e3));
    plot("tf_error_vs_frequency", title, "frequency (Hz)", Axis::kFreq, false);
    // A title cut at 200 characters is still a title.
    static_cast<void>(std::snprintf(title, sizeof title, "RMS azimuth error vs torsion frequency, %g deg, %g ms slots", sc.amps_deg.front(), sc.slots_s.front() * 1e3));
    plot("azi_error_vs_frequency", title, "frequency (Hz)", Axis::kFreq, true);
    // A title cut at 200 characters is still a title.
    static_cast<void>(std::snprintf(title, sizeof title, "RMS toolface error vs slot time, %g Hz, %g deg", sc.freqs_hz.front(),
                  sc.amps_deg.front()));
    plot("tf_error_vs_slot", title, "slot time (ms)", Axis::kSlot, false);
  }
  return failures ? 1 : 0;
}

}  // namespace mwd::sim
