// `mwd-sim calib`: the lab's calibration JSON (calib_json.hpp) to the probe's flash blob
// (fw/calib_blob.hpp) and back, or a check of either (docs/calibration.md, "Converting and inspecting").
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace mwd::sim {

struct CalibCli {
  std::string json_in, blob_in, json_out, blob_out;
  CLI::App* app = nullptr;
};
CLI::App* add_calib_subcommand(CLI::App& app, CalibCli& cc);
/// Exit status: 0 done (or valid), 2 usage or I/O error, 3 the input is refused.
int calib_main(const CalibCli& cc);

}  // namespace mwd::sim
