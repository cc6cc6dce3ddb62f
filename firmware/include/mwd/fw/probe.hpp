// The probe's frame processing after the sampler, as one object: raw frame → front end
// (calibration, per-channel checks) → pipeline (correction, solution, QC) → CAN telemetry
// (scheduler, packers, transmit queue). The MCU images run it behind their sampling loop;
// `mwd-probe-host` runs the very same object on a raw-frame log, which is how the images are
// checked against the host build. Templated on the scalar; no heap, no exceptions, no I/O: the
// results go to an output object with
//     void frame(const FrameResult&);                     // every frame, in order
//     void can(std::int64_t t_ns, const can::Frame&);     // each CAN frame at its bus end time
//     void survey(const SurveyRecord&);                   // a survey taken (fw/directional.hpp)
//     void dynamics(const DynamicsRecord&);               // a dynamics period's end
// and, optionally, void untimed_begin() / untimed_end() around what the probe does only for its
// tests and logs (the result's sink and hash, the simulated bus), which a harness that times the
// frame's work leaves out (firmware/app/mcu_main.cpp; docs/mcu-time-budget.md).
// The directional module (motion state, surveys, dynamics) runs on every frame result.
// CAN frames are put on a simulated bus of the default bitrate (each taking its worst-case
// length), at the instant the frame's data is complete (its reference instant + one frame).
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "mwd/algo/calibration.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/fw/can/schedule.hpp"
#include "mwd/fw/can/command.hpp"
#include "mwd/fw/can/telemetry.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/front_end.hpp"
#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/fw/text.hpp"

namespace mwd::fw {

struct ProbeSetup {
  PipelineConfig pipe{};
  FrontEndConfig front{};
  DirectionalConfig dir{};
  std::uint8_t node = 0;
  std::int64_t frame_ns = 8'000'000;  ///< frame period, for the CAN timing
  std::uint32_t resets = 0;  ///< watchdog resets since power-on (MWD_Health ResetCount)
};

/// FNV-1a over the bits of every FrameResult field: equal hashes ⇔ bit-identical results.
class ResultHash {
 public:
  void add(const FrameResult& r) {
    for (double v : {r.t_s(), r.inc_deg, r.azi_deg, r.tf_deg, r.gtotal_g, r.btotal_nT, r.dip_deg}) {
      std::uint64_t b = 0;
      static_assert(sizeof(b) == sizeof(v));
      __builtin_memcpy(&b, &v, sizeof(b));
      mix(b);
    }
    mix(static_cast<std::uint64_t>(r.tf_type) | (static_cast<std::uint64_t>(r.flags) << 8) |
        (static_cast<std::uint64_t>(r.seq) << 40));
  }
  std::uint64_t value() const { return h_; }

 private:
  void mix(std::uint64_t b) {
    for (int i = 0; i < 8; ++i) {
      h_ ^= (b >> (8 * i)) & 0xFFu;
      h_ *= 0x100000001B3ull;
    }
  }
  std::uint64_t h_ = 0xCBF29CE484222325ull;
};

namespace detail {
template <class Out, class = void>
struct HasUntimed : std::false_type {};
template <class Out>
struct HasUntimed<Out, std::void_t<decltype(std::declval<Out&>().untimed_begin())>> : std::true_type {};
}  // namespace detail

/// NSurveys: survey records kept for REQUEST_SURVEY; NWindow: the longest stick-slip window in
/// dynamics periods; NRing: the longest toolface smoothing window in frames (fw/directional.hpp);
/// NTx: the CAN transmit queue's frames, emptied after every result (one result releases at most
/// 17: 9 of the schedule, 2 of a dynamics period's end, 6 of a survey; a REQUEST_SURVEY adds 6
/// before the next result). None changes a result.
template <class T, std::size_t NSurveys = 16, std::size_t NWindow = 60, std::size_t NRing = 31,
          std::size_t NTx = 32>
class Probe {
 public:
  using DirectionalT = Directional<T, NSurveys, NWindow, NRing>;

