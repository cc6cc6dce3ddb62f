// mwd-decode-bench: decoder throughput on a generated candump file (Google Benchmark).
// Writes N frames of the probe's traffic (default 2 000 000; --frames=N before the benchmark
// flags) to a temporary file once, then decodes it with the same code as `mwd-decode --candump`
// (line reader → candump parser → bus clock → id lookup, length/CRC/counter checks → every signal
// to its physical value), single-threaded. BM_DecodeCandumpFile stops there; BM_Format/<format>
// also formats every frame (and the survey / dynamics records) as `mwd-decode --format <format>`
// does, into memory (a 64 KB buffer emptied when full, as mwd-decode's before each write).
// Reports frames/s as the "frames_per_second" counter.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "mwd/fw/can/schedule.hpp"
#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/reader.hpp"
#include "mwd/surface/survey.hpp"

namespace {

using namespace mwd;

std::size_t g_frames = 2000000;
std::string g_path;

/// A survey record (the six MWD_SurveyRec* of node 3, SurveyNumber `number`) after rec's time, so
/// the WITS format has records to write; returns the frames written.
std::size_t write_survey_record(std::FILE* f, surface::CandumpRecord& rec, std::uint32_t number) {
  using fw::can::Msg;
  char line[128];
  std::size_t n = 0;
  for (const Msg m : {Msg::kSurveyRecAngles, Msg::kSurveyRecToolface, Msg::kSurveyRecField,
                      Msg::kSurveyRecSpread, Msg::kSurveyRecTime, Msg::kSurveyRecQc}) {
    const fw::can::MessageDef& d = fw::can::def(m);
    std::vector<double> phys(d.nsig, 0.0);
    phys[2] = number;  // SurveyNumber: the first signal after the E2E pair
    rec.frame = fw::can::pack(m, 3, static_cast<std::uint8_t>(number & 15u), phys.data(), phys.size());
    rec.t_us += 1;
    const std::size_t len = surface::format_candump_line(rec, line, sizeof line);
    line[len] = '\n';
    if (std::fwrite(line, 1, len + 1, f) != len + 1)
      throw std::runtime_error("cannot write the benchmark log");
    ++n;
  }
  return n;
}

void make_log() {
  char tmpl[] = "/tmp/mwd_decode_bench_XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) std::abort();
  g_path = tmpl;
  std::FILE* f = fdopen(fd, "wb");
  fw::can::TxQueue<64> q;
  fw::can::Scheduler<64> sched(3, fw::can::Rates{});
  fw::FrameResult r;
  fw::can::Health h;
  surface::CandumpRecord rec;
  static_cast<void>(std::snprintf(rec.iface, sizeof rec.iface, "can0"));  // fits
  char line[128];
  std::size_t n = 0;
  std::int64_t t_ns = 0;
  while (n < g_frames) {
    t_ns += 1000000;  // 1 ms ticks
    r.seq++;
    r.tf_deg = static_cast<double>(r.seq % 36000) * 0.01;
    r.inc_deg = 45.0;
    r.azi_deg = 120.0;
    r.gtotal_g = 1.0;
    r.btotal_nT = 50000;
    r.dip_deg = 60;
    sched.tick(t_ns, &r, h, nullptr, q);
    fw::can::Frame fr;
    while (q.pop(fr) && n < g_frames) {
      rec.frame = fr;
      rec.t_us = 1700000000000000LL + t_ns / 1000 + static_cast<std::int64_t>(n % 1000);
      const std::size_t len = surface::format_candump_line(rec, line, sizeof line);
      line[len] = '\n';
      if (std::fwrite(line, 1, len + 1, f) != len + 1)
        throw std::runtime_error("cannot write the benchmark log");
      ++n;
    }
    if (r.seq % 1000 == 0) n += write_survey_record(f, rec, static_cast<std::uint32_t>(r.seq / 1000));
  }
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write the benchmark log");
}

void BM_DecodeCandumpFile(benchmark::State& state) {
  std::uint64_t frames = 0;
  double sink = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop variable is
                          // unused by design
    std::FILE* f = std::fopen(g_path.c_str(), "rb");
    surface::LineReader reader(f);
    surface::Decoder dec;
    surface::CandumpRecord rec;
    surface::TimeJudge clock;
    std::string_view line;
    bool too_long = false;
    auto decode = [&](const surface::CandumpRecord& r, bool time_jump) {
      const surface::Decoded d = dec.decode(r, time_jump);
      if (d.has_signals)
        for (std::uint8_t i = 0; i < d.msg->nsig; ++i) sink += fw::can::unpack(*d.msg, i, r.frame);
      ++frames;
    };
    while (reader.next(line, too_long)) {
      const char* why = nullptr;
      if (surface::parse_candump_line(line, rec, why) != surface::LineKind::kFrame) continue;
      clock.feed(rec, decode);
    }
    clock.finish(decode);
    static_cast<void>(std::fclose(f));  // read only
    if (dec.stats().by_status[0] != dec.stats().frames) state.SkipWithError("frames not ok");
  }
  benchmark::DoNotOptimize(sink);
  state.counters["frames_per_second"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeCandumpFile)->Unit(benchmark::kMillisecond)->MinTime(2.0);

enum Format : std::int64_t { kNone, kTable, kCsv, kJsonl, kWits };

/// One frame to text as mwd-decode's Session does for --format f.
struct Formatter {
  Format f;
  surface::Decoder dec;
  surface::SurveyAssembler surveys;
  surface::DynamicsAssembler dynamics;
  surface::LiveTable table;
  std::string out, rec;
  std::uint64_t bytes = 0;

