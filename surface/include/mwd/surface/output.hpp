// Output formats of mwd-decode: jsonl, csv, WITS level 0 (record 07) and the live terminal table.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/decode.hpp"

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

/// WITS level 0: one record 07 (survey/directional) per complete survey (MWD_SurveyAngles then
/// MWD_SurveyQc of the same node, both ok), framed "&&\r\n" … "!!\r\n", one item a line as
/// 4-digit code + value. Items used (docs/can-protocol.md): 0704 sequence id (survey number),
/// 0705 date (YYMMDD), 0706 time (HHMMSS), 0713 inclination, 0714 azimuth (uncorrected: magnetic),
/// 0716 magnetic toolface or 0717 gravity toolface (per TF_Type). 0708 (survey depth) is not known
/// to the probe and is omitted.
class WitsBuilder {
 public:
  /// Feeds a frame; returns true and fills `record` when a survey is complete.
  bool feed(const CandumpRecord& r, const Decoded& d, std::string& record);

 private:
  struct Angles {
    double inc = 0, azi = 0, tf = 0;
    bool mtf = false, valid = false;
  };
  std::array<Angles, 16> angles_{};
};

/// Latest decoded line per message and node, rendered as a screen (ANSI clear + home).
class LiveTable {
 public:
  void feed(const CandumpRecord& r, const Decoded& d);
  void render(std::string& out, const DecodeStats& st) const;

 private:
  std::array<std::string, fw::can::kNumMsgs * 16> lines_{};
  std::array<std::uint64_t, fw::can::kNumMsgs * 16> count_{};
};

}  // namespace mwd::surface
