// The directional module's records on the host tools (`mwd-sim run|replay --surveys-out
// --dynamics-out`): the surveys CSV and the dynamics CSV, and the options that configure it.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mwd/fw/directional.hpp"

namespace mwd::sim {

inline constexpr const char* kSurveysCsvHeader =
    "survey,t_start_s,t_end_s,frames,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,temp_c,inc_sd_deg,azi_sd_deg,"
    "tf_sd_deg,flags,flag_names\n";
inline constexpr const char* kDynamicsCsvHeader =
    "t_s,state,rpm,rpm_min,rpm_max,stick_slip,lat_vib_g,ax_vib_g,shocks\n";

void write_survey_row(std::FILE* out, const fw::SurveyRecord& s);
void write_dynamics_row(std::FILE* out, const fw::DynamicsRecord& d);

/// --survey-settle-s, --survey-average-s, --dynamics-period-s, --ss-window-s (ranges in the help).
void add_directional_options(CLI::App* app, fw::DirectionalConfig& c);

/// What a run or a replay made of the directional module.
struct DirectionalResult {
  std::vector<fw::SurveyRecord> surveys;
  std::vector<fw::DynamicsRecord> dynamics;
  fw::SurveyCounters counters;
};

/// Collects the records and writes the CSV files as they come (either file may be null).
struct DirectionalSink {
  std::FILE* surveys_out = nullptr;
  std::FILE* dynamics_out = nullptr;
  DirectionalResult* result = nullptr;
  void survey(const fw::SurveyRecord& s) const {
    if (surveys_out) write_survey_row(surveys_out, s);
    if (result) result->surveys.push_back(s);
  }
  void dynamics(const fw::DynamicsRecord& d) const {
    if (dynamics_out) write_dynamics_row(dynamics_out, d);
    if (result) result->dynamics.push_back(d);
  }
};

}  // namespace mwd::sim
