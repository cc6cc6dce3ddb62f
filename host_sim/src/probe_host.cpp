// mwd-probe-host: the MCU images' frame processing (fw::Probe, the board's scalar) on the host,
// fed a raw-frame log (fw/raw_log.hpp) such as the one an image writes under QEMU. The MCU tests
// (tests/mcu/) compare the image's frames, CAN log and result hash with this program's: the
// same codes and timestamps through the same code, compiled for x86-64 instead of Cortex-M.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "code_table.hpp"
#include "table_setup.hpp"
#include "mwd/board/cortex_m0.hpp"
#include "mwd/board/cortex_m4f.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/probe.hpp"
#include "mwd/fw/raw_log.hpp"

namespace {

namespace fw = mwd::fw;

struct FileOut {
  std::FILE* frames_file = nullptr;
  std::FILE* can_file = nullptr;
  bool write_failed = false;  ///< a write to one of the files failed (reported at the end)
  void frame(const fw::FrameResult& r) {
    if (!frames_file) return;
    fw::Line<192> l;
    fw::format_frame_row(r, l);
    if (std::fputs(l.c_str(), frames_file) < 0) write_failed = true;
  }
  void can(std::int64_t t_ns, const fw::can::Frame& f) {
    if (!can_file) return;
    fw::Line<96> l;
    fw::format_candump(t_ns, "can0", f, l);
    if (std::fputs(l.c_str(), can_file) < 0) write_failed = true;
  }
};

/// Parses one raw-log row; false (with `why`) if it is not one.
bool parse_raw_row(const char* line, fw::RawFrame& r, std::string& why) {
  const char* p = line;
  auto next_int = [&](long long& v) {
    errno = 0;
    char* end = nullptr;
    v = std::strtoll(p, &end, 10);
    if (end == p || errno != 0) return false;
    p = end;
    if (*p == ',') ++p;
    else if (*p != '\n' && *p != '\r' && *p != '\0') return false;
    return true;
  };
  long long v = 0;
  if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) {
    why = "bad seq";
    return false;
  }
  r.seq = static_cast<std::uint32_t>(v);
  if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) {
    why = "bad flags";
    return false;
  }
  r.flags = static_cast<std::uint32_t>(v);
  if (!next_int(v) || v < 0 || v > 255) {
    why = "bad present mask";
    return false;
  }
  r.present = static_cast<std::uint8_t>(v);
  for (std::size_t i = 0; i < mwd::algo::kNumChannels; ++i) {
    if (!next_int(v) || v < -2147483648LL || v > 2147483647LL) {
      why = "bad code";
      return false;
    }
    r.code[i] = static_cast<std::int32_t>(v);
    if (!next_int(v)) {
      why = "bad t_ns";
      return false;
    }
    r.t_ns[i] = static_cast<std::int64_t>(v);
    if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) {
      why = "bad channel flags";
      return false;
    }
    r.ch_flags[i] = static_cast<std::uint32_t>(v);
  }
  return true;
}

template <class T>
int run(const fw::BoardConfig& board, const char* core, fw::Method method, std::FILE* in, FileOut& out,
        const std::vector<std::uint8_t>& blob) {
  using namespace mwd::app;
  mwd::algo::Calibration<T> cal = mwd::algo::Calibration<T>::identity();
  const fw::BlobStatus st = fw::deserialize_calibration<T>(blob.data(), blob.size(), cal);
  const bool calibrated = st == fw::BlobStatus::kOk;
  if (!calibrated) {
    cal = mwd::algo::Calibration<T>::identity();
    std::fprintf(stderr, "mwd-probe-host: calibration blob refused (%s): running uncalibrated\n", fw::to_string(st));
  }
  const fw::ProbeSetup setup = table::probe_setup(method);
  fw::Probe<T> probe(board, cal, calibrated, setup);
  if (out.frames_file && std::fputs(fw::kFramesCsvHeader, out.frames_file) < 0) out.write_failed = true;

  char line[1024];
  std::uint64_t lineno = 0, rows = 0;
  fw::SamplerCounters counters{};
  while (std::fgets(line, sizeof line, in)) {
    ++lineno;
    if (lineno == 1 && std::strncmp(line, "seq,", 4) == 0) continue;
    if (line[0] == '#' || line[0] == '\n') continue;
    if (!std::strchr(line, '\n') && !std::feof(in)) {
      std::fprintf(stderr, "mwd-probe-host: line %llu: longer than %zu bytes; not a raw-frame log\n",
                   static_cast<unsigned long long>(lineno), sizeof line - 1);
      return 2;
    }
    fw::RawFrame r;
    std::string why;
    if (!parse_raw_row(line, r, why)) {
      std::fprintf(stderr, "mwd-probe-host: line %llu: %s; not a raw-frame log row\n",
                   static_cast<unsigned long long>(lineno), why.c_str());
      return 2;
    }
    ++counters.frames;
    probe.process(r, counters, out);
    ++rows;
  }
  probe.finish(out);
  std::printf("result_hash %s %s %016llX\n", core, fw::to_string(method).data(),
              static_cast<unsigned long long>(probe.hash()));
  std::printf("frames %s %s %llu\n", core, fw::to_string(method).data(),
              static_cast<unsigned long long>(probe.frames_out()));
  return 0;
}

}  // namespace

