#include "mwd/sim/cli.hpp"
#include "mwd/sim/directional_out.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>  // environ (_GNU_SOURCE, which g++ and clang++ define for C++)

#include <cmath>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "mwd/fw/calib_blob.hpp"
#include "mwd/sim/calib_json.hpp"
#include "mwd/sim/can_log.hpp"
#include "mwd/sim/out_file.hpp"
#include "mwd/sim/replay.hpp"
#include "mwd/sim/sample_log.hpp"

namespace mwd::sim {

bool run_gnuplot(const std::string& script, bool quiet) {
  std::string prog = "gnuplot", arg = script;
  char* const argv[] = {prog.data(), arg.data(), nullptr};
  posix_spawn_file_actions_t fa;
  if (::posix_spawn_file_actions_init(&fa) != 0) return false;
  if (quiet && ::posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0) != 0) {
    ::posix_spawn_file_actions_destroy(&fa);
    return false;
  }
  pid_t pid = 0;
  const int spawned = ::posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  ::posix_spawn_file_actions_destroy(&fa);
  if (spawned != 0) return false;
  int st = 0;
  if (::waitpid(pid, &st, 0) != pid) return false;
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

bool FileHandle::open_in(const std::string& name) {
  if (name == "-") {
    f = stdin;
    return true;
  }
  f = std::fopen(name.c_str(), "rb");
  struct stat st {};
  if (f && ::fstat(::fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {  // fopen takes a directory
    static_cast<void>(std::fclose(f));  // read only
    f = nullptr;
    errno = EISDIR;
  }
  owned = f != nullptr;
  return f != nullptr;
}

bool FileHandle::open_out(const std::string& name) {
  if (name == "-") {
    f = stdout;
    return true;
  }
  f = std::fopen(name.c_str(), "wb");
  owned = f != nullptr;
  return f != nullptr;
}

void add_reference_options(CLI::App* app, fw::PipelineConfig& pc) {
  app->add_option("--gtotal-g", pc.ref.gtotal_g, "Reference G-total (g)")->capture_default_str();
  app->add_option("--btotal-nT", pc.ref.btotal_nT, "Reference B-total (nT)")->capture_default_str();
  app->add_option("--dip-deg", pc.ref.dip_deg, "Reference magnetic dip (deg, + below horizontal)")
      ->capture_default_str();
  app->add_option("--gtotal-tol-g", pc.gtotal_tol_g, "QC tolerance on G-total (g)")->capture_default_str();
  app->add_option("--btotal-tol-nT", pc.btotal_tol_nT, "QC tolerance on B-total (nT)")->capture_default_str();
  app->add_option("--dip-tol-deg", pc.dip_tol_deg, "QC tolerance on dip (deg)")->capture_default_str();
  app->add_option("--mtf-threshold-deg", pc.mtf_threshold_deg,
                  "Below this inclination the toolface is magnetic (MTF), above it gravity (GTF)")
      ->capture_default_str();
}

CLI::Option* add_method_option(CLI::App* app, std::string& method) {
  std::string names;
  for (const auto& e : fw::kMethodNames) names += (names.empty() ? "" : "|") + std::string(e.name);
  return app->add_option("--method", method, "Dynamic-error correction: " + names)->capture_default_str();
}

namespace {

/// Scenario numbers settable by flag and by scenario file (key = flag without "--", '-' → '_'),
/// with their bounds (docs/input-handling.md, "Options").
struct NumField {
  const char* flag;
  double Scenario::*field;
  const char* help;
  double lo, hi;
};
const NumField kNumFields[] = {
    {"--phi0-deg", &Scenario::phi0_deg, "Toolface at t = 0 (deg)", -360, 360},
    {"--amp-deg", &Scenario::amp_deg, "sine/two_sine: amplitude (deg)", -360, 360},
    {"--freq-hz", &Scenario::freq_hz, "sine/two_sine: frequency; stick_slip: stick-slip frequency (Hz)", 0, 100},
    {"--amp2-deg", &Scenario::amp2_deg, "two_sine: second amplitude (deg)", -360, 360},
    {"--freq2-hz", &Scenario::freq2_hz, "two_sine: second frequency (Hz)", 0, 100},
    {"--rps", &Scenario::rps, "rotate: rev/s; stick_slip: mean rev/s (peaks at 8/3 of it)", -20, 20},
    {"--inc-deg", &Scenario::inc_deg, "True inclination (deg)", 0, 180},
    {"--azi-deg", &Scenario::azi_deg, "True magnetic azimuth (deg)", -360, 360},
    {"--inc-rate-deg-s", &Scenario::inc_rate_deg_s, "Inclination change rate (deg/s)", -10, 10},
    {"--azi-rate-deg-s", &Scenario::azi_rate_deg_s, "Azimuth change rate (deg/s)", -10, 10},
    {"--dip-deg", &Scenario::dip_deg, "Earth field dip (deg); also the QC reference", -90, 90},
    {"--btotal-nT", &Scenario::btotal_nT, "Earth field B-total (nT); also the QC reference", 1000, 100000},
    {"--temp-c", &Scenario::temp_c, "Sensor temperature at t = 0 (C)", -60, 250},
    {"--temp-rate-c-s", &Scenario::temp_rate_c_s, "Temperature drift (C/s)", -10, 10},
    {"--vsup-V", &Scenario::vsup_v, "Supply voltage (V)", 0, 60},
    {"--noise-g", &Scenario::noise_g, "Accelerometer white noise per conversion, 1 sigma (g)", 0, 0.1},
    {"--noise-nT", &Scenario::noise_nT, "Magnetometer white noise per conversion, 1 sigma (nT)", 0, 5000},
};
/// --ref-btotal-error-nT: within the B-total range's width, as mwd-soak.
constexpr double kMaxRefBtotalErrorNt = 20000;

std::string json_key(const char* flag) {
  std::string k(flag + 2);
  for (char& c : k)
    if (c == '-') c = '_';
  return k;
}

/// Reads at most `max` bytes of `path` ("-" = stdin) into `out`; `more` is set if the file holds
/// more (a device such as /dev/zero never ends: the bound keeps the memory). False if unreadable.
bool read_bounded(const std::string& path, std::size_t max, std::string& out, bool& more) {
  FileHandle in;
  if (!in.open_in(path)) return false;
  out.clear();
  more = false;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, in.f)) > 0) {
    if (out.size() + n > max) {
      out.append(buf, max - out.size());
      more = true;
      break;
    }
    out.append(buf, n);
  }
  return std::ferror(in.f) == 0;
}

constexpr std::size_t kMaxInputFile = std::size_t{1} << 20;

/// A calibration blob file: its first 1 MiB (the probe reads the first 300 bytes and their CRC).
bool read_bytes(const std::string& path, std::vector<std::uint8_t>& out) {
  std::string text;
  bool more = false;
  if (!read_bounded(path, kMaxInputFile, text, more)) return false;
  out.assign(text.begin(), text.end());
  return true;
}

/// Applies a scenario JSON file over `sc`. "" or the error.
std::string load_scenario_file(const std::string& path, RunCli& rc) {
  std::string text;
  bool more = false;
  if (!read_bounded(path, kMaxInputFile, text, more)) return "cannot open scenario file '" + path + "'";
  if (more) return path + ": larger than 1 MiB; not a scenario file";
  return apply_scenario_json(text, path, rc);
}

void print_summary(std::FILE* out, const RunCli& rc, const RunResult& r) {
  const ErrorStats& e = r.err;
  std::fprintf(out, "scenario: profile %s, inc %.2f deg, azi %.2f deg, slot %.3f ms, %s, method %s, %s\n",
               to_string(rc.cfg.sc.profile), rc.cfg.sc.inc_deg, rc.cfg.sc.azi_deg, rc.cfg.slot_s * 1e3,
               rc.order.empty() ? ("variant " + std::to_string(rc.variant)).c_str() : ("order " + rc.order).c_str(),
               rc.method.c_str(), rc.cfg.sc.ideal ? "ideal sensors" : "ISCWSA-size sensor errors and noise");
  std::fprintf(out, "calibration: %s\n", r.calib_status.c_str());
  std::fprintf(out, "\n| angle | RMS error (deg) | max error (deg) |\n|---|---:|---:|\n");
  std::fprintf(out, "| inclination | %.4f | %.4f |\n", e.inc.rms(), e.inc.max_abs);
  std::fprintf(out, "| azimuth | %.4f | %.4f |\n", e.azi.rms(), e.azi.max_abs);
  std::fprintf(out, "| toolface | %.4f | %.4f |\n\n", e.tf.rms(), e.tf.max_abs);
  std::fprintf(out, "frames %llu (in statistics %llu, excluded %llu), flags seen: %s\n",
               static_cast<unsigned long long>(e.frames), static_cast<unsigned long long>(e.inc.n),
               static_cast<unsigned long long>(e.excluded),
               e.flags_seen ? flag_names(e.flags_seen).c_str() : "none");
  const fw::SamplerCounters& c = r.counters;
  std::fprintf(out, "sampler: conversions %llu, late %llu, dropped %llu, saturated %llu, overruns %llu\n",
               static_cast<unsigned long long>(c.conversions), static_cast<unsigned long long>(c.late),
               static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.saturated),
               static_cast<unsigned long long>(c.overruns));
}

