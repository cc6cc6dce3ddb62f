// libFuzzer target: arbitrary text as a calibration file through sim::calibration_from_json.
// Invariants: it never throws; a refused file leaves the output untouched and gives an error
// "<key path>: <what>"; an accepted one passes algo::check_calibration, holds finite numbers only,
// and calibration_to_json of it reads back to the very same doubles.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "mwd/sim/calib_json.hpp"

namespace {

namespace algo = mwd::algo;
using Cal = algo::Calibration<double>;

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "invariant violated: %s\n%s\n", what, detail.substr(0, 2000).c_str());
  std::abort();
}

template <class F>
void each_number(const Cal& c, F f) {
  f(c.temp_ref_c);
  f(c.temp_min_c);
  f(c.temp_max_c);
  f(c.vsup_nominal_v);
  for (const algo::TriadCal<double>* t : {&c.accel, &c.mag}) {
    for (const auto& p : t->bias)
      for (double v : p.c) f(v);
    for (const auto& p : t->scale)
      for (double v : p.c) f(v);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) f(t->misalignment(i, j));
  }
}

bool identical(const Cal& a, const Cal& b) {
  double va[80], vb[80];
  int na = 0, nb = 0;
  each_number(a, [&](double v) { va[na++] = v; });
  each_number(b, [&](double v) { vb[nb++] = v; });
  return na == nb && std::memcmp(va, vb, sizeof(double) * static_cast<std::size_t>(na)) == 0 &&
         a.serial == b.serial && a.ratiometric == b.ratiometric;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Cal sentinel = Cal::identity();
  sentinel.serial = 0xDEADBEEF;
  Cal out = sentinel;
  std::string err;
  if (!mwd::sim::calibration_from_json(text, out, err)) {
    if (!identical(out, sentinel)) fail("refused file changed the output", text);
    if (err.empty() || err.find(": ") == std::string::npos) fail("refusal without '<path>: <what>'", err);
    return 0;
  }
  if (!err.empty()) fail("accepted with an error message", err);
  bool finite = true;
  each_number(out, [&](double v) { finite = finite && std::isfinite(v); });
  if (!finite) fail("accepted calibration with a non-finite number", text);
  if (!algo::check_calibration(out).ok()) fail("accepted calibration fails check_calibration", text);
  const std::string again = mwd::sim::calibration_to_json(out);
  Cal back;
  std::string err2;
  if (!mwd::sim::calibration_from_json(again, back, err2)) fail("written calibration refused", err2 + "\n" + again);
  if (!identical(out, back)) fail("calibration JSON round trip changed a number", again);
  return 0;
}
