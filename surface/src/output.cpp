#include "mwd/surface/output.hpp"

#include <cstdio>
#include <ctime>
#include <string_view>

#include "mwd/algo/flags.hpp"

namespace mwd::surface {

namespace can = fw::can;

namespace {

void append_t(std::string& out, std::int64_t t_us) {
  char b[40];
  // Negative times (a dynamics t_s of a log older than the simulator's epoch): sign, then |t|.
  const bool neg = t_us < 0;
  const auto a =
      neg ? static_cast<unsigned long long>(-(t_us + 1)) + 1u : static_cast<unsigned long long>(t_us);
  const int n = std::snprintf(b, sizeof b, "%s%llu.%06llu", neg ? "-" : "", a / 1000000u, a % 1000000u);
  if (n > 0) out.append(b, static_cast<std::size_t>(n));
}

void append_id(std::string& out, const can::Frame& f) {
  char b[16];
  const int n = std::snprintf(b, sizeof b, f.extended ? "%08X" : "%03X", static_cast<unsigned>(f.id));
  if (n > 0) out.append(b, static_cast<std::size_t>(n));
}

void append_value(std::string& out, double v) {
  char b[40];
  out.append(b, format_value(v, b, sizeof b));
}

}  // namespace

std::size_t format_value(double v, char* buf, std::size_t cap) {
  const int n = std::snprintf(buf, cap, "%.10g", v);
  if (n <= 0) return 0;
  return static_cast<std::size_t>(n) < cap ? static_cast<std::size_t>(n) : cap - 1;
}

void append_jsonl(std::string& out, const CandumpRecord& r, const Decoded& d) {
  out += "{\"t_s\":";
  append_t(out, r.t_us);
  out += ",\"iface\":\"";
  out += r.iface;
  out += "\",\"id\":\"";
  append_id(out, r.frame);
  out += "\",\"node\":";
  if (d.msg) {
    out += std::to_string(d.node);
    out += ",\"message\":\"";
    out += d.msg->name;
    out += '"';
  } else {
    out += "null,\"message\":null";
  }
  out += ",\"signals\":{";
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    bool first = true;
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i) {
      const can::SignalDef& s = d.msg->sig[i];
      if (!can::signal_active(s, mux)) continue;
      if (!first) out += ',';
      first = false;
      out += '"';
      out += s.name;
      out += "\":";
      append_value(out, can::unpack(*d.msg, i, r.frame));
    }
  }
  out += "},\"status\":\"";
  out += to_string(d.status);
  out += "\"}\n";
}

void append_csv_header(std::string& out) {
  out += "t_s,iface,id,node,message,status,signal,value\n";
}

void append_csv(std::string& out, const CandumpRecord& r, const Decoded& d) {
  auto prefix = [&] {
    append_t(out, r.t_us);
    out += ',';
    out += r.iface;
    out += ',';
    append_id(out, r.frame);
    out += ',';
    if (d.msg) {
      out += std::to_string(d.node);
      out += ',';
      out += d.msg->name;
    } else {
      out += ',';
    }
    out += ',';
    out += to_string(d.status);
    out += ',';
  };
  bool any = false;
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i) {
      const can::SignalDef& s = d.msg->sig[i];
      if (!can::signal_active(s, mux)) continue;
      prefix();
      out += s.name;
      out += ',';
      append_value(out, can::unpack(*d.msg, i, r.frame));
      out += '\n';
      any = true;
    }
  }
  if (!any) {
    prefix();
    out += ",\n";
  }
}

void append_wits07(std::string& out, const SurveyRecord& s) {
  const std::int64_t secs_i = s.t_us >= 0 ? s.t_us / 1000000 : -((-s.t_us + 999999) / 1000000);
  const auto secs = static_cast<std::time_t>(secs_i);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char b[256];
  const int n = std::snprintf(
      b, sizeof b,
      "&&\r\n0704%u\r\n0705%02d%02d%02d\r\n0706%02d%02d%02d\r\n0713%.3f\r\n0714%.3f\r\n%s%.3f\r\n!!\r\n",
      static_cast<unsigned>(s.survey), ((tm.tm_year % 100) + 100) % 100, tm.tm_mon + 1, tm.tm_mday,
      tm.tm_hour, tm.tm_min, tm.tm_sec, s.inc_deg, s.azi_deg, s.mtf ? "0716" : "0717", s.tf_deg);
  if (n > 0)
    out.append(b, static_cast<std::size_t>(n) < sizeof b ? static_cast<std::size_t>(n) : sizeof b - 1);
}