  void frame(const surface::CandumpRecord& r, bool time_jump) {
    const surface::Decoded d = dec.decode(r, time_jump);
    if (f == kJsonl) surface::append_jsonl(out, r, d);
    if (f == kCsv) surface::append_csv(out, r, d);
    if (f == kTable) table.feed(r, d);
    surface::SurveyRecord sv;
    if (surveys.feed(r, d, sv)) {
      if (f == kJsonl) surface::append_survey_jsonl(out, r, sv);
      if (f == kCsv) surface::append_survey_csv(out, r, sv);
      if (f == kTable) table.feed(sv);
      if (f == kWits) {
        rec.clear();
        surface::append_wits07(rec, sv);
        out += rec;
      }
    }
    surface::DynamicsRecord dy;
    if (dynamics.feed(r, d, dy)) {
      if (f == kJsonl) surface::append_dynamics_jsonl(out, r, dy);
      if (f == kCsv) surface::append_dynamics_csv(out, r, dy);
      if (f == kTable) table.feed(dy);
    }
    if (out.size() > (1u << 16)) drain();
  }
  void drain() {
    bytes += out.size();
    benchmark::DoNotOptimize(out.data());
    out.clear();
  }
};

void BM_Format(benchmark::State& state, Format format) {
  std::uint64_t frames = 0, bytes = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop variable is
                          // unused by design
    std::FILE* f = std::fopen(g_path.c_str(), "rb");
    surface::LineReader reader(f);
    Formatter fm{format, {}, {}, {}, {}, {}, {}, 0};
    if (fm.f == kCsv) surface::append_csv_header(fm.out);
    surface::TimeJudge clock;
    surface::CandumpRecord rec;
    std::string_view line;
    bool too_long = false;
    auto decode = [&](const surface::CandumpRecord& r, bool time_jump) { fm.frame(r, time_jump); };
    while (reader.next(line, too_long)) {
      const char* why = nullptr;
      if (surface::parse_candump_line(line, rec, why) != surface::LineKind::kFrame) continue;
      clock.feed(rec, decode);
      ++frames;
    }
    clock.finish(decode);
    if (fm.f == kTable) fm.table.render(fm.out, fm.dec.stats());
    fm.drain();
    bytes += fm.bytes;
    static_cast<void>(std::fclose(f));  // read only
    if (fm.dec.stats().by_status[0] != fm.dec.stats().frames) state.SkipWithError("frames not ok");
  }
  state.counters["frames_per_second"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["output_bytes_per_frame"] =
      benchmark::Counter(frames ? static_cast<double>(bytes) / static_cast<double>(frames) : 0.0);
}
BENCHMARK_CAPTURE(BM_Format, none, kNone)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Format, table, kTable)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Format, csv, kCsv)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Format, jsonl, kJsonl)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Format, wits, kWits)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

static int tool_main(int argc, char** argv) {
  int out = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--frames=", 9) == 0) {
      g_frames = std::strtoull(argv[i] + 9, nullptr, 10);
    } else {
      argv[out++] = argv[i];
    }
  }
  argc = out;
  make_log();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  static_cast<void>(std::remove(g_path.c_str()));  // a temporary file: best effort
  return 0;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  try {
    return tool_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-decode-bench: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-decode-bench: unknown exception\n");
  }
  return 2;
}
