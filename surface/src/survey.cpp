#include "mwd/surface/survey.hpp"

#include <cmath>
#include <string_view>

#include "mwd/algo/flags.hpp"

namespace mwd::surface {

namespace can = fw::can;

namespace {

constexpr int sig(can::Msg m, std::string_view name) {
  return can::signal_index(can::def(m), name);
}

constexpr std::uint32_t flag_of(std::string_view signal_name) {
  if (signal_name.substr(0, 4) != "SQC_") return 0;
  const std::string_view f = signal_name.substr(4);
  for (const auto& fn : algo::kFlagNames)
    if (f == fn.name) return fn.bit;
  return 0;
}

// Every SQC_* signal of MWD_SurveyRecQc names a flag of algo/flags.hpp.
constexpr bool every_sqc_is_a_flag() {
  const can::MessageDef& m = can::def(can::Msg::kSurveyRecQc);
  for (std::uint8_t i = 0; i < m.nsig; ++i)
    if (std::string_view(m.sig[i].name).substr(0, 4) == "SQC_" && flag_of(m.sig[i].name) == 0) return false;
  return true;
}
static_assert(every_sqc_is_a_flag(), "an SQC_ signal without its flag in algo/flags.hpp");

// Signal indices (checked at compile time: a renamed signal fails the build here).
constexpr int kNo = 2;  // SurveyNumber: the first signal after the E2E pair in all six
constexpr int kAngInc = sig(can::Msg::kSurveyRecAngles, "Inclination");
constexpr int kAngAzi = sig(can::Msg::kSurveyRecAngles, "Azimuth");
constexpr int kTfTf = sig(can::Msg::kSurveyRecToolface, "Toolface");
constexpr int kTfType = sig(can::Msg::kSurveyRecToolface, "TF_Type");
constexpr int kTfTemp = sig(can::Msg::kSurveyRecToolface, "Temperature");
constexpr int kFldG = sig(can::Msg::kSurveyRecField, "GTotal");
constexpr int kFldB = sig(can::Msg::kSurveyRecField, "BTotal");
constexpr int kSpDip = sig(can::Msg::kSurveyRecSpread, "Dip");
constexpr int kSpInc = sig(can::Msg::kSurveyRecSpread, "IncSd");
constexpr int kSpTf = sig(can::Msg::kSurveyRecSpread, "TfSd");
constexpr int kTmEnd = sig(can::Msg::kSurveyRecTime, "TEnd");
constexpr int kTmSpan = sig(can::Msg::kSurveyRecTime, "Span");
constexpr int kQcAzi = sig(can::Msg::kSurveyRecQc, "AziSd");
constexpr int kQcFrames = sig(can::Msg::kSurveyRecQc, "Frames");
static_assert(kAngInc > 0 && kAngAzi > 0 && kTfTf > 0 && kTfType > 0 && kTfTemp > 0 && kFldG > 0 &&
              kFldB > 0 && kSpDip > 0 && kSpInc > 0 && kSpTf > 0 && kTmEnd > 0 && kTmSpan > 0 && kQcAzi > 0 &&
              kQcFrames > 0);
static_assert(sig(can::Msg::kSurveyRecAngles, "SurveyNumber") == kNo &&
              sig(can::Msg::kSurveyRecToolface, "SurveyNumber") == kNo &&
              sig(can::Msg::kSurveyRecField, "SurveyNumber") == kNo &&
              sig(can::Msg::kSurveyRecSpread, "SurveyNumber") == kNo &&
              sig(can::Msg::kSurveyRecTime, "SurveyNumber") == kNo &&
              sig(can::Msg::kSurveyRecQc, "SurveyNumber") == kNo);
constexpr int kDynState = sig(can::Msg::kDynamics, "MotionState");
constexpr int kDynFlow = sig(can::Msg::kDynamics, "Flow");
constexpr int kDynRpm = sig(can::Msg::kDynamics, "Rpm");
constexpr int kDynMin = sig(can::Msg::kDynamics, "RpmMin");
constexpr int kDynMax = sig(can::Msg::kDynamics, "RpmMax");
constexpr int kVibSs = sig(can::Msg::kDynamicsVib, "StickSlip");
constexpr int kVibLat = sig(can::Msg::kDynamicsVib, "LatVib");
constexpr int kVibAx = sig(can::Msg::kDynamicsVib, "AxVib");
constexpr int kVibShocks = sig(can::Msg::kDynamicsVib, "Shocks");
static_assert(kDynState > 0 && kDynFlow > 0 && kDynRpm > 0 && kDynMin > 0 && kDynMax > 0 && kVibSs > 0 &&
              kVibLat > 0 && kVibAx > 0 && kVibShocks > 0);

/// A frame whose content counts for a record: intact and new.
bool usable(const Decoded& d) {
  return d.msg && d.has_signals && (d.status == Status::kOk || d.status == Status::kCounterGap);
}

/// A survey message with a wrong timestamp only (a time jump) still brings its content: only the
/// closing MWD_SurveyRecQc's time is used (the record's time).
bool usable_for_survey(const Decoded& d) {
  return usable(d) ||
         (d.msg && d.has_signals && d.status == Status::kTimeJump && d.msg->msg != can::Msg::kSurveyRecQc);
}

double val(const Decoded& d, const CandumpRecord& r, int i) {
  return can::unpack(*d.msg, static_cast<std::size_t>(i), r.frame);
}

std::uint32_t uval(const Decoded& d, const CandumpRecord& r, int i) {
  const can::SignalDef& s = d.msg->sig[i];
  return static_cast<std::uint32_t>(can::get_bits(r.frame, s.start, s.len));
}

}  // namespace

std::uint32_t sqc_flag(const can::SignalDef& s) {
  return s.len == 1 ? flag_of(s.name) : 0;
}

bool SurveyAssembler::feed(const CandumpRecord& r, const Decoded& d, SurveyRecord& out) {
  if (!usable_for_survey(d)) return false;
  const auto m = static_cast<unsigned>(d.msg->msg);
  const auto first = static_cast<unsigned>(can::Msg::kSurveyRecAngles);
  if (m < first || m > static_cast<unsigned>(can::Msg::kSurveyRecQc)) return false;
  const unsigned k = m - first;  // 0 Angles .. 5 Qc
  const auto bit = static_cast<std::uint8_t>(1u << k);
  Partial& p = p_[d.node & 0x0Fu];
  const std::uint32_t number = uval(d, r, kNo);
  if (p.have != 0 && (p.rec.survey != number || (p.have & bit) != 0)) {  // interrupted
    ++dropped_;
    p = Partial{};
  }
  p.rec.survey = number;
  p.rec.node = d.node;
  p.have |= bit;
  SurveyRecord& s = p.rec;
  switch (static_cast<can::Msg>(m)) {
    case can::Msg::kSurveyRecAngles:
      s.inc_deg = val(d, r, kAngInc);
      s.azi_deg = val(d, r, kAngAzi);
      break;
    case can::Msg::kSurveyRecToolface:
      s.tf_deg = val(d, r, kTfTf);
      s.mtf = uval(d, r, kTfType) != 0;
      s.temp_c = val(d, r, kTfTemp);
      break;
    case can::Msg::kSurveyRecField:
      s.gtotal_g = val(d, r, kFldG);
      s.btotal_nT = val(d, r, kFldB);
      break;
    case can::Msg::kSurveyRecSpread:
      s.dip_deg = val(d, r, kSpDip);
      s.inc_sd_deg = val(d, r, kSpInc);
      s.tf_sd_deg = val(d, r, kSpTf);
      break;
    case can::Msg::kSurveyRecTime:
      p.tend = val(d, r, kTmEnd);
      p.span = val(d, r, kTmSpan);
      break;
    default: {  // kSurveyRecQc
      s.azi_sd_deg = val(d, r, kQcAzi);
      s.frames = uval(d, r, kQcFrames);
      s.flags = 0;
      for (std::uint8_t i = 0; i < d.msg->nsig; ++i)
        if (uval(d, r, i) != 0) s.flags |= sqc_flag(d.msg->sig[i]);
      if (p.have != 0x3Fu) {  // closed with a message missing
        ++dropped_;
        p = Partial{};
        return false;
      }
      // t_start on TEnd's raw grid (0.01 s): TEnd - Span printed without a rounding tail.
      const double lsb = can::def(can::Msg::kSurveyRecTime).sig[kTmEnd].factor;
      s.t_end_s = p.tend;
      s.t_start_s = std::round((p.tend - p.span) / lsb) * lsb;
      s.t_us = r.t_us;
      out = s;
      ++complete_;
      p = Partial{};
      return true;
    }
  }
  return false;
}

void SurveyAssembler::finish() {
  for (Partial& p : p_) {
    if (p.have != 0) ++dropped_;
    p = Partial{};
  }
}

bool DynamicsAssembler::feed(const CandumpRecord& r, const Decoded& d, DynamicsRecord& out) {
  if (!usable(d)) return false;
  Pending& p = p_[d.node & 0x0Fu];
  if (d.msg->msg == can::Msg::kDynamics) {
    if (p.open) ++dropped_;  // the previous one never got its MWD_DynamicsVib
    p.open = true;
    DynamicsRecord& x = p.rec;
    x = DynamicsRecord{};
    x.node = d.node;
    x.t_us = r.t_us;  // of the first half, until the pair closes
    x.state = static_cast<std::uint8_t>(uval(d, r, kDynState));
    x.flow = static_cast<std::uint8_t>(uval(d, r, kDynFlow));
    x.rpm = val(d, r, kDynRpm);
    x.rpm_min = val(d, r, kDynMin);
    x.rpm_max = val(d, r, kDynMax);
    return false;
  }
  if (d.msg->msg != can::Msg::kDynamicsVib) return false;
  if (!p.open || r.t_us - p.rec.t_us > kDynamicsPairMaxUs || r.t_us < p.rec.t_us) {
    dropped_ += p.open ? 2u : 1u;  // both halves unpaired
    p.open = false;
    return false;
  }
  DynamicsRecord& x = p.rec;
  x.t_us = r.t_us;
  x.stick_slip = val(d, r, kVibSs);
  x.lat_vib_g = val(d, r, kVibLat);
  x.ax_vib_g = val(d, r, kVibAx);
  x.shocks = uval(d, r, kVibShocks);
  p.open = false;
  out = x;
  ++complete_;
  return true;
}

void DynamicsAssembler::finish() {
  for (Pending& p : p_) {
    if (p.open) ++dropped_;
    p.open = false;
  }
}

}  // namespace mwd::surface
