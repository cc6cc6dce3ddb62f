#include "mwd/surface/output.hpp"

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string_view>

#include "mwd/algo/flags.hpp"

namespace mwd::surface {

namespace can = fw::can;

namespace {

/// "%llu" of v into b (at least 20 chars); returns the end.
char* put_u64(char* b, unsigned long long v) {
  return std::to_chars(b, b + 20, v).ptr;
}

/// "%s%llu.%06llu" of the seconds and microseconds of t_us into b (room for 28 chars); negative
/// times (a dynamics t_s of a log older than the simulator's epoch): sign, then |t|.
char* put_t(char* o, std::int64_t t_us) {
  const bool neg = t_us < 0;
  const auto a =
      neg ? static_cast<unsigned long long>(-(t_us + 1)) + 1u : static_cast<unsigned long long>(t_us);
  if (neg) *o++ = '-';
  o = put_u64(o, a / 1000000u);
  *o++ = '.';
  auto frac = static_cast<unsigned>(a % 1000000u);
  for (int k = 5; k >= 0; --k) {
    o[k] = static_cast<char>('0' + frac % 10u);
    frac /= 10u;
  }
  return o + 6;
}

/// "%08X" (29-bit id) or "%03X" (11-bit id) into o.
char* put_id(char* o, const can::Frame& f) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const unsigned n = f.extended ? 8u : 3u;
  for (unsigned k = 0; k < n; ++k) o[k] = kHex[(f.id >> (4u * (n - 1u - k))) & 0xFu];
  return o + n;
}

void append_t(std::string& out, std::int64_t t_us) {
  char b[32];
  out.append(b, static_cast<std::size_t>(put_t(b, t_us) - b));
}

void append_uint(std::string& out, unsigned v) {
  char b[20];
  out.append(b, static_cast<std::size_t>(put_u64(b, v) - b));
}

/// Lays out the significant digits dig[0..nd) (nd >= 1, dig[0] != '0') of a value d.ddd·10^e as
/// %g does: fixed for -4 <= e < 10, else d.ddde±XX; trailing zeros dropped. Returns the end.
char* layout_g(const char* dig, int nd, int e, char* o) {
  while (nd > 1 && dig[nd - 1] == '0') --nd;
  if (e < -4 || e >= 10) {
    *o++ = dig[0];
    if (nd > 1) *o++ = '.';
    for (int i = 1; i < nd; ++i) *o++ = dig[i];
    *o++ = 'e';
    *o++ = e < 0 ? '-' : '+';
    int ae = e < 0 ? -e : e;
    if (ae >= 100) {
      *o++ = static_cast<char>('0' + ae / 100);
      ae %= 100;
    }
    *o++ = static_cast<char>('0' + ae / 10);
    *o++ = static_cast<char>('0' + ae % 10);
  } else if (e >= 0) {  // the integer part (e + 1 digits), then the rest
    for (int i = 0; i <= e; ++i) *o++ = i < nd ? dig[i] : '0';
    if (nd > e + 1) *o++ = '.';
    for (int i = e + 1; i < nd; ++i) *o++ = dig[i];
  } else {  // 0.000ddd
    *o++ = '0';
    *o++ = '.';
    for (int i = 0; i < -e - 1; ++i) *o++ = '0';
    for (int i = 0; i < nd; ++i) *o++ = dig[i];
  }
  return o;
}

#ifdef __SIZEOF_INT128__
__extension__ typedef unsigned __int128 U128;  // GCC/Clang on 64-bit targets

/// %.10g of a (1e-5 <= a < 1e10, not an integer) in exact integer arithmetic: a = m·2^-s, and
/// m·10^k >> s is a·10^k cut to an integer, the remainder tells its rounding. 0 on an exact tie
/// (printf's rounding of ties is the library's business) and outside the range: the caller asks
/// the library.
std::size_t g10_exact(double a, char* o) {
  static constexpr std::uint64_t kPow10[] = {
      1u,           10u,           100u,           1000u,           10000u,
      100000u,      1000000u,      10000000u,      100000000u,      1000000000u,
      10000000000u, 100000000000u, 1000000000000u, 10000000000000u, 100000000000000u};
  if (!(a >= 1e-5 && a < 1e10)) return 0;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &a, sizeof bits);
  const auto bexp = static_cast<int>((bits >> 52) & 0x7FFu);  // normal: a >= 1e-5
  const std::uint64_t m = (bits & ((std::uint64_t{1} << 52) - 1u)) | (std::uint64_t{1} << 52);
  const int s = 1075 - bexp;            // a = m·2^-s; 18 < s < 71 in the range
  int e = (bexp - 1023) * 1233 / 4096;  // about log10(2)·(binary exponent); corrected below
  U128 n = 0;
  std::uint64_t p = 0;
  for (int tries = 0;; ++tries) {  // e: the decimal exponent, the guess corrected by at most one
    const int k = 9 - e;
    if (tries == 3 || k < 0 || k > 14) return 0;
    n = static_cast<U128>(m) * kPow10[k];
    p = static_cast<std::uint64_t>(n >> s);
    if (p >= 10000000000u) {
      ++e;
    } else if (p < 1000000000u) {
      --e;
    } else {
      break;
    }
  }
  const U128 rem = n & ((static_cast<U128>(1) << s) - 1u), half = static_cast<U128>(1) << (s - 1);
  if (rem == half) return 0;
  if (rem > half) ++p;
  if (p == 10000000000u) {  // rounded up into the next decade
    p = 1000000000u;
    ++e;
  }
  static constexpr char k2[] =
      "0001020304050607080910111213141516171819202122232425262728293031323334353637383940414243444546474849"
      "5051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";
  char dig[10];
  for (int i = 8; i >= 0; i -= 2) {  // two digits at a time
    const auto d = static_cast<std::size_t>(p % 100u) * 2u;
    p /= 100u;
    dig[i] = k2[d];
    dig[i + 1] = k2[d + 1];
  }
  return static_cast<std::size_t>(layout_g(dig, 10, e, o) - o);
}
#else
std::size_t g10_exact(double, char*) {
  return 0;
}
#endif