/// The keys a timeline segment takes besides duration_s, profile and flow: numbers.
struct SegField {
  const char* key;
  std::optional<double> Segment::*field;
  bool non_negative;
};
const SegField kSegFields[] = {
    {"phi0_deg", &Segment::phi0_deg, false}, {"amp_deg", &Segment::amp_deg, false},
    {"freq_hz", &Segment::freq_hz, false},   {"amp2_deg", &Segment::amp2_deg, false},
    {"freq2_hz", &Segment::freq2_hz, false}, {"rps", &Segment::rps, false},
    {"vib_lat_g", &Segment::vib_lat_g, true}, {"vib_ax_g", &Segment::vib_ax_g, true},
    {"shock_g", &Segment::shock_g, true},     {"shock_rate_hz", &Segment::shock_rate_hz, true},
};

/// The "timeline" of a scenario file (docs/timeline.md) into `out`. "" or the error, which names
/// the segment (counted from 0) and the key.
std::string parse_timeline(const nlohmann::json& tl, const std::string& path, std::vector<Segment>& out) {
  if (!tl.is_array() || tl.empty()) return path + ": timeline: expected a non-empty list of segments (objects)";
  out.clear();
  for (std::size_t i = 0; i < tl.size(); ++i) {
    const nlohmann::json& sj = tl[i];
    const std::string where = path + ": timeline segment " + std::to_string(i) + " (counted from 0): ";
    if (!sj.is_object()) return where + "expected an object, got " + sj.dump();
    Segment seg;
    bool have_duration = false;
    for (auto it = sj.begin(); it != sj.end(); ++it) {
      const std::string& key = it.key();
      const std::string at = where + "'" + key + "': ";
      if (key == "duration_s") {
        if (!it->is_number()) return at + "expected a number of seconds, got " + it->dump();
        seg.duration_s = it->get<double>();
        if (!(seg.duration_s > 0) || !std::isfinite(seg.duration_s)) return at + "must be > 0 s, got " + it->dump();
        have_duration = true;
      } else if (key == "profile") {
        Profile pr = Profile::kStatic;
        if (!it->is_string()) return at + "expected a profile name, got " + it->dump();
        if (!profile_from_name(it->get<std::string>(), pr))
          return at + "unknown profile " + it->dump() + " (static, sine, two_sine, rotate, stick_slip)";
        seg.profile = pr;
      } else if (key == "flow") {
        if (!it->is_boolean()) return at + "expected true or false, got " + it->dump();
        seg.flow = it->get<bool>();
      } else {
        const SegField* f = nullptr;
        for (const SegField& sf : kSegFields)
          if (key == sf.key) f = &sf;
        if (!f)
          return where + "unknown key '" + key +
                 "' (a segment takes duration_s, profile, rps, amp_deg, freq_hz, amp2_deg, freq2_hz, phi0_deg, "
                 "vib_lat_g, vib_ax_g, shock_g, shock_rate_hz, flow)";
        if (!it->is_number()) return at + "expected a number, got " + it->dump();
        const double v = it->get<double>();
        if (!std::isfinite(v)) return at + "must be finite";
        if (f->non_negative && v < 0) return at + "must be >= 0, got " + it->dump();
        seg.*(f->field) = v;
      }
    }
    if (!have_duration) return where + "'duration_s' is missing (every segment needs one, > 0 s)";
    out.push_back(seg);
  }
  return "";
}

}  // namespace