  Probe(const BoardConfig& board, const algo::Calibration<T>& cal, bool calibrated, const ProbeSetup& setup)
      : frame_ns_(setup.frame_ns),
        resets_(setup.resets),
        calibrated_(calibrated),
        front_(board, cal, calibrated, setup.front),
        pipe_(setup.pipe),
        dir_(setup.dir, setup.pipe),
        sched_(setup.node, can::Rates{}) {}

  /// nullptr if `s` is usable on this probe, else what is wrong.
  static const char* validate_setup(const ProbeSetup& s) {
    if (const char* why = validate(s.pipe)) return why;
    return validate(s.dir, NWindow, NRing);
  }

  /// The flow input's state for the frames that follow (Flow::kNoInput where there is none).
  void set_flow(Flow f) { flow_ = f; }

  /// One raw frame in; its results (and those it releases, for a method with a lag) out.
  template <class Out>
  void process(const RawFrame& raw, const SamplerCounters& counters, Out& out) {
    front_.process(raw, cf_);
    {
      bool sat = false;
      std::int64_t t_sat = 0;
      for (std::size_t i = 0; i < 3; ++i) {
        if (((static_cast<unsigned>(cf_.s.present) >> i) & 1u) && (cf_.ch_flags[i] & algo::kFlagSaturated) &&
            (!sat || cf_.s.t_ns[i] < t_sat)) {
          t_sat = cf_.s.t_ns[i];
          sat = true;
        }
      }
      dir_.push_samples(cf_.s, flow_, sat, t_sat);
    }
    raw_codes_.code = raw.code;  // for the raw diagnostics messages (off unless raw_ms is set)
    raw_codes_.seq = raw.seq;
    using algo::Channel;
    if (cf_.s.has(Channel::vsup)) supply_v_ = cf_.s[Channel::vsup];
    if (cf_.s.has(Channel::temp)) temp_c_ = cf_.s[Channel::temp];
    counters_ = counters;
    pipe_.push(cf_.s, [&](const FrameResult& r) { emit(r, out); });
  }

  /// End of input: the frames a method still holds.
  template <class Out>
  void finish(Out& out) {
    pipe_.finish([&](const FrameResult& r) { emit(r, out); });
  }

  /// Telemetry rates (a SET_RATES / SET_RAW_DIAG command); the phases restart at the next frame.
  void set_rates(const can::Rates& r) { sched_.set_rates(r); }
  const can::Rates& rates() const { return sched_.rates(); }
  /// A REQUEST_SURVEY command: survey `number` (0 = the latest) goes out with the next frame.
  /// False if it is not kept (the command's ack says OUT_OF_RANGE: can::SurveyRange).
  bool request_survey(std::uint16_t number) {
    const SurveyRecord* s = dir_.survey(number);
    if (!s) return false;
    sched_.template send_survey<T>(*s, q_);
    return true;
  }
  /// The survey numbers kept, for the command processor.
  can::SurveyRange survey_range() const {
    const SurveyRecord* s = dir_.survey(0);
    return s ? can::SurveyRange{s->number, static_cast<std::uint16_t>(dir_.surveys_kept())} : can::SurveyRange{};
  }
  const DirectionalT& directional() const { return dir_; }

  const CalibratedFrame<T>& last_calibrated() const { return cf_; }
  std::uint64_t frames_out() const { return frames_out_; }
  std::uint64_t hash() const { return hash_.value(); }
  std::uint64_t tx_dropped() const { return q_.dropped(); }

