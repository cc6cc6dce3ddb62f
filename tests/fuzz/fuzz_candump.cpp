// libFuzzer target: arbitrary bytes as a candump log through the line reader, the candump parser,
// the decoder and every output format (what `mwd-decode --candump` does with a file).
#include <cstdint>
#include <cstdio>
#include <string>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mwd::surface;
  std::FILE* f = fmemopen(const_cast<std::uint8_t*>(data), size, "rb");
  if (!f) return 0;
  LineReader reader(f, 64);  // a small block: exercises lines across block boundaries
  Decoder dec;
  WitsBuilder wits;
  LiveTable table;
  std::string out, rec;
  std::string_view line;
  bool too_long = false;
  CandumpRecord r;
  while (reader.next(line, too_long)) {
    if (too_long) continue;
    const char* why = nullptr;
    if (parse_candump_line(line, r, why) != LineKind::kFrame) continue;
    const Decoded d = dec.decode(r);
    append_jsonl(out, r, d);
    append_csv(out, r, d);
    if (wits.feed(r, d, rec)) out += rec;
    table.feed(r, d);
    char buf[128];
    const std::size_t n = format_candump_line(r, buf, sizeof buf);
    if (n >= sizeof buf) __builtin_trap();
    if (out.size() > 65536) out.clear();
  }
  table.render(out, dec.stats());
  std::fclose(f);
  return 0;
}