std::string apply_scenario_json(const std::string& text, const std::string& path, RunCli& rc) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return path + ": not a JSON object";
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    bool known = false;
    for (const NumField& nf : kNumFields) {
      if (json_key(nf.flag) == key) {
        if (!it->is_number()) return path + ": " + key + ": expected a number";
        rc.cfg.sc.*(nf.field) = it->get<double>();
        known = true;
      }
    }
    if (known) continue;
    if (key == "profile" && it->is_string()) {
      rc.profile = it->get<std::string>();
    } else if (key == "variant" && it->is_number_integer()) {
      rc.variant = it->get<int>();
    } else if (key == "order" && it->is_string()) {
      rc.order = it->get<std::string>();
      if (rc.order.empty()) return path + ": order: \"\" names no channel (give e.g. \"gx,mx,gy,my,gz,mz\")";
    } else if (key == "slot_s" && it->is_number()) {
      rc.cfg.slot_s = it->get<double>();
    } else if (key == "frames" && it->is_number_unsigned()) {
      rc.cfg.frames = it->get<std::uint64_t>();
    } else if (key == "seed" && it->is_number_unsigned()) {
      rc.cfg.sc.seed = it->get<std::uint64_t>();
    } else if (key == "ideal" && it->is_boolean()) {
      rc.cfg.sc.ideal = it->get<bool>();
    } else if (key == "method" && it->is_string()) {
      rc.method = it->get<std::string>();
    } else if (key == "timeline") {
      if (j.contains("frames"))
        return path + ": \"frames\" and \"timeline\" together: a timeline run lasts the sum of its segments' "
                      "durations (drop \"frames\")";
      std::string err = parse_timeline(*it, path, rc.cfg.sc.timeline);
      if (!err.empty()) return err;
    } else if (key == "faults" && it->is_array()) {
      for (const auto& fj : *it) {
        if (!fj.is_string()) return path + ": faults: expected strings like \"stuck:gy:0.5:1\"";
        rc.faults.push_back(fj.get<std::string>());
      }
    } else {
      return path + ": unknown or mistyped key '" + key + "'";
    }
  }
  return "";
}

