#include "mwd/sim/directional_out.hpp"

#include "mwd/sim/sample_log.hpp"

namespace mwd::sim {

void write_survey_row(std::FILE* out, const fw::SurveyRecord& s) {
  std::fprintf(out, "%u,%.9f,%.9f,%u,%.6f,%.6f,%.6f,%.7f,%.3f,%.6f,%.3f,%.6f,%.6f,%.6f,%u,%s\n",
               static_cast<unsigned>(s.number), 1e-9 * static_cast<double>(s.t_start_ns),
               1e-9 * static_cast<double>(s.t_end_ns), static_cast<unsigned>(s.frames), s.inc_deg, s.azi_deg,
               s.tf_deg, s.gtotal_g, s.btotal_nT, s.dip_deg, s.temp_c, s.inc_sd_deg, s.azi_sd_deg, s.tf_sd_deg,
               static_cast<unsigned>(s.flags), flag_names(s.flags).c_str());
}

void write_dynamics_row(std::FILE* out, const fw::DynamicsRecord& d) {
  std::fprintf(out, "%.9f,%s,%.3f,%.3f,%.3f,%.4f,%.5f,%.5f,%u\n", 1e-9 * static_cast<double>(d.t_end_ns),
               fw::to_string(d.state), d.rpm, d.rpm_min, d.rpm_max, d.stick_slip, d.lat_vib_g, d.ax_vib_g,
               static_cast<unsigned>(d.shocks));
}

void add_directional_options(CLI::App* app, fw::DirectionalConfig& c) {
  app->add_option("--survey-settle-s", c.settle_s,
                  "Survey: STATIC this long before averaging starts (s, 0..600)")
      ->capture_default_str();
  app->add_option("--survey-average-s", c.average_s, "Survey: frames averaged over this long (s, 0.1..25)")
      ->capture_default_str();
  app->add_option("--dynamics-period-s", c.dynamics_period_s, "One dynamics record per period (s, 0.1..60)")
      ->capture_default_str();
  app->add_option("--ss-window-s", c.ss_window_s,
                  "Stick-slip window: rpm_min/rpm_max over this long; a whole number of periods (s, <= 60 periods)")
      ->capture_default_str();
}

}  // namespace mwd::sim
