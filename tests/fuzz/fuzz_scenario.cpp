// libFuzzer target: arbitrary text as the scenario JSON of `mwd-sim run --scenario` through
// sim::apply_scenario_json and the checks run_main makes after it (profile, method, order or
// variant, faults, frame count, sim::validate), then, if all pass, run_scenario for at most 3
// frames. Invariants: nothing throws; a refused file gives "<path>: ..."; an accepted scenario's
// numbers are finite and its frames' angles are finite.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "mwd/sim/cli.hpp"
#include "mwd/sim/run.hpp"

namespace {
[[noreturn]] void fail(const char* what, const std::string& s) {
  std::fprintf(stderr, "invariant violated: %s\n%s\n", what, s.substr(0, 2000).c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sim = mwd::sim;
  namespace fw = mwd::fw;
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::RunCli rc;
  std::string err;
  try {
    err = sim::apply_scenario_json(text, "s.json", rc);
  } catch (const std::exception& e) {
    fail("apply_scenario_json threw", e.what());
  }
  if (!err.empty()) {
    if (err.rfind("s.json: ", 0) != 0) fail("refusal without the file name", err);
    return 0;
  }
  // What run_main checks before it runs.
  if (!sim::profile_from_name(rc.profile, rc.cfg.sc.profile)) return 0;
  if (!fw::method_from_name(rc.method, rc.cfg.pipe.method)) return 0;
  if (!rc.order.empty()) {
    if (fw::parse_poll_order(rc.order, rc.cfg.seq)) return 0;
  } else if (rc.variant >= 1 && rc.variant <= 4) {
    rc.cfg.seq = fw::kTable1[rc.variant - 1];
  } else {
    return 0;
  }
  for (const std::string& fs : rc.faults) {
    sim::Fault f;
    if (sim::parse_fault(fs, f)) return 0;
    rc.cfg.sc.faults.push_back(f);
  }
  if (rc.cfg.frames > 100000000ull) return 0;
  if (sim::validate(rc.cfg.sc)) return 0;
  rc.cfg.frames = rc.cfg.frames < 3 ? rc.cfg.frames : 3;
  sim::RunResult result;
  bool bad = false;
  const char* why = sim::run_scenario(rc.cfg, result, [&](const fw::FrameResult& r, const sim::Truth&) {
    for (double v : {r.t_s(), r.inc_deg, r.azi_deg, r.tf_deg, r.gtotal_g, r.btotal_nT, r.dip_deg})
      bad = bad || !std::isfinite(v);
  });
  if (why && !*why) fail("run_scenario refused without a reason", text);
  if (bad) fail("a frame with a non-finite number", text);
  return 0;
}
