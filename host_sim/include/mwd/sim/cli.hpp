// Command-line pieces shared by the mwd-sim subcommands (host only).
#pragma once

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "mwd/fw/pipeline.hpp"
#include "mwd/sim/run.hpp"

namespace mwd::sim {

/// An input or output stream by name ("-" = stdin/stdout), closed when it goes out of scope.
struct FileHandle {
  std::FILE* f = nullptr;
  bool owned = false;
  FileHandle() = default;
  FileHandle(const FileHandle&) = delete;
  FileHandle& operator=(const FileHandle&) = delete;
  FileHandle(FileHandle&&) = delete;
  FileHandle& operator=(FileHandle&&) = delete;
  ~FileHandle() {
    // A destructor cannot report: outputs whose data matters are closed with close() first.
    if (owned && f) static_cast<void>(std::fclose(f));
  }
  /// Closes an owned stream (stdin/stdout stay open); false if a write to it or the close failed.
  bool close() {
    if (!owned || !f) return f == nullptr || std::ferror(f) == 0;
    const bool ok = std::ferror(f) == 0;
    const bool closed = std::fclose(f) == 0;
    f = nullptr;
    owned = false;
    return ok && closed;
  }
  bool open_in(const std::string& name);  ///< false (errno set) also for a directory
  bool open_out(const std::string& name);
};

/// Runs `gnuplot SCRIPT` without a shell (no quoting of user paths); stderr to /dev/null if
/// `quiet`. True when gnuplot ran and exited 0.
bool run_gnuplot(const std::string& script, bool quiet);

void add_reference_options(CLI::App* app, fw::PipelineConfig& pc);
CLI::Option* add_method_option(CLI::App* app, std::string& method);

struct RunCli {
  RunConfig cfg;
  int variant = 1;
  std::string order, method = "auto", scalar = "double", profile = "sine", scenario_file;
  std::string samples, frames_out, raw_out, truth, calib_blob, write_calib_blob, format = "summary", plot;
  std::vector<std::string> faults;
  std::string can_log, can_iface = "can0";  ///< --can-log: the CAN bus as a candump -l log
  int can_node = 0;
  std::string surveys_out, dynamics_out;  ///< --surveys-out, --dynamics-out
  CLI::App* app = nullptr;
};
CLI::App* add_run_subcommand(CLI::App& app, RunCli& rc);
/// Applies the text of a scenario JSON file (`--scenario`; named `path` in the messages) over rc:
/// "" or the error ("<path>: ..."), in which case rc may hold part of the file.
std::string apply_scenario_json(const std::string& text, const std::string& path, RunCli& rc);
int run_main(RunCli& rc);

struct SweepCli {
  std::string out_dir = "sweep_out";
  std::vector<double> freqs_hz = {0.5, 1, 2, 5};
  std::vector<double> amps_deg = {30};
  std::vector<double> slots_s = {0.001};
  std::vector<int> variants = {1, 2, 3, 4};
  std::vector<double> incs_deg = {45};
  std::vector<double> phases_deg = {0};
  std::vector<std::string> methods = {"none", "seed", "auto"};
  std::string profile = "sine";
  double azi_deg = 120, dip_deg = 60, btotal_nT = 50000, rps = 1;
  std::uint64_t frames = 500;
  bool ideal = false, plots = true, progress = true;
  std::uint64_t seed = 1;
  int jobs = 1;
  std::string shard = "1/1";
};
CLI::App* add_sweep_subcommand(CLI::App& app, SweepCli& sc);
int sweep_main(SweepCli& sc);

}  // namespace mwd::sim