// ---- records -----------------------------------------------------------------------------------

const char* value_text(const can::SignalDef& s, std::int64_t raw) {
  for (std::uint8_t i = 0; i < s.nvalues; ++i)
    if (s.values[i].value == raw) return s.values[i].text;
  return nullptr;
}

namespace {

/// One field of a record: a number, or a text (`text` non-null); `in_file`: a column of the
/// --surveys-out / --dynamics-out CSV.
struct Field {
  const char* name;
  double num;
  const char* text;
  bool in_file;
};

void append_flag_names(std::string& out, std::uint32_t flags) {
  bool first = true;
  for (const auto& fn : algo::kFlagNames) {
    if (!(flags & fn.bit)) continue;
    if (!first) out += '|';
    out += fn.name;
    first = false;
  }
}

void append_field_value(std::string& out, const Field& f) {
  if (f.text) {
    out += f.text;
  } else {
    append_value(out, f.num);
  }
}

/// A raw enum value as its value-table text, else as a number (into buf).
const char* enum_text(can::Msg m, const char* signal, std::uint8_t raw, char (&buf)[8]) {
  const can::MessageDef& d = can::def(m);
  const int i = can::signal_index(d, signal);
  const char* t = i >= 0 ? value_text(d.sig[i], raw) : nullptr;
  if (t) return t;
  static_cast<void>(std::snprintf(buf, sizeof buf, "%u", static_cast<unsigned>(raw)));  // fits: <= 255
  return buf;
}

template <std::size_t N>
using Fields = std::array<Field, N>;

Fields<17> survey_fields(const SurveyRecord& s, const std::string& names) {
  return {{{"survey", static_cast<double>(s.survey), nullptr, true},
           {"t_start_s", s.t_start_s, nullptr, true},
           {"t_end_s", s.t_end_s, nullptr, true},
           {"frames", static_cast<double>(s.frames), nullptr, true},
           {"inc_deg", s.inc_deg, nullptr, true},
           {"azi_deg", s.azi_deg, nullptr, true},
           {"tf_deg", s.tf_deg, nullptr, true},
           {"tf_type", 0, s.mtf ? "MTF" : "GTF", false},
           {"gtotal_g", s.gtotal_g, nullptr, true},
           {"btotal_nT", s.btotal_nT, nullptr, true},
           {"dip_deg", s.dip_deg, nullptr, true},
           {"temp_c", s.temp_c, nullptr, true},
           {"inc_sd_deg", s.inc_sd_deg, nullptr, true},
           {"azi_sd_deg", s.azi_sd_deg, nullptr, true},
           {"tf_sd_deg", s.tf_sd_deg, nullptr, true},
           {"flags", static_cast<double>(s.flags), nullptr, true},
           {"flag_names", 0, names.c_str(), true}}};
}

Fields<9> dynamics_fields(const DynamicsRecord& x, char (&state)[8], char (&flow)[8]) {
  return {{{"state", 0, enum_text(can::Msg::kDynamics, "MotionState", x.state, state), true},
           {"flow", 0, enum_text(can::Msg::kDynamics, "Flow", x.flow, flow), false},
           {"rpm", x.rpm, nullptr, true},
           {"rpm_min", x.rpm_min, nullptr, true},
           {"rpm_max", x.rpm_max, nullptr, true},
           {"stick_slip", x.stick_slip, nullptr, true},
           {"lat_vib_g", x.lat_vib_g, nullptr, true},
           {"ax_vib_g", x.ax_vib_g, nullptr, true},
           {"shocks", static_cast<double>(x.shocks), nullptr, true}}};
}

template <std::size_t N>
void jsonl_record(std::string& out, const CandumpRecord& r, const char* kind, std::uint8_t node,
                  const Fields<N>& fields) {
  out += "{\"t_s\":";
  append_t(out, r.t_us);
  out += ",\"iface\":\"";
  out += r.iface;
  out += "\",\"record\":\"";
  out += kind;
  out += "\",\"node\":";
  out += std::to_string(node);
  for (const Field& f : fields) {
    out += ",\"";
    out += f.name;
    out += "\":";
    if (f.text) out += '"';
    append_field_value(out, f);
    if (f.text) out += '"';
  }
  out += "}\n";
}

template <std::size_t N>
void csv_record(std::string& out, const CandumpRecord& r, const char* message, std::uint8_t node,
                const Fields<N>& fields) {
  for (const Field& f : fields) {
    append_t(out, r.t_us);
    out += ',';
    out += r.iface;
    out += ",,";
    out += std::to_string(node);
    out += ',';
    out += message;
    out += ",ok,";
    out += f.name;
    out += ',';
    append_field_value(out, f);
    out += '\n';
  }
}

template <std::size_t N>
void file_row(std::string& out, const Fields<N>& fields, bool first) {
  for (const Field& f : fields) {
    if (!f.in_file) continue;
    if (!first) out += ',';
    first = false;
    append_field_value(out, f);
  }
  out += '\n';
}

}  // namespace