CLI::App* add_run_subcommand(CLI::App& app, RunCli& rc) {
  CLI::App* run = app.add_subcommand("run", "Run the firmware on the simulated probe");
  rc.app = run;
  run->add_option("--scenario", rc.scenario_file, "JSON scenario file (keys as the flags, e.g. freq_hz); flags override it");
  run->add_option("--variant", rc.variant, "Poll sequence: Table 1 variant 1..4")->check(CLI::Range(1, 4))->capture_default_str();
  run->add_option("--order", rc.order, "Custom poll order, e.g. gx,mx,gy,my,gz,mz (overrides --variant)");
  run->add_option("--slot-s", rc.cfg.slot_s, "Slot time = settle + conversion (s)")->capture_default_str();
  run->add_option("--frames", rc.cfg.frames, "Frames to run")->capture_default_str();
  run->add_option("--profile", rc.profile, "Toolface motion: static|sine|two_sine|rotate|stick_slip")
      ->check(CLI::IsMember({"static", "sine", "two_sine", "rotate", "stick_slip"}))
      ->capture_default_str();
  for (const NumField& nf : kNumFields) run->add_option(nf.flag, rc.cfg.sc.*(nf.field), nf.help)->capture_default_str();
  run->add_option("--seed", rc.cfg.sc.seed, "Random seed (sensor errors, noise)")->capture_default_str();
  run->add_flag("--ideal", rc.cfg.sc.ideal, "Perfect sensors: no bias, scale, misalignment, noise; 31-bit ADC");
  run->add_flag("!--no-sensor-errors", rc.cfg.sc.sensor_errors,
                "No bias/scale/misalignment (noise and 16-bit ADC stay, unlike --ideal)");
  run->add_flag("--simultaneous", rc.cfg.simultaneous, "Simultaneous-sampling ADC: all channels at one instant");
  add_method_option(run, rc.method);
  run->add_option("--scalar", rc.scalar, "Arithmetic of the pipeline: double|float|fixed (Q31.32)")
      ->check(CLI::IsMember({"double", "float", "fixed"}))
      ->capture_default_str();
  run->add_option("--fault", rc.faults,
                  "Inject a fault kind:channel[:t0_s[:t1_s]]; kinds stuck drop saturate spike late brownout (repeatable)");
  run->add_option("--samples", rc.samples, "Write the sample log (t_s,channel,value,flags) here (- = stdout)");
  run->add_option("--frames-out", rc.frames_out, "Write the frames CSV here (- = stdout)");
  run->add_option("--raw-out", rc.raw_out,
                  "Write the raw frames (ADC codes, instants, sampler flags; the MCU images' raw log) here (- = stdout)");
  run->add_option("--truth", rc.truth, "Write the truth (JSON: scenario, phi(t), sensors) here");
  run->add_option("--calib-blob", rc.calib_blob, "Boot with this calibration blob instead of the lab calibration");
  run->add_option("--write-calib-blob", rc.write_calib_blob, "Write the simulated sensor's lab calibration blob here");
  run->add_option("--can-log", rc.can_log, "Write the probe's CAN bus as a candump -l log here (- = stdout)");
  run->add_option("--can-node", rc.can_node, "Probe node id on the CAN bus")->check(CLI::Range(0, 15))->capture_default_str();
  run->add_option("--can-iface", rc.can_iface, "Interface name written in the CAN log")->capture_default_str();
  run->add_option("--surveys-out", rc.surveys_out, "Write the surveys CSV (one row per survey taken at rest) here (- = stdout)");
  run->add_option("--dynamics-out", rc.dynamics_out, "Write the dynamics CSV (one row per dynamics period) here (- = stdout)");
  add_directional_options(run, rc.cfg.dir);
  run->add_option("--plot", rc.plot, "Draw the angle errors against time into this PNG (needs gnuplot)");
  run->add_option("--format", rc.format, "What to print on stdout: summary|table|none")
      ->check(CLI::IsMember({"summary", "table", "none"}))
      ->capture_default_str();
  run->add_option("--ref-btotal-error-nT", rc.cfg.ref_btotal_error_nT,
                  "Give the probe a reference B-total this far from the true field (nT)")
      ->capture_default_str();
  run->add_option("--gtotal-tol-g", rc.cfg.pipe.gtotal_tol_g, "QC tolerance on G-total (g)")->capture_default_str();
  run->add_option("--btotal-tol-nT", rc.cfg.pipe.btotal_tol_nT, "QC tolerance on B-total (nT)")->capture_default_str();
  run->add_option("--dip-tol-deg", rc.cfg.pipe.dip_tol_deg, "QC tolerance on dip (deg)")->capture_default_str();
  run->footer("Time t = 0 is the first conversion; slot k of frame n is sampled at n*T_frame + k*slot_s.\n"
              "Exit status: 0 ok, 2 usage error or a failed write (outputs left as they were);\n"
              "130/143 stopped by SIGINT/SIGTERM (each output holds the frames run).");
  return run;
}

