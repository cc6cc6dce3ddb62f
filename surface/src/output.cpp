#include "mwd/surface/output.hpp"

#include <cstdio>
#include <ctime>

namespace mwd::surface {

namespace can = fw::can;

namespace {

void append_t(std::string& out, std::int64_t t_us) {
  char b[40];
  const int n = std::snprintf(b, sizeof b, "%lld.%06lld", static_cast<long long>(t_us / 1000000),
                              static_cast<long long>(t_us % 1000000));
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

bool WitsBuilder::feed(const CandumpRecord& r, const Decoded& d, std::string& record) {
  if (!d.msg || d.status != Status::kOk) return false;
  Angles& a = angles_[d.node & 0x0Fu];
  if (d.msg->msg == can::Msg::kSurveyAngles) {
    const can::MessageDef& m = *d.msg;
    a.mtf = can::unpack(m, 2, r.frame) > 0.5;
    a.inc = can::unpack(m, 3, r.frame);
    a.azi = can::unpack(m, 4, r.frame);
    a.tf = can::unpack(m, 5, r.frame);
    a.valid = true;
    return false;
  }
  if (d.msg->msg != can::Msg::kSurveyQc || !a.valid) return false;
  const double number = can::unpack(*d.msg, 2, r.frame);
  a.valid = false;
  const std::time_t secs = static_cast<std::time_t>(r.t_us / 1000000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char b[256];
  const int n = std::snprintf(
      b, sizeof b,
      "&&\r\n0704%.0f\r\n0705%02d%02d%02d\r\n0706%02d%02d%02d\r\n0713%.2f\r\n0714%.2f\r\n%s%.2f\r\n!!\r\n",
      number, tm.tm_year % 100, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, a.inc, a.azi,
      a.mtf ? "0716" : "0717", a.tf);
  if (n <= 0) return false;
  record.assign(b, static_cast<std::size_t>(n) < sizeof b ? static_cast<std::size_t>(n) : sizeof b - 1);
  return true;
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
    // QC flag bits: only the raised ones, by name.
    if (s.len == 1 && s.name[0] == 'Q' && s.name[1] == 'C') {
      if (v > 0.5) {
        l += ' ';
        l += s.name + 3;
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

void LiveTable::render(std::string& out, const DecodeStats& st) const {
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
    n = std::snprintf(b, sizeof b, "%-19s node %2zu  %8llu |", can::kMessages[k / 16].name, k % 16,
                      static_cast<unsigned long long>(count_[k]));
    if (n > 0) out.append(b, static_cast<std::size_t>(n));
    out += lines_[k];
    out += '\n';
  }
}

}  // namespace mwd::surface