 private:
  template <class Out>
  void emit(const FrameResult& r, Out& out) {
    ++frames_out_;
    untimed(out, true);  // the sink and the hash: the tests' check, not the probe's work
    out.frame(r);
    hash_.add(r);
    untimed(out, false);
    // The frame's data is complete one frame after its reference instant.
    const std::int64_t now_ns = r.t_ref_ns_bounded() + frame_ns_;
    can::HealthT<T> h;
    h.state = can::ProbeState::kSampling;
    h.calibrated = calibrated_;
    h.resets = resets_;
    h.supply_v = supply_v_;
    h.temp_c = temp_c_;
    h.overruns = counters_.overruns;
    h.dropped_conversions = counters_.dropped;
    sched_.tick(now_ns, &r, &pipe_.last_values(), h, &raw_codes_, q_);
    struct Sink {
      Probe& p;
      Out& o;
      void survey(const SurveyRecord& s) {
        p.sched_.template send_survey<T>(s, p.q_);
        o.survey(s);
      }
      void dynamics(const DynamicsRecord& d) {
        p.sched_.template send_dynamics<T>(d, p.q_);
        o.dynamics(d);
      }
    } sink{*this, out};
    dir_.on_result(r, pipe_.last_solution(), sink);
    // The frames are queued: the simulated bus that takes them (for the CAN log) is not the
    // frame's work.
    untimed(out, true);
    constexpr std::int64_t kBitNs = 1000000000LL / can::kDefaultBitrate;
    can::Frame f;
    while (q_.pop(f)) {
      const std::int64_t start = bus_free_ns_ > now_ns ? bus_free_ns_ : now_ns;
      bus_free_ns_ = start + static_cast<std::int64_t>(can::frame_bits_worst(f.dlc, f.extended)) * kBitNs;
      out.can(bus_free_ns_, f);
    }
    untimed(out, false);
  }

  template <class Out>
  static void untimed(Out& out, bool begin) {
    if constexpr (detail::HasUntimed<Out>::value) {
      if (begin) out.untimed_begin();
      else out.untimed_end();
    }
  }

  // Of the setup, what emit() reads (the parts keep their own configurations): a copy of the whole
  // ProbeSetup was 248 B of the M0's 16 KiB of RAM.
  std::int64_t frame_ns_;
  std::uint32_t resets_;
  bool calibrated_;
  FrontEnd<T> front_;
  Pipeline<T> pipe_;
  DirectionalT dir_;
  Flow flow_ = Flow::kNoInput;
  can::TxQueue<NTx> q_;
  can::Scheduler<NTx> sched_;
  CalibratedFrame<T> cf_{};
  can::RawCodes raw_codes_{};
  SamplerCounters counters_{};
  T supply_v_ = T(0), temp_c_ = T(0);
  std::int64_t bus_free_ns_ = 0;
  std::uint64_t frames_out_ = 0;
  ResultHash hash_;
};

/// The frames CSV header and one row (README "Frames CSV"), as the host tools write them.
inline constexpr const char* kFramesCsvHeader =
    "t_s,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,tf_type,flags,seq,flag_names\n";

template <std::size_t N>
MWD_FW_TEXT_OUT void format_frame_row(const FrameResult& r, Line<N>& l) {
  l.fixed(r.t_s(), 9).ch(',').fixed(r.inc_deg, 6).ch(',').fixed(r.azi_deg, 6).ch(',').fixed(r.tf_deg, 6).ch(',');
  l.fixed(r.gtotal_g, 7).ch(',').fixed(r.btotal_nT, 3).ch(',').fixed(r.dip_deg, 6).ch(',');
  l.str(algo::to_string(r.tf_type)).ch(',').u64(r.flags).ch(',').u64(r.seq).ch(',').flag_names(r.flags).ch('\n');
}

/// candump -L: "(sec.usec) IFACE ID#DATA", time 0 at kCandumpEpochUs.
inline constexpr std::int64_t kCandumpEpochUs = 1700000000LL * 1000000LL;

template <std::size_t N>
MWD_FW_TEXT_OUT void format_candump(std::int64_t t_ns, const char* iface, const can::Frame& f, Line<N>& l) {
  const std::int64_t t_us = kCandumpEpochUs + t_ns / 1000;
  l.ch('(').i64(t_us / 1000000).ch('.');
  const std::int64_t frac = t_us % 1000000;
  for (std::int64_t d = 100000; d > 0; d /= 10) l.ch(static_cast<char>('0' + (frac / d) % 10));
  l.str(") ").str(iface).ch(' ');
  if (f.extended) l.hex(f.id, 8);
  else l.hex(f.id, 3);
  l.ch('#');
  for (std::size_t i = 0; i < f.dlc && i < can::kMaxDlc; ++i) l.hex(f.data[i], 2);
  l.ch('\n');
}

}  // namespace mwd::fw
