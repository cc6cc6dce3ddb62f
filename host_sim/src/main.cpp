// mwd-sim: the probe firmware on the host. Subcommands: replay (sample log → frames CSV), run (the
// firmware on the simulated probe), sweep (a grid of runs → error tables and plots), calib (the lab's
// calibration JSON ↔ the probe's flash blob, and checks of either).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <stdio.h>  // fileno

#include <CLI/CLI.hpp>

#include "mwd/sim/calib_cli.hpp"
#include "mwd/sim/cli.hpp"
#include "mwd/sim/directional_out.hpp"
#include "mwd/sim/out_file.hpp"
#include "mwd/sim/replay.hpp"

static int tool_main(int argc, char** argv) {
  CLI::App app{"mwd-sim: the MWD probe firmware on the host, on a simulated probe or on sample logs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mwd-sim 0.1.0");

  mwd::sim::ReplayOptions ro;
  std::string in_name = "-", out_name = "-", method = "auto", format = "csv", scalar = "double";
  CLI::App* replay = app.add_subcommand("replay", "Replay a sample log (t_s,channel,value) through the pipeline");
  replay->add_option("--input,-i", in_name, "Sample log, or - for stdin")->capture_default_str();
  replay->add_option("--output,-o", out_name, "Frames CSV, or - for stdout")->capture_default_str();
  mwd::sim::add_method_option(replay, method);
  replay->add_option("--format", format, "csv (frames CSV) or table (readable)")
      ->check(CLI::IsMember({"csv", "table"}))
      ->capture_default_str();
  replay->add_option("--scalar", scalar, "Arithmetic of the pipeline: double|float|fixed (Q31.32)")
      ->check(CLI::IsMember({"double", "float", "fixed"}))
      ->capture_default_str();
  mwd::sim::add_reference_options(replay, ro.pipeline);
  replay->add_option("--vsup-min-V", ro.pipeline.vsup_min_v, "Supply below this is a brown-out (V)")
      ->capture_default_str();
  std::string surveys_name, dynamics_name;
  replay->add_option("--surveys-out", surveys_name, "Write the surveys CSV here (- = stdout)");
  replay->add_option("--dynamics-out", dynamics_name, "Write the dynamics CSV here (- = stdout)");
  mwd::sim::add_directional_options(replay, ro.dir);
  replay->footer(
      "Exit status: 0 all rows good; 3 done but some rows were bad (their frames flagged, warnings on stderr);\n"
      "2 usage error, input that is not a sample log or a failed write (outputs left as they were);\n"
      "130/143 stopped by SIGINT/SIGTERM (the output holds the frames so far).");

  mwd::sim::RunCli run_cli;
  CLI::App* run = mwd::sim::add_run_subcommand(app, run_cli);
  mwd::sim::SweepCli sweep_cli;
  CLI::App* sweep = mwd::sim::add_sweep_subcommand(app, sweep_cli);
  mwd::sim::CalibCli calib_cli;
  CLI::App* calib = mwd::sim::add_calib_subcommand(app, calib_cli);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (replay->parsed()) {
    if (!mwd::fw::method_from_name(method, ro.pipeline.method)) {
      std::fprintf(stderr, "mwd-sim replay: unknown --method '%s' (see --help)\n", method.c_str());
      return 2;
    }
    ro.table = format == "table";
    ro.scalar = scalar == "float"   ? mwd::sim::ScalarType::kFloat
                : scalar == "fixed" ? mwd::sim::ScalarType::kFixed
                                    : mwd::sim::ScalarType::kDouble;
    ro.input_name = in_name;
    if (const char* why = mwd::fw::validate(ro.dir, 60)) {
      std::fprintf(stderr, "mwd-sim replay: %s (--survey-settle-s, --survey-average-s, --dynamics-period-s, --ss-window-s)\n",
                   why);
      return 2;
    }
    if (const char* why = mwd::fw::validate(ro.pipeline)) {
      std::fprintf(stderr, "mwd-sim replay: %s\n", why);
      return 2;
    }
    mwd::sim::PathCheck paths;
    paths.input("--input", in_name);
    paths.output("--output", out_name);
    paths.output("--surveys-out", surveys_name);
    paths.output("--dynamics-out", dynamics_name);
    if (const std::string clash = paths.conflict(); !clash.empty()) {
      std::fprintf(stderr, "mwd-sim replay: %s\n", clash.c_str());
      return 2;
    }
    mwd::sim::FileHandle in;
    if (!in.open_in(in_name)) {
      std::fprintf(stderr, "mwd-sim replay: cannot open input '%s': %s\n", in_name.c_str(), std::strerror(errno));
      return 2;
    }
    mwd::sim::stop_closes_input(::fileno(in.f));
    mwd::sim::OutFile out, surveys, dynamics;
    const char* const opts[] = {"--output", "--surveys-out", "--dynamics-out"};
    mwd::sim::OutFile* const files[] = {&out, &surveys, &dynamics};
    const std::string* const names[] = {&out_name, &surveys_name, &dynamics_name};
    for (std::size_t i = 0; i < 3; ++i) {
      std::string why;
      if (!names[i]->empty() && !files[i]->open(*names[i], why)) {
        std::fprintf(stderr, "mwd-sim replay: cannot create %s '%s': %s\n", opts[i], names[i]->c_str(), why.c_str());
        return 2;
      }
    }
    ro.surveys_out = surveys.get();
    ro.dynamics_out = dynamics.get();
    ro.stop = mwd::sim::stop_signal;
    bool wrote_header = false;
    const int rc = mwd::sim::run_replay(ro, in.f, out.get(), stderr, &wrote_header);
    // 2: a fatal input error; stopped before the header: nothing was written. Either leaves the
    // outputs as they were.
    if (rc == 2 || !wrote_header) return rc;
    const std::string failed =
        mwd::sim::commit_all({&out, &surveys, &dynamics}, {"--output", "--surveys-out", "--dynamics-out"},
                             {out_name, surveys_name, dynamics_name});
    if (!failed.empty()) {
      std::fprintf(stderr, "mwd-sim replay: cannot write %s\n", failed.c_str());
      return 2;
    }
    return rc;
  }
  if (run->parsed()) return mwd::sim::run_main(run_cli);
  if (sweep->parsed()) return mwd::sim::sweep_main(sweep_cli);
  if (calib->parsed()) return mwd::sim::calib_main(calib_cli);
  return 2;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  mwd::sim::install_stop_handlers();
  try {
    return mwd::sim::check_stdout("mwd-sim", tool_main(argc, argv));  // e.g. > /dev/full
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-sim: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-sim: unknown exception\n");
  }
  return 2;
}