/// %.10g of v into b (room for 40 chars), byte for byte; returns the length.
std::size_t g10(double v, char* b) {
  if (std::isnan(v) || std::isinf(v)) {
    const int n = std::snprintf(b, 40, "%.10g", v);  // printf's own spelling (nan, -inf, ...)
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  char* o = b;
  if (std::signbit(v)) *o++ = '-';
  const double a = std::fabs(v);
  if (a < 1e10 && a == std::trunc(a))  // an integer of at most 10 digits (and 0): itself
    return static_cast<std::size_t>(put_u64(o, static_cast<unsigned long long>(a)) - b);
  const std::size_t n = g10_exact(a, o);
  if (n) return static_cast<std::size_t>(o - b) + n;
  // The standard's %.10g (C++17 [charconv.to.chars]: as printf with precision 10).
  return static_cast<std::size_t>(std::to_chars(b, b + 40, v, std::chars_format::general, 10).ptr - b);
}

/// %.10g of signal s's physical value from its raw bits, straight from the integer when the
/// factor is 1, 0.1, 0.01, 0.001 or 0.0001 and the offset 0 (most of the table): the decimal of
/// raw with k fraction digits, trailing zeros dropped. That is what g10 prints for raw·factor in
/// double: |raw| < 2^32 has at most 10 significant digits, and the product is within an ulp of
/// the decimal, far inside %.10g's rounding; 1e-4 ≤ |value| < 1e10 keeps %g's fixed notation.
/// Other scalings go through the double (g10). Returns the length written to b (room for 40).
std::size_t signal_g10(const can::SignalDef& s, std::uint64_t bits, char* b) {
  int k = -1;
  if (s.offset == 0.0 && s.len <= 32) {
    if (s.factor == 1.0) k = 0;
    else if (s.factor == 0.1) k = 1;
    else if (s.factor == 0.01) k = 2;
    else if (s.factor == 0.001) k = 3;
    else if (s.factor == 0.0001) k = 4;
  }
  if (k < 0) return g10(can::from_raw(s, bits), b);
  const std::int64_t raw = s.is_signed ? can::sign_extend(bits, s.len) : static_cast<std::int64_t>(bits);
  char* o = b;
  if (raw < 0) *o++ = '-';
  const auto a = static_cast<std::uint64_t>(raw < 0 ? -raw : raw);
  if (k == 0) return static_cast<std::size_t>(put_u64(o, a) - b);
  static constexpr std::uint64_t kDiv[] = {1, 10, 100, 1000, 10000};
  o = put_u64(o, a / kDiv[k]);
  auto frac = static_cast<unsigned>(a % kDiv[k]);
  if (frac == 0) return static_cast<std::size_t>(o - b);
  while (frac % 10u == 0) {  // trailing zeros dropped, as %g does
    frac /= 10u;
    --k;
  }
  *o++ = '.';
  for (int i = k - 1; i >= 0; --i) {
    o[i] = static_cast<char>('0' + frac % 10u);
    frac /= 10u;
  }
  return static_cast<std::size_t>(o + k - b);
}

void append_value(std::string& out, double v) {
  char b[40];
  out.append(b, g10(v, b));
}

/// Text built in a local buffer and appended to `out` in large pieces (a string append per item
/// would cost more than the formatting).
class LineBuf {
 public:
  // b_ (below) is written before it is read:
  // cppcheck-suppress uninitMemberVar
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init)
  explicit LineBuf(std::string& out) : out_(out) {}
  LineBuf(const LineBuf&) = delete;
  LineBuf& operator=(const LineBuf&) = delete;
  LineBuf(LineBuf&&) = delete;
  LineBuf& operator=(LineBuf&&) = delete;
  ~LineBuf() { flush(); }
  void put(char c) {
    room(1);
    *p_++ = c;
  }
  void put(std::string_view s) {
    room(s.size());
    if (s.size() > kCap) {
      out_.append(s);
      return;
    }
    std::memcpy(p_, s.data(), s.size());
    p_ += s.size();
  }
  void value(double v) {
    room(40);
    p_ += g10(v, p_);
  }
  void signal(const can::SignalDef& s, std::uint64_t bits) {
    room(40);
    p_ += signal_g10(s, bits, p_);
  }
  void t(std::int64_t t_us) {
    room(32);
    p_ = put_t(p_, t_us);
  }
  void id(const can::Frame& f) {
    room(8);
    p_ = put_id(p_, f);
  }
  void uint(unsigned v) {
    room(20);
    p_ = put_u64(p_, v);
  }
  /// The text since mark() (for a prefix repeated on each row).
  std::size_t mark() const { return static_cast<std::size_t>(p_ - b_); }
  std::string_view since(std::size_t m) const { return {b_ + m, static_cast<std::size_t>(p_ - b_) - m}; }
  void flush() {
    out_.append(b_, static_cast<std::size_t>(p_ - b_));
    p_ = b_;
  }

 private:
  static constexpr std::size_t kCap = 2048;
  void room(std::size_t n) {
    if (static_cast<std::size_t>(b_ + kCap - p_) < n) flush();
  }
  char b_[kCap];  // not zeroed: written before it is read (zeroing 2 KB a line would cost more than the line)
  char* p_ = b_;
  std::string& out_;
};

}  // namespace

