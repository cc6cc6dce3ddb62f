// mwd-probe-host: the MCU images' frame processing (fw::Probe, the board's scalar) on the host,
// fed a raw-frame log (fw/raw_log.hpp) such as the one an image writes under QEMU. The MCU tests
// (tests/mcu/) compare the image's frames, CAN log and result hash with this program's: the
// same codes and timestamps through the same code, compiled for x86-64 instead of Cortex-M.
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "probe_host_run.hpp"
#include "mwd/board/cortex_m0.hpp"
#include "mwd/board/cortex_m4f.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/probe.hpp"
#include "mwd/fw/raw_log.hpp"
#include "mwd/sim/out_file.hpp"

namespace fw = mwd::fw;
using mwd::probe_host::FileOut;
using mwd::probe_host::run;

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {  // usage errors exit 2, as every tool's
    return app.exit(e) == 0 ? 0 : 2;
  }
  mwd::sim::PathCheck paths;
  paths.input("--raw", raw);
  paths.input("--calib-blob", blob_path);
  paths.output("--frames-out", frames_out);
  paths.output("--can-log", can_log);
  if (const std::string clash = paths.conflict(); !clash.empty()) {
    std::fprintf(stderr, "mwd-probe-host: %s\n", clash.c_str());
    return 2;
  }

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
  struct stat st {};
  if (::fstat(::fileno(in), &st) == 0 && S_ISDIR(st.st_mode)) {  // fopen takes a directory
    std::fprintf(stderr, "mwd-probe-host: cannot open --raw '%s': %s\n", raw.c_str(), std::strerror(EISDIR));
    if (in != stdin) static_cast<void>(std::fclose(in));  // read only
    return 2;
  }
  mwd::sim::stop_closes_input(::fileno(in));
  mwd::sim::OutFile frames_file, can_file;
  std::string why;
  FileOut out;
  if (!frames_out.empty() && !frames_file.open(frames_out, why)) {
    std::fprintf(stderr, "mwd-probe-host: cannot create --frames-out '%s': %s\n", frames_out.c_str(), why.c_str());
    return 2;
  }
  if (!can_log.empty() && !can_file.open(can_log, why)) {
    std::fprintf(stderr, "mwd-probe-host: cannot create --can-log '%s': %s\n", can_log.c_str(), why.c_str());
    return 2;
  }
  out.frames_file = frames_file.get();
  out.can_file = can_file.get();
  const int rc = board == "cortex-m0"
                     ? run<mwd::board::cortex_m0::Scalar>(mwd::board::cortex_m0::kBoard, "cortex-m0", method, in, out,
                                                          blob, stdout, stderr, mwd::sim::stop_signal)
                     : run<mwd::board::cortex_m4f::Scalar>(mwd::board::cortex_m4f::kBoard, "cortex-m4f", method, in,
                                                           out, blob, stdout, stderr, mwd::sim::stop_signal);
  if (in != stdin) static_cast<void>(std::fclose(in));  // read only
  if (rc == 2) return rc;  // not a raw-frame log: the outputs stay as they were
  // The files' last buffered data is written here: a failure there is a failed run.
  const std::string failed = mwd::sim::commit_all({&frames_file, &can_file}, {"--frames-out", "--can-log"},
                                                  {frames_out, can_log});
  if (out.write_failed || !failed.empty()) {
    std::fprintf(stderr, "mwd-probe-host: cannot write %s\n", failed.empty() ? "--frames-out/--can-log" : failed.c_str());
    return 2;
  }
  return rc;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  mwd::sim::install_stop_handlers();
  try {
    return mwd::sim::check_stdout("mwd-probe-host", tool_main(argc, argv));  // e.g. > /dev/full
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-probe-host: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-probe-host: unknown exception\n");
  }
  return 2;
}