void append_survey_row(std::string& out, const SurveyRecord& s) {
  std::string names;
  append_flag_names(names, s.flags);
  file_row(out, survey_fields(s, names), true);
}

void append_dynamics_row(std::string& out, const DynamicsRecord& x) {
  append_t(out, x.t_us - kSimEpochUs);
  char st[8], fl[8];
  file_row(out, dynamics_fields(x, st, fl), false);
}

void append_survey_jsonl(std::string& out, const CandumpRecord& r, const SurveyRecord& s) {
  std::string names;
  append_flag_names(names, s.flags);
  jsonl_record(out, r, "survey", s.node, survey_fields(s, names));
}

void append_dynamics_jsonl(std::string& out, const CandumpRecord& r, const DynamicsRecord& x) {
  char st[8], fl[8];
  jsonl_record(out, r, "dynamics", x.node, dynamics_fields(x, st, fl));
}

void append_survey_csv(std::string& out, const CandumpRecord& r, const SurveyRecord& s) {
  std::string names;
  append_flag_names(names, s.flags);
  csv_record(out, r, "SURVEY_RECORD", s.node, survey_fields(s, names));
}

void append_dynamics_csv(std::string& out, const CandumpRecord& r, const DynamicsRecord& x) {
  char st[8], fl[8];
  csv_record(out, r, "DYNAMICS_RECORD", x.node, dynamics_fields(x, st, fl));
}

void LiveTable::feed(const CandumpRecord& r, const Decoded& d) {
  if (!d.msg) return;
  const std::size_t k = static_cast<std::size_t>(d.msg->msg) * 16u + d.node;
  ++count_[k];
  if (!d.has_signals) return;
  std::string& l = lines_[k];
  l.clear();
  const std::int32_t mux = can::mux_value(*d.msg, r.frame);
  for (std::uint8_t i = 2; i < d.msg->nsig; ++i) {
    const can::SignalDef& s = d.msg->sig[i];
    if (!can::signal_active(s, mux)) continue;
    const double v = can::unpack(*d.msg, i, r.frame);
    // QC flag bits (QC_* of the stream, SQC_* of a survey record): only the raised ones, by name.
    const std::string_view nm(s.name);
    const std::size_t qc = s.len != 1 ? 0 : nm.substr(0, 3) == "QC_" ? 3 : nm.substr(0, 4) == "SQC_" ? 4 : 0;
    if (qc) {
      if (v > 0.5) {
        l += ' ';
        l += s.name + qc;
      }
      continue;
    }
    l += ' ';
    l += s.name;
    l += '=';
    append_value(l, v);
    if (s.unit[0]) l += s.unit;
  }
  l += "  [";
  l += to_string(d.status);
  l += ']';
}