namespace {

/// Applies the scenario file and checks every option: 0, or 2 (reported). Opens no output.
int prepare_run(RunCli& rc, const char* me) {
  auto explicit_flag = [&](const char* name) { return rc.app && rc.app->get_option(name)->count() > 0; };
  if (!rc.scenario_file.empty()) {
    // The file is applied first; flags given explicitly win. CLI11 already stored the flags, so
    // remember them, apply the file, then put the explicit ones back.
    const RunCli given = rc;
    const std::string err = load_scenario_file(rc.scenario_file, rc);
    if (!err.empty()) {
      std::fprintf(stderr, "%s: %s\n", me, err.c_str());
      return 2;
    }
    for (const NumField& nf : kNumFields)
      if (explicit_flag(nf.flag)) rc.cfg.sc.*(nf.field) = given.cfg.sc.*(nf.field);
    if (explicit_flag("--profile")) rc.profile = given.profile;
    if (explicit_flag("--variant")) rc.variant = given.variant;
    if (explicit_flag("--order")) rc.order = given.order;
    if (explicit_flag("--slot-s")) rc.cfg.slot_s = given.cfg.slot_s;
    if (explicit_flag("--frames")) rc.cfg.frames = given.cfg.frames;
    if (rc.cfg.sc.has_timeline() && explicit_flag("--frames")) {
      std::fprintf(stderr, "%s: --frames and a timeline (%s) together: a timeline run lasts the sum of its segments' durations\n",
                   me, rc.scenario_file.c_str());
      return 2;
    }
    if (explicit_flag("--seed")) rc.cfg.sc.seed = given.cfg.sc.seed;
    if (explicit_flag("--method")) rc.method = given.method;
    if (explicit_flag("--ideal")) rc.cfg.sc.ideal = given.cfg.sc.ideal;
  }
  for (const NumField& nf : kNumFields) {
    const double v = rc.cfg.sc.*(nf.field);
    if (!(v >= nf.lo && v <= nf.hi)) {  // also NaN
      std::fprintf(stderr, "%s: %s (scenario key %s) must be within %g..%g, got %g\n", me, nf.flag,
                   json_key(nf.flag).c_str(), nf.lo, nf.hi, v);
      return 2;
    }
  }
  if (!(std::fabs(rc.cfg.ref_btotal_error_nT) <= kMaxRefBtotalErrorNt)) {
    std::fprintf(stderr, "%s: --ref-btotal-error-nT must be within -%g..%g\n", me, kMaxRefBtotalErrorNt,
                 kMaxRefBtotalErrorNt);
    return 2;
  }
  if (!profile_from_name(rc.profile, rc.cfg.sc.profile)) {
    std::fprintf(stderr, "%s: unknown --profile '%s'\n", me, rc.profile.c_str());
    return 2;
  }
  if (!fw::method_from_name(rc.method, rc.cfg.pipe.method)) {
    std::fprintf(stderr, "%s: unknown --method '%s' (see --help)\n", me, rc.method.c_str());
    return 2;
  }
  rc.cfg.scalar = rc.scalar == "float"   ? ScalarType::kFloat
                  : rc.scalar == "fixed" ? ScalarType::kFixed
                                         : ScalarType::kDouble;
  if (explicit_flag("--order") && rc.order.empty()) {
    std::fprintf(stderr, "%s: --order '': give the channels in poll order, e.g. gx,mx,gy,my,gz,mz (or drop --order)\n", me);
    return 2;
  }
  if (!rc.order.empty()) {
    if (const char* why = fw::parse_poll_order(rc.order, rc.cfg.seq)) {
      std::fprintf(stderr, "%s: --order '%s': %s\n", me, rc.order.c_str(), why);
      return 2;
    }
  } else if (rc.variant >= 1 && rc.variant <= 4) {
    rc.cfg.seq = fw::kTable1[rc.variant - 1];
  } else {
    std::fprintf(stderr, "%s: --variant must be 1..4\n", me);
    return 2;
  }
  for (const std::string& fs : rc.faults) {
    Fault f;
    if (const char* why = parse_fault(fs, f)) {
      std::fprintf(stderr, "%s: --fault '%s': %s\n", me, fs.c_str(), why);
      return 2;
    }
    rc.cfg.sc.faults.push_back(f);
  }
  if (rc.cfg.sc.has_timeline()) rc.cfg.frames = rc.cfg.sc.timeline_frames(rc.cfg.slot_s * rc.cfg.seq.count);
  if (rc.cfg.frames > 100000000ull) {
    std::fprintf(stderr, "%s: --frames must be at most 1e8\n", me);
    return 2;
  }
  if (!rc.calib_blob.empty()) {
    if (!read_bytes(rc.calib_blob, rc.cfg.calib_blob)) {
      std::fprintf(stderr, "%s: cannot read --calib-blob '%s'\n", me, rc.calib_blob.c_str());
      return 2;
    }
    if (rc.cfg.calib_blob.size() > fw::kCalibBlobMaxFile) {  // a blob is 300 bytes, a flash sector 4 KiB
      std::fprintf(stderr, "%s: --calib-blob '%s' is larger than %zu bytes: not a calibration blob\n", me,
                   rc.calib_blob.c_str(), fw::kCalibBlobMaxFile);
      return 2;
    }
    rc.cfg.use_calib_blob = true;
  }
  if (const char* why = check_run_config(rc.cfg)) {
    const bool dir = fw::validate(rc.cfg.dir, 60) == why;
    std::fprintf(stderr, "%s: %s%s\n", me, why,
                 dir ? " (--survey-settle-s, --survey-average-s, --dynamics-period-s, --ss-window-s)" : "");
    return 2;
  }
  return 0;
}

/// Every file a run writes by name, opened before the run (after every check).
struct RunFiles {
  OutFile samples, frames, raw, truth, blob, can, surveys, dynamics, plot_dat;
  std::string plot_dat_name;
  struct Entry {
    const char* option;
    const std::string* name;
    OutFile* file;
  };
  std::vector<Entry> all(const RunCli& rc) {
    return {{"--samples", &rc.samples, &samples},       {"--frames-out", &rc.frames_out, &frames},
            {"--raw-out", &rc.raw_out, &raw},           {"--truth", &rc.truth, &truth},
            {"--write-calib-blob", &rc.write_calib_blob, &blob}, {"--can-log", &rc.can_log, &can},
            {"--surveys-out", &rc.surveys_out, &surveys}, {"--dynamics-out", &rc.dynamics_out, &dynamics},
            {"--plot", &plot_dat_name, &plot_dat}};
  }
  /// The path check and the opening: 0, or 2 (reported; nothing created).
  int open(const RunCli& rc, const char* me) {
    plot_dat_name = rc.plot.empty() ? "" : rc.plot + ".dat";
    PathCheck paths;
    paths.input("--scenario", rc.scenario_file);
    paths.input("--calib-blob", rc.calib_blob);
    for (const Entry& e : all(rc)) paths.output(e.option, *e.name);
    if (!rc.plot.empty()) {
      paths.output("--plot", rc.plot);
      paths.output("--plot", rc.plot + ".gp");
    }
    if (const std::string clash = paths.conflict(); !clash.empty()) {
      std::fprintf(stderr, "%s: %s\n", me, clash.c_str());
      return 2;
    }
    for (const Entry& e : all(rc)) {
      std::string why;
      if (!e.name->empty() && !e.file->open(*e.name, why)) {
        std::fprintf(stderr, "%s: cannot create %s '%s': %s\n", me, e.option, e.name->c_str(), why.c_str());
        for (const Entry& o : all(rc)) o.file->discard();
        return 2;
      }
    }
    return 0;
  }
  /// Commits every opened file: "" or the first failure.
  std::string commit(const RunCli& rc) {
    std::vector<OutFile*> files;
    std::vector<std::string> options, names;
    for (const Entry& e : all(rc)) {
      files.push_back(e.file);
      options.emplace_back(e.option);
      names.push_back(*e.name);
    }
    return commit_all(files, options, names);
  }
};

/// The gnuplot script of --plot, written and run once the data file is complete.
int draw_plot(const RunCli& rc, const std::string& plot_dat, const char* me) {
  const std::string gp = rc.plot + ".gp";
  OutFile g;
  std::string why;
  if (!g.open(gp, why)) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", me, gp.c_str(), why.c_str());
    return 2;
  }
  std::fprintf(g.get(),
               "set terminal pngcairo size 1000,700 noenhanced\nset output '%s'\nset multiplot layout 2,1 title "
               "'%s, method %s'\nset grid\nw(x) = x > 180 ? x - 360 : x\nset ylabel 'toolface (deg, +-180)'\nplot '%s' using 1:(w($3)) with lines title "
               "'true', '' using 1:(w($2)) with points pt 7 ps 0.4 title 'measured'\nset xlabel 't (s)'\nset ylabel "
               "'error (deg)'\nplot '%s' using 1:4 with lines title 'toolface', '' using 1:5 with lines title "
               "'azimuth', '' using 1:6 with lines title 'inclination'\nunset multiplot\n",
               rc.plot.c_str(), to_string(rc.cfg.sc.profile), rc.method.c_str(), plot_dat.c_str(), plot_dat.c_str());
  if (!g.commit(why)) {
    std::fprintf(stderr, "%s: cannot write %s: %s\n", me, gp.c_str(), why.c_str());
    return 2;
  }
  if (!run_gnuplot(gp, false)) {
    std::fprintf(stderr, "%s: gnuplot failed (install gnuplot-nox); data in %s\n", me, plot_dat.c_str());
  } else {
    std::printf("plot: %s\n", rc.plot.c_str());
  }
  return 0;
}

}  // namespace

