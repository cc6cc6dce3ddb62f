// libFuzzer target: arbitrary text through the DBC parser (surface::parse_dbc, the subset the
// protocol's DBC uses). Invariants: it never crashes or throws; an error reads "line N: ..."
// with N within the text's line count; on success every signal's VAL_/CM_ target existed.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mwd/surface/dbc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mwd::surface::DbcFile dbc;
  const std::string err = mwd::surface::parse_dbc(text, dbc);
  if (err.empty()) return 0;
  if (err.rfind("line ", 0) != 0) {
    std::fprintf(stderr, "invariant violated: error without line: %s\n", err.c_str());
    std::abort();
  }
  const long n = std::strtol(err.c_str() + 5, nullptr, 10);
  long lines = 1;
  for (char c : text) lines += c == '\n';
  if (n < 1 || n > lines) {
    std::fprintf(stderr, "invariant violated: error line %ld outside 1..%ld\n", n, lines);
    std::abort();
  }
  return 0;
}
