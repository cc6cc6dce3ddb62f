// mwd-soak: a long run of the whole firmware loop (simulated probe → ADC codes → sampler → front
// end → pipeline with the default method → solution → QC) that checks, while it runs, what a probe
// down the hole for days must keep true:
//   - memory flat: no allocation in the frame loop (operator new counted), heap in use constant
//     (mallinfo2), resident set size sampled at every report;
//   - counters consistent: every frame in comes out once, in order; sampler counters equal what
//     the injected faults predict, conversion by conversion;
//   - no flag without a cause: one fault of each kind (stuck, drop, saturate, spike, late,
//     brown-out) is injected at a known window; every flag raised outside those windows (plus a
//     margin for the STUCK run length and the correction's latency) is a failure, and each window
//     must raise its own flag;
//   - every angle finite.
// Exit status: 0 every check held, 1 a check failed (each failure on stderr), 2 usage error (or an
// exception, reported on stderr), 128 + the signal: stopped by SIGINT or SIGTERM (the end checks
// not run).
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "mwd/algo/flags.hpp"
#include "mwd/fw/text.hpp"
#include "mwd/sim/cli.hpp"
#include "mwd/sim/out_file.hpp"
#include "mwd/sim/run.hpp"

// ---- allocation counter (this binary only) ----
// Replacement operators new and delete have to sit on malloc and free: the two calls below carry a
// NOLINT(cppcoreguidelines-no-malloc).
namespace {
std::atomic<std::uint64_t> g_allocs{0};
void* counted_alloc_nothrow(std::size_t n) noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);  // NOLINT(cppcoreguidelines-no-malloc): this is operator new
}
void* counted_alloc(std::size_t n) {
  if (void* p = counted_alloc_nothrow(n)) return p;
  throw std::bad_alloc();
}
void release(void* p) noexcept { std::free(p); }  // NOLINT(cppcoreguidelines-no-malloc): this is operator delete
}  // namespace
void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t& /*tag*/) noexcept { return counted_alloc_nothrow(n); }
void* operator new[](std::size_t n, const std::nothrow_t& /*tag*/) noexcept { return counted_alloc_nothrow(n); }
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t /*size*/) noexcept { release(p); }
void operator delete[](void* p, std::size_t /*size*/) noexcept { release(p); }

namespace {

namespace algo = mwd::algo;
namespace fw = mwd::fw;
namespace sim = mwd::sim;
using algo::Channel;

/// Resident set size: the second field of /proc/self/statm ("size resident shared ..." in pages);
/// 0 when it cannot be read.
long rss_kB() {
  char line[256] = {};
  bool got = false;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    got = std::fgets(line, sizeof line, f) != nullptr;
    static_cast<void>(std::fclose(f));  // read only
  }
  if (!got) return 0;
  const char* const end = line + std::char_traits<char>::length(line);
  long pages_total = 0, pages_rss = 0;
  const auto [p1, e1] = std::from_chars(line, end, pages_total);
  if (e1 != std::errc() || p1 == end || *p1 != ' ') return 0;
  const auto [p2, e2] = std::from_chars(p1 + 1, end, pages_rss);
  if (e2 != std::errc()) return 0;
  return pages_rss * (sysconf(_SC_PAGESIZE) / 1024);
}

std::size_t heap_in_use_B() { return mallinfo2().uordblks; }

constexpr std::uint32_t kQcFlags = algo::kFlagGTotal | algo::kFlagBTotal | algo::kFlagDip;

struct Window {
  sim::Fault fault;
  std::uint32_t primary = 0;  ///< the flag this fault must raise
  std::uint32_t allowed = 0;  ///< every flag it may cause (its consequences downstream)
  std::uint64_t conversions = 0;  ///< conversions of its channel inside it (predicted)
  bool seen = false;
};

std::string flag_text(std::uint32_t flags) {
  fw::Line<400> l;
  l.flag_names(flags);
  return l.c_str();
}

struct Options {
  std::uint64_t frames = 1'000'000;
  std::uint64_t report_every = 0;
  std::string method = "auto";
  std::string scalar = "double";
  std::string profile = "sine";
  bool no_faults = false;
  std::uint64_t seed = 1;
  double ref_btotal_error_nT = 0;
};

