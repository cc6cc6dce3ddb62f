// libFuzzer target: arbitrary bytes as the input of `mwd-sim replay` (run_replay, as the tool calls
// it), the first byte choosing the arithmetic (double/float/fixed), the correction method and the
// output format. Invariants: the exit code is 0, 2 or 3; 2 comes with a message naming the input
// and its line and no frame row; 3 with a count of bad lines on stderr; the output never holds a
// NaN or an infinity; every CSV row has all 11 columns.
#include <iterator>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "mwd/sim/replay.hpp"

namespace {
[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "invariant violated: %s\n%s\n", what, detail.substr(0, 2000).c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  namespace fw = mwd::fw;
  mwd::sim::ReplayOptions opt;
  const std::uint8_t sel = data[0];
  opt.scalar = sel % 3 == 0 ? mwd::sim::ScalarType::kDouble
               : sel % 3 == 1 ? mwd::sim::ScalarType::kFloat
                              : mwd::sim::ScalarType::kFixed;
  opt.pipeline.method = fw::kMethodNames[(sel / 3) % std::size(fw::kMethodNames)].m;
  opt.table = (sel & 0x80) != 0;
  opt.input_name = "fuzz.csv";
  ++data;
  --size;
  std::FILE* in = size ? fmemopen(const_cast<std::uint8_t*>(data), size, "rb") : std::tmpfile();
  char *obuf = nullptr, *ebuf = nullptr;
  std::size_t olen = 0, elen = 0;
  std::FILE* out = open_memstream(&obuf, &olen);
  std::FILE* err = open_memstream(&ebuf, &elen);
  const int rc = mwd::sim::run_replay(opt, in, out, err);
  std::fclose(in);
  std::fclose(out);
  std::fclose(err);
  const std::string o(obuf, olen), e(ebuf, elen);
  std::free(obuf);
  std::free(ebuf);
  if (rc != 0 && rc != 2 && rc != 3) fail("exit code not 0/2/3", e);
  if (rc == 2) {
    if (e.rfind("mwd-sim replay: fuzz.csv: line ", 0) != 0) fail("fatal error without input name and line", e);
    const std::size_t nl = o.find('\n');
    if (nl != std::string::npos && nl + 1 != o.size()) fail("fatal error but frame rows written", o);
  }
  if (rc == 3 && e.find("bad lines, their frames flagged") == std::string::npos) fail("exit 3 without count", e);
  if (rc == 0 && !e.empty()) fail("exit 0 with warnings", e);
  for (const char* bad : {"nan", "inf", "NAN", "INF"})
    if (o.find(bad) != std::string::npos) fail("non-finite number in the output", o);
  if (!opt.table) {
    std::size_t start = 0;
    while (start < o.size()) {
      const std::size_t nl = o.find('\n', start);
      if (nl == std::string::npos) fail("unterminated output row", o);
      std::size_t commas = 0;
      for (std::size_t i = start; i < nl; ++i) commas += o[i] == ',';
      if (commas != 10) fail("a CSV row without 11 columns", o.substr(start, nl - start));
      start = nl + 1;
    }
  }
  return 0;
}
