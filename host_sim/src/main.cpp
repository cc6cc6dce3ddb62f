// mwd-sim: the probe firmware on the host. Subcommands: replay (sample log → frames CSV).
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "mwd/sim/replay.hpp"

namespace {

struct FileCloser {
  std::FILE* f = nullptr;
  bool owned = false;
  ~FileCloser() {
    if (owned && f) std::fclose(f);
  }
};

bool open_in(const std::string& name, FileCloser& fc) {
  if (name == "-") {
    fc.f = stdin;
    return true;
  }
  fc.f = std::fopen(name.c_str(), "rb");
  fc.owned = fc.f != nullptr;
  return fc.f != nullptr;
}

bool open_out(const std::string& name, FileCloser& fc) {
  if (name == "-") {
    fc.f = stdout;
    return true;
  }
  fc.f = std::fopen(name.c_str(), "wb");
  fc.owned = fc.f != nullptr;
  return fc.f != nullptr;
}

void add_reference_options(CLI::App* app, mwd::fw::PipelineConfig& pc) {
  app->add_option("--gtotal-g", pc.ref.gtotal_g, "Reference G-total (g)")->capture_default_str();
  app->add_option("--btotal-nT", pc.ref.btotal_nT, "Reference B-total (nT)")->capture_default_str();
  app->add_option("--dip-deg", pc.ref.dip_deg, "Reference magnetic dip (deg, + below horizontal)")
      ->capture_default_str();
  app->add_option("--gtotal-tol-g", pc.gtotal_tol_g, "QC tolerance on G-total (g)")->capture_default_str();
  app->add_option("--btotal-tol-nT", pc.btotal_tol_nT, "QC tolerance on B-total (nT)")->capture_default_str();
  app->add_option("--dip-tol-deg", pc.dip_tol_deg, "QC tolerance on dip (deg)")->capture_default_str();
  app->add_option("--mtf-threshold-deg", pc.mtf_threshold_deg,
                  "Below this inclination the toolface is magnetic (MTF), above it gravity (GTF)")
      ->capture_default_str();
}

CLI::Option* add_method_option(CLI::App* app, std::string& method) {
  std::string names;
  for (const auto& e : mwd::fw::kMethodNames) names += (names.empty() ? "" : "|") + std::string(e.name);
  return app->add_option("--method", method, "Dynamic-error correction: " + names)->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mwd-sim: the MWD probe firmware on the host (replay of sample logs)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mwd-sim 0.1.0");

  mwd::sim::ReplayOptions ro;
  std::string in_name = "-", out_name = "-", method = "none", format = "csv";
  CLI::App* replay = app.add_subcommand("replay", "Replay a sample log (t_s,channel,value) through the pipeline");
  replay->add_option("--input,-i", in_name, "Sample log, or - for stdin")->capture_default_str();
  replay->add_option("--output,-o", out_name, "Frames CSV, or - for stdout")->capture_default_str();
  add_method_option(replay, method);
  replay->add_option("--format", format, "csv (frames CSV) or table (readable)")
      ->check(CLI::IsMember({"csv", "table"}))
      ->capture_default_str();
  add_reference_options(replay, ro.pipeline);
  replay->footer(
      "Exit status: 0 all rows good; 3 done but some rows were bad (their frames flagged, warnings on stderr);\n"
      "2 usage error or input that is not a sample log.");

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
    ro.input_name = in_name;
    FileCloser in, out;
    if (!open_in(in_name, in)) {
      std::fprintf(stderr, "mwd-sim replay: cannot open input '%s'\n", in_name.c_str());
      return 2;
    }
    if (!open_out(out_name, out)) {
      std::fprintf(stderr, "mwd-sim replay: cannot create output '%s'\n", out_name.c_str());
      return 2;
    }
    return mwd::sim::run_replay(ro, in.f, out.f, stderr);
  }
  return 2;
}
