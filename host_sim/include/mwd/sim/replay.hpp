// `mwd-sim replay`: a sample log through the firmware pipeline to a frames CSV.
#pragma once

#include <cstdio>
#include <string>

#include "mwd/fw/pipeline.hpp"
#include "mwd/sim/run.hpp"

namespace mwd::sim {

struct ReplayOptions {
  fw::PipelineConfig pipeline{};
  bool table = false;  ///< a readable table instead of CSV
  std::string input_name = "-";
  ScalarType scalar = ScalarType::kDouble;  ///< arithmetic of the pipeline (--scalar)
  fw::DirectionalConfig dir{};        ///< surveys and dynamics (a replay has no flow input)
  std::FILE* surveys_out = nullptr;   ///< surveys CSV (header and rows), or none
  std::FILE* dynamics_out = nullptr;  ///< dynamics CSV, or none
  DirectionalResult* dir_result = nullptr;  ///< if set: every record and the survey counters
  /// If set: checked per frame; a non-zero value (a signal number) ends the replay after the frame
  /// in hand, the frames so far written and flushed, exit status 128 + it.
  int (*stop)() = nullptr;
};

/// Exit codes: 0 all rows good; 3 finished, but some rows were bad (their frames are flagged);
/// 2 fatal (bad configuration, not a sample log, a read error): nothing written but possibly the
/// header (the caller discards the outputs); 128 + a signal number: stopped by `stop`.
/// `wrote_header`, if given, is set once the outputs' headers are written (a replay stopped before
/// has written nothing).
int run_replay(const ReplayOptions& opt, std::FILE* in, std::FILE* out, std::FILE* err,
               bool* wrote_header = nullptr);

void write_table_header(std::FILE* out);
void write_table_row(std::FILE* out, const fw::FrameResult& r);

}  // namespace mwd::sim