int soak_main(int argc, char** argv) {
  CLI::App app{"mwd-soak: a long run of the whole firmware loop on the simulated probe, checking memory, "
               "counters, flags and finiteness as it goes"};
  Options o;
  app.add_option("--frames", o.frames, "Frames to run, at least 100 (2000 with the fault windows; the README's soak: 100000000)")->capture_default_str()
      ->check(CLI::Range(std::uint64_t{100}, std::uint64_t{10'000'000'000}));
  app.add_option("--report-every", o.report_every, "Print a progress line every this many frames (0: frames/10)")
      ->capture_default_str();
  sim::add_method_option(&app, o.method);
  app.add_option("--scalar", o.scalar, "Arithmetic of the pipeline: double|float|fixed (Q31.32)")
      ->check(CLI::IsMember({"double", "float", "fixed"}))
      ->capture_default_str();
  app.add_option("--profile", o.profile, "Toolface motion: static|sine|two_sine|rotate|stick_slip")
      ->check(CLI::IsMember({"static", "sine", "two_sine", "rotate", "stick_slip"}))
      ->capture_default_str();
  app.add_flag("--no-faults", o.no_faults, "Inject no fault: then any flag at all is a failure");
  app.add_option("--seed", o.seed, "Random seed (noise)")->capture_default_str();
  app.add_option("--ref-btotal-error-nT", o.ref_btotal_error_nT,
                 "Give the probe a reference B-total this far off (nT): its B_TOTAL flags then have no fault "
                 "behind them, and the soak must say so")
      ->capture_default_str()
      ->check(CLI::Range(-20000.0, 20000.0));
  app.footer(
      "Scenario: the run defaults (sine torsion 30 deg at 2 Hz, inc 45, azi 120, 1 ms slots, variant 1), sensor\n"
      "noise on, no residual calibration errors (their QC flags would have no single cause). Faults, one\n"
      "window each at 1/7 .. 6/7 of the run: stuck gy, drop mx, saturate gz, spike my, late gx, brownout.\n"
      "Exit status: 0 all checks held; 1 a check failed (listed on stderr); 2 usage error;\n"
      "130/143 stopped by SIGINT/SIGTERM (within a frame; the end checks not run).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  sim::RunConfig cfg;
  cfg.keep_records = false;  // the records would grow a vector in the frame loop
  if (!fw::method_from_name(o.method, cfg.pipe.method)) {
    std::fprintf(stderr, "mwd-soak: unknown --method '%s' (see --help)\n", o.method.c_str());
    return 2;
  }
  sim::profile_from_name(o.profile, cfg.sc.profile);
  cfg.scalar = o.scalar == "float" ? sim::ScalarType::kFloat
               : o.scalar == "fixed" ? sim::ScalarType::kFixed
                                     : sim::ScalarType::kDouble;
  cfg.sc.sensor_errors = false;
  cfg.sc.seed = o.seed;
  cfg.frames = o.frames;
  cfg.ref_btotal_error_nT = o.ref_btotal_error_nT;
  if (o.report_every == 0) o.report_every = o.frames >= 10 ? o.frames / 10 : 1;
  // Each fault window must hold enough frames to raise its flag (STUCK needs 16 identical codes).
  constexpr std::uint64_t kMinFramesWithFaults = 2000;
  if (!o.no_faults && o.frames < kMinFramesWithFaults) {
    std::fprintf(stderr, "mwd-soak: --frames must be at least %llu with fault windows (or add --no-faults)\n",
                 static_cast<unsigned long long>(kMinFramesWithFaults));
    return 2;
  }

  const std::int64_t slot_ns = std::llround(cfg.slot_s * 1e9);
  const std::int64_t frame_ns = slot_ns * cfg.seq.count;
  const double run_s = static_cast<double>(o.frames) * 1e-9 * static_cast<double>(frame_ns);

  std::vector<Window> windows;
  if (!o.no_faults) {
    using K = sim::FaultKind;
    const double len = std::min(0.5, run_s / 20);
    const struct {
      K kind;
      Channel c;
      std::uint32_t primary, extra;
    } plan[] = {
        {K::kStuck, Channel::gy, algo::kFlagStuck, 0},
        {K::kDrop, Channel::mx, algo::kFlagMissing, algo::kFlagMInvalid | algo::kFlagAziUndefined},
        // A code held at the rail is also beyond the physical envelope and identical frame after frame.
        {K::kSaturate, Channel::gz, algo::kFlagSaturated, algo::kFlagSpike | algo::kFlagStuck},
        {K::kSpike, Channel::my, algo::kFlagSpike, 0},
        {K::kLate, Channel::gx, algo::kFlagLate, 0},
        // The frame in which the supply steps: the channels converted before the step are scaled by
        // the ratio of the supply converted after it, so they can leave the envelope once.
        {K::kBrownout, Channel::vsup, algo::kFlagBrownout, algo::kFlagSpike},
    };
    for (std::size_t i = 0; i < std::size(plan); ++i) {
      Window w;
      w.fault.kind = plan[i].kind;
      w.fault.channel = plan[i].c;
      w.fault.t0_s = run_s * static_cast<double>(i + 1) / 7.0;
      w.fault.t1_s = w.fault.t0_s + len;
      w.primary = plan[i].primary;
      w.allowed = plan[i].primary | plan[i].extra | kQcFlags | algo::kFlagCorrection;
      // Conversions of the channel inside the window, instant by instant as the model sees them.
      const int k = cfg.seq.position(plan[i].c);
      const auto n0 = static_cast<std::int64_t>(std::floor(w.fault.t0_s * 1e9 / static_cast<double>(frame_ns))) - 1;
      for (std::int64_t n = std::max<std::int64_t>(0, n0); n < static_cast<std::int64_t>(o.frames); ++n) {
        const double t = static_cast<double>(n * frame_ns + k * slot_ns) * 1e-9;
        if (t >= w.fault.t1_s) break;
        if (t >= w.fault.t0_s) ++w.conversions;
      }
      if (plan[i].kind == K::kSpike) w.conversions = w.conversions ? 1 : 0;
      windows.push_back(w);
      cfg.sc.faults.push_back(w.fault);
    }
  }
  // STUCK needs 16 identical codes and may outlast the window by a few noisy frames; the tracker
  // holds 2 frames and its window spans 6: 32 frames either side covers every consequence.
  const double margin_s = 32.0 * 1e-9 * static_cast<double>(frame_ns);

  std::printf("mwd-soak: %llu frames (%.0f s simulated), method %s, scalar %s, profile %s, %zu fault windows\n",
              static_cast<unsigned long long>(o.frames), run_s, o.method.c_str(), o.scalar.c_str(), o.profile.c_str(),
              windows.size());
  std::fflush(stdout);

  std::vector<std::string> failures;
  auto fail = [&](std::string why) {
    if (failures.size() < 20) std::fprintf(stderr, "mwd-soak: FAIL %s\n", why.c_str());
    failures.push_back(std::move(why));
  };

  std::uint64_t seen = 0, flagged = 0, non_finite = 0, loop_allocs = 0;
  std::uint32_t next_seq = 0;
  std::uint64_t allocs_mark = 0;
  std::size_t heap_mark = 0;
  long rss_first = 0, rss_max = 0, rss_last = 0;
  std::size_t heap_min = 0, heap_max = 0;
  const auto t_start = std::chrono::steady_clock::now();
  fw::SamplerCounters live{};
  cfg.live_counters = &live;

  auto report = [&](bool final_line) {
    const long rss = rss_kB();
    const std::size_t heap = heap_in_use_B();
    if (rss_first == 0) {
      rss_first = rss;
      heap_min = heap_max = heap;
    }
    rss_max = std::max(rss_max, rss);
    rss_last = rss;
    heap_min = std::min(heap_min, heap);
    heap_max = std::max(heap_max, heap);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    std::printf("%s frames %llu, rss_kB %ld, heap_in_use_B %zu, allocations_in_loop %llu, flagged %llu, "
                "%.0f kframes/s\n",
                final_line ? "end  " : "soak ", static_cast<unsigned long long>(seen), rss,
                heap, static_cast<unsigned long long>(loop_allocs), static_cast<unsigned long long>(flagged),
                el > 0 ? static_cast<double>(seen) / el / 1e3 : 0.0);
    std::fflush(stdout);
  };

  auto observe = [&](const fw::FrameResult& r, const sim::Truth&) {
    if (seen == 1) {  // after the first frame: everything the loop needs exists
      allocs_mark = g_allocs.load();
      heap_mark = heap_in_use_B();
    }
    ++seen;
    if (r.seq != next_seq) fail("frame seq " + std::to_string(r.seq) + " where " + std::to_string(next_seq) + " was due");
    next_seq = r.seq + 1;
    if (!(std::isfinite(r.inc_deg) && std::isfinite(r.azi_deg) && std::isfinite(r.tf_deg) &&
          std::isfinite(r.gtotal_g) && std::isfinite(r.btotal_nT) && std::isfinite(r.dip_deg))) {
      ++non_finite;
      fail("non-finite value in frame " + std::to_string(r.seq));
    }
    if (r.flags != 0) {
      ++flagged;
      std::uint32_t allowed = 0;
      for (Window& w : windows) {
        if (r.t_s() >= w.fault.t0_s - margin_s && r.t_s() < w.fault.t1_s + margin_s) {
          allowed |= w.allowed;
          if (r.flags & w.primary) w.seen = true;
        }
      }
      if (r.flags & ~allowed)
        fail("frame " + std::to_string(r.seq) + " at t " + std::to_string(r.t_s()) + " s: flag " +
             flag_text(r.flags & ~allowed) + " without a cause");
    }
    if (seen > 1 && seen % o.report_every == 0) {
      loop_allocs = g_allocs.load() - allocs_mark;
      report(false);
    }
  };

  // Once before the loop: whatever reading /proc the first time keeps allocated (stdio, locale)
  // is then not counted as growth.
  (void)rss_kB();
  (void)heap_in_use_B();
  // Baselines in case fewer than two frames come out; the first frame out resets them.
  allocs_mark = g_allocs.load();
  heap_mark = heap_in_use_B();
  sim::RunResult res;
  cfg.stop = sim::stop_signal;
  if (const char* why = sim::run_scenario(cfg, res, observe)) {
    std::fprintf(stderr, "mwd-soak: %s\n", why);
    return 2;
  }
  loop_allocs = g_allocs.load() - allocs_mark;
  const std::size_t heap_end = heap_in_use_B();
  report(true);
  if (res.stopped_by != 0) {  // the end checks need the whole run
    std::fprintf(stderr, "mwd-soak: stopped by %s after %llu of %llu frames; %zu checks failed so far, the end checks not run\n",
                 sim::stop_signal_name(), static_cast<unsigned long long>(seen), static_cast<unsigned long long>(o.frames),
                 failures.size());
    return 128 + res.stopped_by;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  // ---- the checks at the end ----
  const fw::SamplerCounters& c = res.counters;
  std::uint64_t want_dropped = 0, want_late = 0, want_sat = 0;
  for (const Window& w : windows) {
    if (w.fault.kind == sim::FaultKind::kDrop) want_dropped += w.conversions;
    if (w.fault.kind == sim::FaultKind::kLate) want_late += w.conversions;
    if (w.fault.kind == sim::FaultKind::kSaturate) want_sat += w.conversions;
    if (!w.seen) fail(std::string("fault ") + sim::to_string(w.fault.kind) + " raised no " + flag_text(w.primary));
  }
  auto expect = [&](const char* what, std::uint64_t got, std::uint64_t want) {
    if (got != want) fail(std::string(what) + " " + std::to_string(got) + ", expected " + std::to_string(want));
  };
  expect("frames out", seen, o.frames);
  expect("sampler frames", c.frames, o.frames);
  expect("conversions", c.conversions, o.frames * cfg.seq.count - want_dropped);
  expect("dropped", c.dropped, want_dropped);
  expect("late", c.late, want_late);
  expect("saturated", c.saturated, want_sat);
  expect("overruns", c.overruns, 0);
  expect("resyncs", c.resyncs, 0);
  expect("clock_jumps", c.clock_jumps, 0);
  expect("non-finite frames", non_finite, 0);
  expect("allocations in the frame loop", loop_allocs, 0);
  if (heap_end != heap_mark)
    fail("heap in use " + std::to_string(heap_end) + " B at the end, " + std::to_string(heap_mark) + " B after frame 1");
  // Resident set: pages first touched late (stdio buffers, the stack) are allowed 256 kB.
  if (rss_max - rss_first > 256)
    fail("resident set grew " + std::to_string(rss_max - rss_first) + " kB after the first report");

  std::printf("counters: frames %llu, conversions %llu, dropped %llu (predicted %llu), late %llu (%llu), "
              "saturated %llu (%llu), overruns %llu, resyncs %llu, clock_jumps %llu\n",
              static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.conversions),
              static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(want_dropped),
              static_cast<unsigned long long>(c.late), static_cast<unsigned long long>(want_late),
              static_cast<unsigned long long>(c.saturated), static_cast<unsigned long long>(want_sat),
              static_cast<unsigned long long>(c.overruns), static_cast<unsigned long long>(c.resyncs),
              static_cast<unsigned long long>(c.clock_jumps));
  std::printf("memory: rss_kB first %ld, max %ld, last %ld; heap_in_use_B after frame 1 %zu, end %zu; "
              "allocations in the loop %llu\n",
              rss_first, rss_max, rss_last, heap_mark, heap_end, static_cast<unsigned long long>(loop_allocs));
  std::printf("flags: %llu frames flagged, all inside the %zu fault windows (+/- 32 frames); non-finite %llu\n",
              static_cast<unsigned long long>(flagged), windows.size(), static_cast<unsigned long long>(non_finite));
  std::printf("errors: RMS inc %.4f, azi %.4f, tf %.4f deg over %llu frames\n", res.err.inc.rms(), res.err.azi.rms(),
              res.err.tf.rms(), static_cast<unsigned long long>(res.err.inc.n));
  std::printf("%s: %zu failed checks, %.1f s wall\n", failures.empty() ? "PASS" : "FAIL", failures.size(), wall_s);
  return failures.empty() ? 0 : 1;
}

}  // namespace

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  mwd::sim::install_stop_handlers();
  try {
    return mwd::sim::check_stdout("mwd-soak", soak_main(argc, argv));  // e.g. > /dev/full
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-soak: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-soak: unknown exception\n");
  }
  return 2;
}