std::size_t format_signal(const can::SignalDef& s, std::uint64_t bits, char* buf, std::size_t cap) {
  if (cap == 0) return 0;
  char b[40];
  std::size_t n = signal_g10(s, bits, b);
  if (n >= cap) n = cap - 1;
  std::memcpy(buf, b, n);
  buf[n] = '\0';
  return n;
}

std::size_t format_value(double v, char* buf, std::size_t cap) {
  if (cap == 0) return 0;
  char b[40];
  std::size_t n = g10(v, b);
  if (n >= cap) n = cap - 1;
  std::memcpy(buf, b, n);
  buf[n] = '\0';
  return n;
}

void append_jsonl(std::string& out, const CandumpRecord& r, const Decoded& d) {
  LineBuf o(out);
  o.put("{\"t_s\":");
  o.t(r.t_us);
  o.put(",\"iface\":\"");
  o.put(r.iface);
  o.put("\",\"id\":\"");
  o.id(r.frame);
  o.put("\",\"node\":");
  if (d.msg) {
    o.uint(d.node);
    o.put(",\"message\":\"");
    o.put(d.msg->name);
    o.put('"');
  } else {
    o.put("null,\"message\":null");
  }
  o.put(",\"signals\":{");
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    bool first = true;
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i) {
      const can::SignalDef& s = d.msg->sig[i];
      if (!can::signal_active(s, mux)) continue;
      if (!first) o.put(',');
      first = false;
      o.put('"');
      o.put(s.name);
      o.put("\":");
      o.signal(s, can::get_bits(r.frame, s.start, s.len));
    }
  }
  o.put("},\"status\":\"");
  o.put(to_string(d.status));
  o.put("\"}\n");
}

void append_csv_header(std::string& out) {
  out += "t_s,iface,id,node,message,status,signal,value\n";
}

void append_csv(std::string& out, const CandumpRecord& r, const Decoded& d) {
  // The row prefix, the same on each row of the frame: formatted once, then copied. Bounded:
  // time 28, iface 16, id 8, node 3, message name and status (checked), 6 commas.
  char pre[160];
  char* p = put_t(pre, r.t_us);
  auto put = [&p, &pre](const char* t) {
    for (; *t && p < pre + sizeof pre - 1; ++t) *p++ = *t;
  };
  *p++ = ',';
  put(r.iface);
  *p++ = ',';
  p = put_id(p, r.frame);
  *p++ = ',';
  if (d.msg) {
    p = put_u64(p, d.node);
    *p++ = ',';
    put(d.msg->name);
  } else {
    *p++ = ',';
  }
  put(",");
  put(to_string(d.status));
  put(",");
  const auto npre = static_cast<std::size_t>(p - pre);
  const std::string_view prefix(pre, npre);
  LineBuf o(out);
  bool any = false;
  if (d.msg && d.has_signals) {
    const std::int32_t mux = can::mux_value(*d.msg, r.frame);
    for (std::uint8_t i = 0; i < d.msg->nsig; ++i) {
      const can::SignalDef& s = d.msg->sig[i];
      if (!can::signal_active(s, mux)) continue;
      o.put(prefix);
      o.put(s.name);
      o.put(',');
      o.signal(s, can::get_bits(r.frame, s.start, s.len));
      o.put('\n');
      any = true;
    }
  }
  if (!any) {
    o.put(prefix);
    o.put(",\n");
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
  append_uint(out, node);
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
    append_uint(out, node);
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