void LiveTable::feed(const SurveyRecord& s) {
  surveys_[surveys_n_++ % kSurveys] = s;
}

void LiveTable::feed(const DynamicsRecord& x) {
  dynamics_[x.node & 0x0Fu] = x;
  has_dynamics_[x.node & 0x0Fu] = true;
}

void LiveTable::render(std::string& out, const DecodeStats& st, const RecordStats& rs) const {
  out += "\x1b[H\x1b[2J";
  char b[256];
  int n =
      std::snprintf(b, sizeof b, "mwd-decode: %llu frames, %llu malformed lines, %llu lost by counter\n",
                    static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.malformed),
                    static_cast<unsigned long long>(st.lost));
  if (n > 0) out.append(b, static_cast<std::size_t>(n));
  for (std::size_t s = 0; s < kNumStatus; ++s) {
    n = std::snprintf(b, sizeof b, "  %s %llu", kStatusNames[s],
                      static_cast<unsigned long long>(st.by_status[s]));
    if (n > 0) out.append(b, static_cast<std::size_t>(n));
  }
  out += "\n\n";
  for (std::size_t k = 0; k < lines_.size(); ++k) {
    if (!count_[k]) continue;
    n = std::snprintf(b, sizeof b, "%-21s node %2zu  %8llu |", can::kMessages[k / 16].name, k % 16,
                      static_cast<unsigned long long>(count_[k]));
    if (n > 0) out.append(b, static_cast<std::size_t>(n));
    out += lines_[k];
    out += '\n';
  }
  // The records, apart from the stream above.
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  n = std::snprintf(b, sizeof b, "\nsurvey records: %llu complete, %llu dropped (incomplete); latest %zu:\n",
                    u(rs.surveys), u(rs.surveys_dropped), kSurveys);
  if (n > 0) out.append(b, static_cast<std::size_t>(n));
  out += "  node  survey   inc_deg   azi_deg    tf_deg type  flags\n";
  const std::uint64_t shown = surveys_n_ < kSurveys ? surveys_n_ : kSurveys;
  for (std::uint64_t i = surveys_n_ - shown; i < surveys_n_; ++i) {
    const SurveyRecord& sv = surveys_[i % kSurveys];
    n = std::snprintf(b, sizeof b, "  %4u  %6u  %8.3f  %8.3f  %8.3f %-4s  ", static_cast<unsigned>(sv.node),
                      static_cast<unsigned>(sv.survey), sv.inc_deg, sv.azi_deg, sv.tf_deg,
                      sv.mtf ? "MTF" : "GTF");
    if (n > 0) out.append(b, static_cast<std::size_t>(n));
    if (sv.flags) {
      append_flag_names(out, sv.flags);
    } else {
      out += '-';
    }
    out += '\n';
  }
  n = std::snprintf(b, sizeof b, "dynamics records: %llu complete, %llu dropped (incomplete); latest:\n",
                    u(rs.dynamics), u(rs.dynamics_dropped));
  if (n > 0) out.append(b, static_cast<std::size_t>(n));
  for (std::size_t node = 0; node < dynamics_.size(); ++node) {
    if (!has_dynamics_[node]) continue;
    const DynamicsRecord& x = dynamics_[node];
    char state_buf[8], flow_buf[8];
    const auto f = dynamics_fields(x, state_buf, flow_buf);
    n = std::snprintf(
        b, sizeof b,
        "  node %2zu  %-8s flow %-8s rpm %.1f [%.1f, %.1f]  stick-slip %.2f  lat %.4f g  ax %.4f g  "
        "shocks %u\n",
        node, f[0].text, f[1].text, x.rpm, x.rpm_min, x.rpm_max, x.stick_slip, x.lat_vib_g, x.ax_vib_g,
        static_cast<unsigned>(x.shocks));
    if (n > 0) out.append(b, static_cast<std::size_t>(n));
  }
}

}  // namespace mwd::surface