static int tool_main(int argc, char** argv) {
  CLI::App app{
      "mwd-probe-host: the MCU images' frame processing on the host, fed a raw-frame log\n"
      "(seq,flags,present,<ch>_code,<ch>_t_ns,<ch>_flags...; written by the images and by mwd-sim run --raw-out)"};
  std::string board = "cortex-m4f", method_name = "auto", raw = "-", frames_out, can_log, blob_path;
  app.add_option("--board", board, "Board whose table and scalar to use: cortex-m4f (float) | cortex-m0 (fixed)")
      ->check(CLI::IsMember({"cortex-m4f", "cortex-m0"}))
      ->capture_default_str();
  std::string names;
  for (const auto& e : fw::kMethodNames) names += (names.empty() ? "" : "|") + std::string(e.name);
  app.add_option("--method", method_name, "Correction method: " + names)->capture_default_str();
  app.add_option("--raw", raw, "Raw-frame log, or - for stdin")->capture_default_str();
  app.add_option("--frames-out", frames_out, "Write the frames CSV here");
  app.add_option("--can-log", can_log, "Write the CAN frames (candump -L) here");
  app.add_option("--calib-blob", blob_path, "Calibration blob (default: the one in the images' code table)");
  CLI11_PARSE(app, argc, argv);

  fw::Method method{};
  if (!fw::method_from_name(method_name, method)) {
    std::fprintf(stderr, "mwd-probe-host: unknown --method '%s' (one of %s)\n", method_name.c_str(), names.c_str());
    return 2;
  }
  std::vector<std::uint8_t> blob(std::begin(mwd::app::table::kCalibBlob), std::end(mwd::app::table::kCalibBlob));
  if (!blob_path.empty()) {
    std::FILE* bf = std::fopen(blob_path.c_str(), "rb");
    if (!bf) {
      std::fprintf(stderr, "mwd-probe-host: cannot open --calib-blob '%s'\n", blob_path.c_str());
      return 2;
    }
    blob.assign(4096, 0);
    blob.resize(std::fread(blob.data(), 1, blob.size(), bf));
    static_cast<void>(std::fclose(bf));  // read only: nothing is lost if closing fails
  }
  std::FILE* in = raw == "-" ? stdin : std::fopen(raw.c_str(), "r");
  if (!in) {
    std::fprintf(stderr, "mwd-probe-host: cannot open --raw '%s'\n", raw.c_str());
    return 2;
  }
  FileOut out;
  if (!frames_out.empty() && !(out.frames_file = std::fopen(frames_out.c_str(), "w"))) {
    std::fprintf(stderr, "mwd-probe-host: cannot create --frames-out '%s'\n", frames_out.c_str());
    return 2;
  }
  if (!can_log.empty() && !(out.can_file = std::fopen(can_log.c_str(), "w"))) {
    std::fprintf(stderr, "mwd-probe-host: cannot create --can-log '%s'\n", can_log.c_str());
    return 2;
  }
  const int rc = board == "cortex-m0"
                     ? run<mwd::board::cortex_m0::Scalar>(mwd::board::cortex_m0::kBoard, "cortex-m0", method, in, out, blob)
                     : run<mwd::board::cortex_m4f::Scalar>(mwd::board::cortex_m4f::kBoard, "cortex-m4f", method, in, out,
                                                           blob);
  // The files' last buffered data is written by fclose: a failure there is a failed run.
  if (out.frames_file && std::fclose(out.frames_file) != 0) out.write_failed = true;
  if (out.can_file && std::fclose(out.can_file) != 0) out.write_failed = true;
  if (in != stdin) static_cast<void>(std::fclose(in));  // read only
  if (out.write_failed) {
    std::fprintf(stderr, "mwd-probe-host: cannot write --frames-out/--can-log\n");
    return rc != 0 ? rc : 2;
  }
  return rc;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  try {
    return tool_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-probe-host: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-probe-host: unknown exception\n");
  }
  return 2;
}
