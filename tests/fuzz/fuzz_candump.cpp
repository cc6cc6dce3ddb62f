// libFuzzer target: arbitrary bytes as a candump log through the line reader, the candump parser,
// the decoder, the survey / dynamics assemblers and every output format (what `mwd-decode --candump`
// does with a file).
#include <cstdint>
#include <cstdio>
#include <string>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/reader.hpp"
#include "mwd/surface/survey.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mwd::surface;
  std::FILE* f = fmemopen(const_cast<std::uint8_t*>(data), size, "rb");
  if (!f) return 0;
  LineReader reader(f, 64);  // a small block: exercises lines across block boundaries
  Decoder dec;
  SurveyAssembler surveys;
  DynamicsAssembler dynamics;
  LiveTable table;
  std::string out;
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
    table.feed(r, d);
    SurveyRecord sv;
    if (surveys.feed(r, d, sv)) {
      append_survey_jsonl(out, r, sv);
      append_survey_csv(out, r, sv);
      append_survey_row(out, sv);
      append_wits07(out, sv);
      table.feed(sv);
    }
    DynamicsRecord dy;
    if (dynamics.feed(r, d, dy)) {
      append_dynamics_jsonl(out, r, dy);
      append_dynamics_csv(out, r, dy);
      append_dynamics_row(out, dy);
      table.feed(dy);
    }
    char buf[128];
    const std::size_t n = format_candump_line(r, buf, sizeof buf);
    if (n >= sizeof buf) __builtin_trap();
    if (out.size() > 65536) out.clear();
  }
  surveys.finish();
  dynamics.finish();
  table.render(out, dec.stats(),
               {surveys.complete(), surveys.dropped(), dynamics.complete(), dynamics.dropped()});
  std::fclose(f);
  return 0;
}
