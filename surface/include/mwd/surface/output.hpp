// Output formats of mwd-decode: jsonl, csv, WITS level 0 (record 07), the live terminal table and
// the survey / dynamics record CSV files.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/survey.hpp"

namespace mwd::surface {

/// One JSON object per frame + '\n':
/// {"t_s":…,"iface":"can0","id":"18D00030","node":0,"message":"MWD_FastToolface",
///  "signals":{"E2E_CRC":…,…},"status":"ok"}; unknown id: "node":null,"message":null,"signals":{}.
void append_jsonl(std::string& out, const CandumpRecord& r, const Decoded& d);

/// Long CSV: one row per signal (a frame without signals: one row with empty signal and value).
void append_csv_header(std::string& out);
void append_csv(std::string& out, const CandumpRecord& r, const Decoded& d);

/// A physical value as text ("%.10g": exact for every factor of the protocol).
std::size_t format_value(double v, char* buf, std::size_t cap);
/// Signal s's physical value from its raw bits, as format_value(from_raw(s, bits)) prints it
/// (from the integer when the factor is a power of ten and the offset 0).
std::size_t format_signal(const fw::can::SignalDef& s, std::uint64_t bits, char* buf, std::size_t cap);

/// WITS level 0: one record 07 (survey/directional) per complete survey record (survey.hpp; the
/// continuous stream gives none), framed "&&\r\n" … "!!\r\n", one item a line as 4-digit code +
/// value. Items used (docs/can-protocol.md): 0704 sequence id (SurveyNumber), 0705 date (YYMMDD)
/// and 0706 time (HHMMSS) of the closing frame, 0713 inclination, 0714 azimuth (uncorrected:
/// magnetic), 0716 magnetic toolface or 0717 gravity toolface (per TF_Type); angles with 3
/// decimals (the record's LSBs are 0.001 and 0.002 deg). 0708 (survey depth) is not known to the
/// probe and is omitted.
void append_wits07(std::string& out, const SurveyRecord& s);

// ---- records (survey.hpp) ----------------------------------------------------------------------
/// candump time 0 of the simulated probe (`mwd-sim run --can-log`: simulation t = 0 is
/// 1700000000.000000): the dynamics CSV's t_s is the candump time of the closing frame minus this.
inline constexpr std::int64_t kSimEpochUs = 1700000000LL * 1000000LL;

/// The CSV files of --surveys-out / --dynamics-out: the headers of `mwd-sim run --surveys-out /
/// --dynamics-out`, one row per record, values "%.10g" (every LSB kept), flag_names '|'-joined.
inline constexpr const char* kSurveysCsvHeader =
    "survey,t_start_s,t_end_s,frames,inc_deg,azi_deg,tf_deg,gtotal_g,btotal_nT,dip_deg,temp_c,inc_sd_deg,"
    "azi_sd_deg,tf_sd_deg,flags,flag_names\n";
inline constexpr const char* kDynamicsCsvHeader =
    "t_s,state,rpm,rpm_min,rpm_max,stick_slip,lat_vib_g,ax_vib_g,shocks\n";
void append_survey_row(std::string& out, const SurveyRecord& s);
void append_dynamics_row(std::string& out, const DynamicsRecord& x);

/// jsonl, one line per record, after the line of its closing frame `r` (its time and interface):
/// {"t_s":…,"iface":"can0","record":"survey","node":0,"survey":3,"t_start_s":…,"t_end_s":…,
///  "frames":…,"inc_deg":…,"azi_deg":…,"tf_deg":…,"tf_type":"GTF","gtotal_g":…,"btotal_nT":…,
///  "dip_deg":…,"temp_c":…,"inc_sd_deg":…,"azi_sd_deg":…,"tf_sd_deg":…,"flags":…,"flag_names":"…"}
/// {"t_s":…,"iface":"can0","record":"dynamics","node":0,"state":"ROTATING","flow":"ON","rpm":…,
///  "rpm_min":…,"rpm_max":…,"stick_slip":…,"lat_vib_g":…,"ax_vib_g":…,"shocks":…}
void append_survey_jsonl(std::string& out, const CandumpRecord& r, const SurveyRecord& s);
void append_dynamics_jsonl(std::string& out, const CandumpRecord& r, const DynamicsRecord& x);

/// Long CSV: one row per field of the jsonl record (the same names and values), id empty,
/// message SURVEY_RECORD / DYNAMICS_RECORD, status ok.
void append_survey_csv(std::string& out, const CandumpRecord& r, const SurveyRecord& s);
void append_dynamics_csv(std::string& out, const CandumpRecord& r, const DynamicsRecord& x);

/// The value-table text of a raw value of a signal, or nullptr.
const char* value_text(const fw::can::SignalDef& s, std::int64_t raw);

/// Latest decoded line per message and node, rendered as a screen (ANSI clear + home).
/// Below them, apart from the stream: the latest kSurveys survey records (node, number, inc, azi,
/// tf, flags) and the latest dynamics record of each node.
class LiveTable {
 public:
  static constexpr std::size_t kSurveys = 8;
  void feed(const CandumpRecord& r, const Decoded& d);
  void feed(const SurveyRecord& s);
  void feed(const DynamicsRecord& x);
  void render(std::string& out, const DecodeStats& st, const RecordStats& rs = RecordStats{}) const;

 private:
  std::array<std::string, fw::can::kNumMsgs * 16> lines_{};
  std::array<std::uint64_t, fw::can::kNumMsgs * 16> count_{};
  std::array<SurveyRecord, kSurveys> surveys_{};  ///< ring, oldest first from surveys_n_ % kSurveys
  std::uint64_t surveys_n_ = 0;
  std::array<DynamicsRecord, 16> dynamics_{};
  std::array<bool, 16> has_dynamics_{};
};

}  // namespace mwd::surface
