// libFuzzer target: arbitrary bytes as the raw-frame log of `mwd-probe-host --raw` through the
// tool's own loop (probe_host_run.hpp: line reading, parse_raw_row, fw::Probe of the board's
// scalar, the frames CSV and CAN output), the first byte choosing board and method. Invariants: the
// exit code is 0 or 2; 2 comes with one message naming the line; 0 prints the hash and the frame
// count; no NaN/inf in the frames CSV; every row parse_raw_row accepts, written back with
// format_raw_row, parses to the same frame.
#include <iterator>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "mwd/board/cortex_m0.hpp"
#include "mwd/board/cortex_m4f.hpp"
#include "probe_host_run.hpp"

namespace {

namespace fw = mwd::fw;

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "invariant violated: %s\n%s\n", what, detail.substr(0, 2000).c_str());
  std::abort();
}

bool same(const fw::RawFrame& a, const fw::RawFrame& b) {
  if (a.seq != b.seq || a.flags != b.flags || a.present != b.present) return false;
  for (std::size_t i = 0; i < mwd::algo::kNumChannels; ++i)
    if (a.code[i] != b.code[i] || a.t_ns[i] != b.t_ns[i] || a.ch_flags[i] != b.ch_flags[i]) return false;
  return true;
}

void check_rows(const std::uint8_t* data, std::size_t size) {
  std::size_t start = 0;
  while (start < size) {
    const std::uint8_t* nl = static_cast<const std::uint8_t*>(std::memchr(data + start, '\n', size - start));
    const std::size_t end = nl ? static_cast<std::size_t>(nl - data) : size;
    if (end - start < 1000) {
      std::string line(reinterpret_cast<const char*>(data + start), end - start);
      line += '\n';
      fw::RawFrame r;
      std::string why;
      if (mwd::probe_host::parse_raw_row(line.c_str(), r, why)) {
        fw::Line<512> l;
        fw::format_raw_row(r, l);
        fw::RawFrame back;
        if (l.truncated() || !mwd::probe_host::parse_raw_row(l.c_str(), back, why) || !same(r, back))
          fail("raw row round trip", line + l.c_str());
      } else if (why.empty()) {
        fail("refused row without a reason", line);
      }
    }
    start = end + 1;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t sel = data[0];
  ++data;
  --size;
  check_rows(data, size);
  const fw::Method method = fw::kMethodNames[(sel >> 1) % std::size(fw::kMethodNames)].m;
  std::vector<std::uint8_t> blob(std::begin(mwd::app::table::kCalibBlob), std::end(mwd::app::table::kCalibBlob));
  std::FILE* in = size ? fmemopen(const_cast<std::uint8_t*>(data), size, "r") : std::tmpfile();
  char *fbuf = nullptr, *sbuf = nullptr, *ebuf = nullptr;
  std::size_t flen = 0, slen = 0, elen = 0;
  mwd::probe_host::FileOut out;
  out.frames_file = open_memstream(&fbuf, &flen);
  out.can_file = std::fopen("/dev/null", "w");
  std::FILE* so = open_memstream(&sbuf, &slen);
  std::FILE* se = open_memstream(&ebuf, &elen);
  const int rc = (sel & 1) ? mwd::probe_host::run<mwd::board::cortex_m0::Scalar>(
                                 mwd::board::cortex_m0::kBoard, "cortex-m0", method, in, out, blob, so, se)
                           : mwd::probe_host::run<mwd::board::cortex_m4f::Scalar>(
                                 mwd::board::cortex_m4f::kBoard, "cortex-m4f", method, in, out, blob, so, se);
  std::fclose(in);
  std::fclose(out.frames_file);
  std::fclose(out.can_file);
  std::fclose(so);
  std::fclose(se);
  const std::string frames(fbuf, flen), sout(sbuf, slen), serr(ebuf, elen);
  std::free(fbuf);
  std::free(sbuf);
  std::free(ebuf);
  if (rc != 0 && rc != 2) fail("exit code not 0/2", serr);
  if (rc == 2 && serr.rfind("mwd-probe-host: line ", 0) != 0) fail("refusal without 'line N'", serr);
  if (rc == 0 && (sout.find("result_hash ") != 0 || sout.find("\nframes ") == std::string::npos))
    fail("no hash/frame count", sout);
  for (const char* bad : {"nan", "inf"})
    if (frames.find(bad) != std::string::npos) fail("non-finite number in the frames CSV", frames);
  return 0;
}
