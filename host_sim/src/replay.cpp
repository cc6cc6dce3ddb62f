#include "mwd/sim/replay.hpp"

#include <cstdio>

#include "mwd/algo/fixed.hpp"
#include "mwd/sim/sample_log.hpp"

namespace mwd::sim {

void write_table_header(std::FILE* out) {
  std::fprintf(out, "%6s %12s %9s %9s %9s %4s %9s %10s %8s  %s\n", "seq", "t_s", "inc_deg", "azi_deg", "tf_deg",
               "type", "gtotal_g", "btotal_nT", "dip_deg", "flags");
}

void write_table_row(std::FILE* out, const fw::FrameResult& r) {
  const std::string names = flag_names(r.flags);
  std::fprintf(out, "%6u %12.6f %9.3f %9.3f %9.3f %4s %9.5f %10.1f %8.3f  %s\n", static_cast<unsigned>(r.seq), r.t_s(),
               r.inc_deg, r.azi_deg, r.tf_deg, algo::to_string(r.tf_type), r.gtotal_g, r.btotal_nT, r.dip_deg,
               names.empty() ? "-" : names.c_str());
}

namespace {

/// The parsed (double) samples converted to T, value by value.
template <class T>
algo::FrameSamples<T> to_scalar(const algo::FrameSamples<double>& f) {
  algo::FrameSamples<T> r;
  for (std::size_t i = 0; i < f.value.size(); ++i) r.value[i] = static_cast<T>(f.value[i]);
  r.t_ns = f.t_ns;
  r.present = f.present;
  r.flags = f.flags;
  r.seq = f.seq;
  return r;
}

template <class T>
int replay_typed(const ReplayOptions& opt, std::FILE* in, std::FILE* out, std::FILE* err, bool* wrote_header) {
  if (const char* why = fw::validate(opt.pipeline)) {
    std::fprintf(err, "mwd-sim replay: %s\n", why);
    return 2;
  }
  const auto stopped = [&opt] { return opt.stop ? opt.stop() : 0; };
  FrameAssembler fa(in, opt.stop);
  if (!fa.start()) {
    if (const int sig = stopped()) {
      std::fprintf(err, "mwd-sim replay: stopped by signal %d before the input's header\n", sig);
      return 128 + sig;
    }
    if (std::ferror(in)) {
      std::fprintf(err, "mwd-sim replay: %s: read error\n", opt.input_name.c_str());
    } else {
      std::fprintf(err, "mwd-sim replay: %s: %s\n", opt.input_name.c_str(), fa.fatal_error().c_str());
    }
    return 2;
  }
  fw::PipelineConfig pc = opt.pipeline;
  pc.expected_mask = 0;
  for (auto c : fa.poll_order()) pc.expected_mask = static_cast<std::uint8_t>(pc.expected_mask | algo::bit(c));
  fw::Pipeline<T> pipe(pc);
  if (const char* why = fw::validate(opt.dir, 60)) {
    std::fprintf(err, "mwd-sim replay: %s\n", why);
    return 2;
  }
  fw::Directional<T> dir(opt.dir, pc);
  DirectionalSink sink{opt.surveys_out, opt.dynamics_out, opt.dir_result};
  if (opt.surveys_out) std::fputs(kSurveysCsvHeader, opt.surveys_out);
  if (opt.dynamics_out) std::fputs(kDynamicsCsvHeader, opt.dynamics_out);
  if (opt.table) {
    write_table_header(out);
  } else {
    write_frames_header(out);
  }
  if (wrote_header) *wrote_header = true;
  algo::FrameSamples<double> f;
  std::size_t warned = 0, frames = 0;
  constexpr std::size_t kMaxWarnings = 20;
  auto emit = [&](const fw::FrameResult& r) {
    if (opt.table) {
      write_table_row(out, r);
    } else {
      write_frame_row(out, r);
    }
    ++frames;
    dir.on_result(r, pipe.last_solution(), sink);
  };
  while (stopped() == 0 && fa.next(f)) {
    for (const auto& is : fa.issues()) {
      if (warned++ < kMaxWarnings)
        std::fprintf(err, "mwd-sim replay: %s: line %zu: %s (frame %u flagged)\n", opt.input_name.c_str(), is.line,
                     is.what.c_str(), static_cast<unsigned>(f.seq));
    }
    fa.issues().clear();
    const algo::FrameSamples<T> fs = to_scalar<T>(f);
    dir.push_samples(fs, fw::Flow::kNoInput, fa.accel_saturated(), fa.accel_saturated_t_ns());
    pipe.push(fs, emit);
  }
  pipe.finish(emit);
  if (opt.dir_result) opt.dir_result->counters = dir.counters();
  if (const int sig = stopped()) {  // a read the signal interrupted is no read error
    std::fprintf(err, "mwd-sim replay: stopped by signal %d after %zu frames\n", sig, frames);
    return 128 + sig;
  }
  if (std::ferror(in)) {
    std::fprintf(err, "mwd-sim replay: %s: read error after %zu frames\n", opt.input_name.c_str(), frames);
    return 2;
  }
  if (warned > kMaxWarnings)
    std::fprintf(err, "mwd-sim replay: ... %zu more bad lines not shown\n", warned - kMaxWarnings);
  std::fflush(out);
  if (fa.bad_rows() > 0) {
    std::fprintf(err, "mwd-sim replay: %zu frames written; %zu bad lines, their frames flagged\n", frames,
                 fa.bad_rows());
    return 3;
  }
  return 0;
}

}  // namespace

int run_replay(const ReplayOptions& opt, std::FILE* in, std::FILE* out, std::FILE* err, bool* wrote_header) {
  switch (opt.scalar) {
    case ScalarType::kFloat: return replay_typed<float>(opt, in, out, err, wrote_header);
    case ScalarType::kFixed: return replay_typed<algo::Q32>(opt, in, out, err, wrote_header);
    case ScalarType::kDouble: break;
  }
  return replay_typed<double>(opt, in, out, err, wrote_header);
}

}  // namespace mwd::sim