int run_main(RunCli& rc) {
  const char* me = "mwd-sim run";
  if (const int st = prepare_run(rc, me)) return st;
  RunFiles files;
  if (const int st = files.open(rc, me)) return st;
  const SensorModel sensors = make_sensor_model(rc.cfg.sc);
  if (files.blob.is_open()) {
    std::uint8_t blob[fw::kCalibBlobSize];
    const std::size_t n = fw::serialize_calibration(sensors.lab, blob, sizeof blob);
    static_cast<void>(std::fwrite(blob, 1, n, files.blob.get()));  // checked when committed
  }
  rc.cfg.samples_out = files.samples.get();
  rc.cfg.frames_out = files.frames.get();
  rc.cfg.raw_out = files.raw.get();
  rc.cfg.surveys_out = files.surveys.get();
  rc.cfg.dynamics_out = files.dynamics.get();
  rc.cfg.stop = stop_signal;
  std::FILE* plot_data = files.plot_dat.get();
  if (plot_data) std::fprintf(plot_data, "# t_s tf_deg tf_true_deg tf_err_deg azi_err_deg inc_err_deg\n");
  const bool table = rc.format == "table";
  if (table) write_table_header(stdout);
  fw::SamplerCounters live{};
  std::unique_ptr<CanLogWriter> can_log;
  if (files.can.is_open()) {
    rc.cfg.live_counters = &live;
    can_log = std::make_unique<CanLogWriter>(files.can.get(), static_cast<std::uint8_t>(rc.can_node), rc.can_iface,
                                             rc.cfg.sc, rc.cfg.slot_s * rc.cfg.seq.count);
    rc.cfg.on_survey = [&](const fw::SurveyRecord& s) { can_log->on_survey(s); };
    rc.cfg.on_dynamics = [&](const fw::DynamicsRecord& d) { can_log->on_dynamics(d); };
  }
  RunResult result;
  const char* why = run_scenario(rc.cfg, result, [&](const fw::FrameResult& r, const Truth& tr) {
    if (can_log) can_log->on_frame(r, live, !(r.flags & algo::kFlagUncalibrated));
    if (table) write_table_row(stdout, r);
    if (plot_data)
      std::fprintf(plot_data, "%.6f %.5f %.5f %.5f %.5f %.5f\n", r.t_s(), r.tf_deg,
                   (r.tf_type == algo::ToolfaceType::kGravity ? tr.gtf_rad : tr.mtf_rad) * 57.29577951308232,
                   tf_error_deg(r, tr), azi_error_deg(r, tr), inc_error_deg(r, tr));
  });
  if (why) {  // checked before the outputs were opened: not reached; the outputs stay as they were
    std::fprintf(stderr, "%s: %s\n", me, why);
    return 2;
  }
  if (!result.calibrated) std::fprintf(stderr, "%s: %s; running on identity calibration, frames flagged UNCALIBRATED\n", me, result.calib_status.c_str());
  if (files.truth.is_open()) write_truth_json(files.truth.get(), rc.cfg, sensors);
  // A stopped run keeps what it wrote; its truth would describe frames never run.
  if (result.stopped_by != 0) files.truth.discard();
  if (const std::string failed = files.commit(rc); !failed.empty()) {
    std::fprintf(stderr, "%s: cannot write %s\n", me, failed.c_str());
    return 2;
  }
  if (result.stopped_by != 0) {
    std::fprintf(stderr, "%s: stopped by %s after %llu frames; the outputs hold them\n", me, stop_signal_name(),
                 static_cast<unsigned long long>(result.err.frames));
    return 128 + result.stopped_by;
  }
  if (rc.format == "summary") print_summary(stdout, rc, result);
  if (!rc.plot.empty()) return draw_plot(rc, files.plot_dat_name, me);
  return 0;
}

}  // namespace mwd::sim
