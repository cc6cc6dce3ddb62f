// mwd-probe-host's reading of a raw-frame log (fw/raw_log.hpp) and its processing loop, in a
// header of their own so that the fuzzer (tests/fuzz/fuzz_raw_log.cpp) runs the very code the tool
// runs. Exit codes of run(): 0 done, 2 not a raw-frame log (one line on `se` naming the line; an
// empty log or one without a frame row is none), or a read error; 128 + a signal number: stopped
// by `stop` (the frames so far are written).
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "code_table.hpp"
#include "table_setup.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/probe.hpp"
#include "mwd/fw/raw_log.hpp"

namespace mwd::probe_host {

namespace fw = mwd::fw;

struct FileOut {
  std::FILE* frames_file = nullptr;
  std::FILE* can_file = nullptr;
  bool write_failed = false;  ///< a write to one of the files failed (reported at the end)
  void frame(const fw::FrameResult& r) {
    if (!frames_file) return;
    fw::Line<192> l;
    fw::format_frame_row(r, l);
    if (std::fputs(l.c_str(), frames_file) < 0) write_failed = true;
  }
  void can(std::int64_t t_ns, const fw::can::Frame& f) {
    if (!can_file) return;
    fw::Line<96> l;
    fw::format_candump(t_ns, "can0", f, l);
    if (std::fputs(l.c_str(), can_file) < 0) write_failed = true;
  }
  // Surveys and dynamics reach the files through their CAN frames.
  void survey(const fw::SurveyRecord& /*s*/) {}
  void dynamics(const fw::DynamicsRecord& /*d*/) {}
};

/// Sets `why` and returns false (a refused row).
inline bool refuse(std::string& why, const char* reason) {
  why = reason;
  return false;
}

/// Parses one raw-log row; false (with `why`) if it is not one.
inline bool parse_raw_row(const char* line, fw::RawFrame& r, std::string& why) {
  const char* p = line;
  auto next_int = [&](long long& v) {
    errno = 0;
    char* end = nullptr;
    v = std::strtoll(p, &end, 10);
    if (end == p || errno != 0) return false;
    p = end;
    if (*p == ',') ++p;
    else if (*p != '\n' && *p != '\r' && *p != '\0') return false;
    return true;
  };
  long long v = 0;
  if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) return refuse(why, "bad seq");
  r.seq = static_cast<std::uint32_t>(v);
  if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) return refuse(why, "bad flags");
  r.flags = static_cast<std::uint32_t>(v);
  if (!next_int(v) || v < 0 || v > 255) return refuse(why, "bad present mask");
  r.present = static_cast<std::uint8_t>(v);
  for (std::size_t i = 0; i < mwd::algo::kNumChannels; ++i) {
    if (!next_int(v) || v < -2147483648LL || v > 2147483647LL) return refuse(why, "bad code");
    r.code[i] = static_cast<std::int32_t>(v);
    // Within +-4e18 ns (126 years) every difference of two instants fits in int64.
    if (!next_int(v) || v < -4000000000000000000LL || v > 4000000000000000000LL) return refuse(why, "bad t_ns");
    r.t_ns[i] = static_cast<std::int64_t>(v);
    if (!next_int(v) || v < 0 || v > 0xFFFFFFFFLL) return refuse(why, "bad channel flags");
    r.ch_flags[i] = static_cast<std::uint32_t>(v);
  }
  return true;
}

template <class T>
int run(const fw::BoardConfig& board, const char* core, fw::Method method, std::FILE* in, FileOut& out,
        const std::vector<std::uint8_t>& blob, std::FILE* so = stdout, std::FILE* se = stderr,
        int (*stop)() = nullptr) {
  using namespace mwd::app;
  mwd::algo::Calibration<T> cal = mwd::algo::Calibration<T>::identity();
  mwd::algo::CalibrationIssue issue;
  const fw::BlobStatus st = fw::deserialize_calibration<T>(blob.data(), blob.size(), cal, &issue);
  const bool calibrated = st == fw::BlobStatus::kOk;
  if (!calibrated) {
    cal = mwd::algo::Calibration<T>::identity();
    char what[128] = "";
    if (st == fw::BlobStatus::kBadValue) fw::format_issue(issue, what, sizeof what);
    std::fprintf(se, "mwd-probe-host: calibration blob refused (%s%s%s): running uncalibrated\n", fw::to_string(st),
                 what[0] != '\0' ? ": " : "", what);
  }
  const fw::ProbeSetup setup = table::probe_setup(method);
  fw::Probe<T> probe(board, cal, calibrated, setup);
  if (out.frames_file && std::fputs(fw::kFramesCsvHeader, out.frames_file) < 0) out.write_failed = true;

  char line[1024];
  std::uint64_t lineno = 0, rows = 0;
  fw::SamplerCounters counters{};
  int stopped = 0;
  while ((stopped = stop ? stop() : 0) == 0 && std::fgets(line, sizeof line, in)) {
    ++lineno;
    if (lineno == 1 && std::strncmp(line, "seq,", 4) == 0) continue;
    if (line[0] == '#' || line[0] == '\n') continue;
    if (!std::strchr(line, '\n') && !std::feof(in)) {
      std::fprintf(se, "mwd-probe-host: line %llu: longer than %zu bytes; not a raw-frame log\n",
                   static_cast<unsigned long long>(lineno), sizeof line - 1);
      return 2;
    }
    fw::RawFrame r;
    std::string why;
    if (!parse_raw_row(line, r, why)) {
      std::fprintf(se, "mwd-probe-host: line %llu: %s; not a raw-frame log row\n",
                   static_cast<unsigned long long>(lineno), why.c_str());
      return 2;
    }
    ++counters.frames;
    // A frame flagged OVERRUN follows at least one overrun (a full ring, or the MCU loop's missed
    // frame deadline): the log carries the flag, not the count, so each flag counts one, as the
    // image counted it before that frame (the health frames' overrun count).
    if (r.flags & mwd::algo::kFlagOverrun) ++counters.overruns;
    probe.process(r, counters, out);
    ++rows;
  }
  if (stopped != 0 || (stop && (stopped = stop()) != 0)) {  // a read the signal interrupted is no read error
    probe.finish(out);
    std::fprintf(se, "mwd-probe-host: stopped by signal %d after %llu frames\n", stopped,
                 static_cast<unsigned long long>(rows));
    return 128 + stopped;
  }
  if (std::ferror(in)) {
    std::fprintf(se, "mwd-probe-host: read error on the raw-frame log after line %llu\n",
                 static_cast<unsigned long long>(lineno));
    return 2;
  }
  if (rows == 0) {
    std::fprintf(se, "mwd-probe-host: line %llu (the end): no frame row in the raw-frame log; nothing to run\n",
                 static_cast<unsigned long long>(lineno));
    return 2;
  }
  probe.finish(out);
  std::fprintf(so, "result_hash %s %s %016llX\n", core, fw::to_string(method).data(),
              static_cast<unsigned long long>(probe.hash()));
  std::fprintf(so, "frames %s %s %llu\n", core, fw::to_string(method).data(),
              static_cast<unsigned long long>(probe.frames_out()));
  return 0;
}

}  // namespace mwd::probe_host
