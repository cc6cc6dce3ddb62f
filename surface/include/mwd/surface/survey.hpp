// Records the decoder assembles from several frames (docs/can-protocol.md, "Survey records" and
// "Drilling dynamics"):
//
//   survey record    the six MWD_SurveyRec* messages of one SurveyNumber of one node (Angles,
//                    Toolface, Field, Spread, Time, Qc, sent back to back when the probe takes a
//                    survey at rest and again on REQUEST_SURVEY); MWD_SurveyRecQc closes it.
//   dynamics record  MWD_Dynamics then MWD_DynamicsVib of one node, one pair per dynamics period;
//                    MWD_DynamicsVib closes it.
//
// Only frames whose content is intact and new count: status ok or counter gap (the gap is about
// frames lost before this one, which the record they belonged to misses). crc, length, repeat and
// stale frames are ignored, so the record they belonged to is incomplete; a time-jump frame counts
// for a survey record (its content is intact, its time unused) unless it is the closing one. An
// incomplete record is dropped and counted: a survey closed by its Qc with a message missing, one interrupted
// by a frame of another number (or a second copy of a message it has), one still open at the end of the input
// (finish()); a dynamics message without its partner (MWD_DynamicsVib must follow its MWD_Dynamics within
// kDynamicsPairMaxUs). State: a fixed record per node, no heap.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"

namespace mwd::surface {

/// One survey record, with the fields of the mwd-sim surveys CSV (+ tf type and the node).
struct SurveyRecord {
  std::int64_t t_us = 0;  ///< candump time of the closing frame (MWD_SurveyRecQc)
  std::uint8_t node = 0;
  std::uint32_t survey = 0;  ///< SurveyNumber
  double t_start_s = 0;      ///< TEnd - Span, probe clock
  double t_end_s = 0;        ///< TEnd: instant of the last averaged frame, probe clock
  std::uint32_t frames = 0;  ///< frames averaged
  double inc_deg = 0, azi_deg = 0, tf_deg = 0;
  bool mtf = false;  ///< TF_Type: magnetic toolface (else gravity)
  double gtotal_g = 0, btotal_nT = 0, dip_deg = 0, temp_c = 0;
  double inc_sd_deg = 0, azi_sd_deg = 0, tf_sd_deg = 0;
  std::uint32_t flags = 0;  ///< the algo flag word (algo/flags.hpp) rebuilt from the SQC_* bits
};

/// One dynamics record, with the fields of the mwd-sim dynamics CSV (+ flow and the node).
struct DynamicsRecord {
  std::int64_t t_us = 0;  ///< candump time of the closing frame (MWD_DynamicsVib)
  std::uint8_t node = 0;
  std::uint8_t state = 0;  ///< MotionState raw value (0 STATIC, 1 SLIDING, 2 ROTATING)
  std::uint8_t flow = 0;   ///< Flow raw value (0 OFF, 1 ON, 3 NO_INPUT)
  double rpm = 0, rpm_min = 0, rpm_max = 0, stick_slip = 0, lat_vib_g = 0, ax_vib_g = 0;
  std::uint32_t shocks = 0;
};

struct RecordStats {
  std::uint64_t surveys = 0, surveys_dropped = 0, dynamics = 0, dynamics_dropped = 0;
};

/// The longest time from MWD_Dynamics to its MWD_DynamicsVib. The probe queues the two together
/// (adjacent priorities: only a few more urgent frames, under a millisecond each, can come between)
/// and the shortest dynamics period is 0.1 s, so a longer wait means the two halves are of
/// different periods (the partners of both were lost).
inline constexpr std::int64_t kDynamicsPairMaxUs = 50000;

/// The algo flag bit of an SQC_* signal of MWD_SurveyRecQc (by name: SQC_X carries flag X of
/// algo::kFlagNames), or 0 if it is not an SQC_* signal.
std::uint32_t sqc_flag(const fw::can::SignalDef& s);

class SurveyAssembler {
 public:
  /// Feeds a decoded frame; returns true and fills `out` when it closes a complete record.
  bool feed(const CandumpRecord& r, const Decoded& d, SurveyRecord& out);
  /// End of input: a record still open is incomplete (dropped, counted).
  void finish();
  std::uint64_t complete() const { return complete_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Partial {
    SurveyRecord rec;
    double tend = 0, span = 0;
    std::uint8_t have = 0;  ///< bit k: message k of the six received
  };
  std::array<Partial, 16> p_{};
  std::uint64_t complete_ = 0, dropped_ = 0;
};

class DynamicsAssembler {
 public:
  /// Feeds a decoded frame; returns true and fills `out` when it closes a complete pair.
  bool feed(const CandumpRecord& r, const Decoded& d, DynamicsRecord& out);
  /// End of input: an MWD_Dynamics still waiting for its partner is dropped (counted).
  void finish();
  std::uint64_t complete() const { return complete_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Pending {
    DynamicsRecord rec;
    bool open = false;
  };
  std::array<Pending, 16> p_{};
  std::uint64_t complete_ = 0, dropped_ = 0;
};

}  // namespace mwd::surface
