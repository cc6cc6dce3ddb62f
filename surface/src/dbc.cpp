#include "mwd/surface/dbc.hpp"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string_view>

#include "mwd/fw/can/messages.hpp"
#include "mwd/fw/can/schedule.hpp"

namespace mwd::surface {

namespace can = fw::can;

namespace {

std::string num(double v) {
  char b[40];
  static_cast<void>(std::snprintf(b, sizeof b, "%.10g", v));  // fits: at most 17 characters
  return b;
}

std::uint32_t dbc_id(const can::MessageDef& m) {
  return can::make_id(m.msg, 0) | 0x80000000u;
}

const char* receiver(const can::MessageDef& m) {
  return can::kEcuNames[m.tx == can::Ecu::kProbe ? 1 : 0];
}

}  // namespace

std::string write_dbc() {
  std::ostringstream o;
  o << "VERSION \"mwd_probe protocol 1\"\n\n\n";
  o << "NS_ :\n";
  for (const char* ns : {"NS_DESC_",     "CM_",
                         "BA_DEF_",      "BA_",
                         "VAL_",         "CAT_DEF_",
                         "CAT_",         "FILTER",
                         "BA_DEF_DEF_",  "EV_DATA_",
                         "ENVVAR_DATA_", "SGTYPE_",
                         "SGTYPE_VAL_",  "BA_DEF_SGTYPE_",
                         "BA_SGTYPE_",   "SIG_TYPE_REF_",
                         "VAL_TABLE_",   "SIG_GROUP_",
                         "SIG_VALTYPE_", "SIGTYPE_VALTYPE_",
                         "BO_TX_BU_",    "BA_DEF_REL_",
                         "BA_REL_",      "BA_DEF_DEF_REL_",
                         "BU_SG_REL_",   "BU_EV_REL_",
                         "BU_BO_REL_",   "SG_MUL_VAL_"})
    o << "\t" << ns << "\n";
  o << "\nBS_:\n\nBU_: " << can::kEcuNames[0] << " " << can::kEcuNames[1] << "\n\n\n";
  for (const can::MessageDef& m : can::kMessages) {
    o << "BO_ " << dbc_id(m) << " " << m.name << ": " << static_cast<unsigned>(m.dlc) << " "
      << can::kEcuNames[static_cast<std::size_t>(m.tx)] << "\n";
    for (std::uint8_t i = 0; i < m.nsig; ++i) {
      const can::SignalDef& s = m.sig[i];
      o << " SG_ " << s.name << " ";
      if (s.mux == can::kMuxer) o << "M ";
      if (s.mux >= 0) o << "m" << s.mux << " ";
      o << ": " << static_cast<unsigned>(s.start) << "|" << static_cast<unsigned>(s.len) << "@1"
        << (s.is_signed ? "-" : "+") << " (" << num(s.factor) << "," << num(s.offset) << ") [" << num(s.min)
        << "|" << num(s.max) << "] \"" << s.unit << "\" " << receiver(m) << "\n";
    }
    o << "\n";
  }
  o << "\n";
  o << "CM_ \"MWD directional probe CAN protocol (docs/can-protocol.md). Ids are those of node 0; node n "
       "uses id + n (node id 0..15 in the low 4 bits of the 29-bit id). Byte 0 of every message is a "
       "CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF, as AUTOSAR E2E profile 1) over the data id "
       "(low 16 bits of the CAN id, low byte first) and data bytes 1..7; bits 8..11 are a rolling counter. "
       "Bit rate 250 kbit/s.\";\n";
  o << "CM_ BU_ MWD_PROBE \"Downhole directional probe (accelerometers, fluxgates); node id 0..15\";\n";
  o << "CM_ BU_ SURFACE \"Surface decoder (mwd-decode) and command source\";\n";
  for (const can::MessageDef& m : can::kMessages) {
    o << "CM_ BO_ " << dbc_id(m) << " \"" << m.comment << "\";\n";
    for (std::uint8_t i = 0; i < m.nsig; ++i)
      o << "CM_ SG_ " << dbc_id(m) << " " << m.sig[i].name << " \"" << m.sig[i].comment << "\";\n";
  }
  o << "BA_DEF_  \"BusType\" STRING ;\n";
  o << "BA_DEF_  \"Baudrate\" INT 0 1000000;\n";
  o << "BA_DEF_ BO_  \"GenMsgCycleTime\" INT 0 65535;\n";
  o << "BA_DEF_ BO_  \"GenMsgSendType\" ENUM  \"Cyclic\",\"OnEvent\";\n";
  o << "BA_DEF_ BO_  \"VFrameFormat\" ENUM  \"StandardCAN\",\"ExtendedCAN\";\n";
  o << "BA_DEF_DEF_  \"BusType\" \"CAN\";\n";
  o << "BA_DEF_DEF_  \"Baudrate\" " << can::kDefaultBitrate << ";\n";
  o << "BA_DEF_DEF_  \"GenMsgCycleTime\" 0;\n";
  o << "BA_DEF_DEF_  \"GenMsgSendType\" \"OnEvent\";\n";
  o << "BA_DEF_DEF_  \"VFrameFormat\" \"ExtendedCAN\";\n";
  o << "BA_ \"BusType\" \"CAN\";\n";
  o << "BA_ \"Baudrate\" " << can::kDefaultBitrate << ";\n";
  for (const can::MessageDef& m : can::kMessages) {
    o << "BA_ \"VFrameFormat\" BO_ " << dbc_id(m) << " 1;\n";
    if (m.period_ms) {
      o << "BA_ \"GenMsgCycleTime\" BO_ " << dbc_id(m) << " " << m.period_ms << ";\n";
      o << "BA_ \"GenMsgSendType\" BO_ " << dbc_id(m) << " 0;\n";
    }
  }
  for (const can::MessageDef& m : can::kMessages) {
    for (std::uint8_t i = 0; i < m.nsig; ++i) {
      const can::SignalDef& s = m.sig[i];
      if (!s.nvalues) continue;
      o << "VAL_ " << dbc_id(m) << " " << s.name;
      for (std::uint8_t k = s.nvalues; k-- > 0;)
        o << " " << s.values[k].value << " \"" << s.values[k].text << "\"";
      o << " ;\n";
    }
  }
  return o.str();
}

// ---- parser ----------------------------------------------------------------------------------

namespace {

struct Lexer {
  const std::string& t;
  std::size_t p = 0;
  int line = 1;
  explicit Lexer(const std::string& text) : t(text) {}

  /// Skips what std::isspace calls space (also \f and \v: a word token stops at those, so skipping
  /// less here would leave next() returning "" forever without moving).
  void skip_ws() {
    while (p < t.size() && std::isspace(static_cast<unsigned char>(t[p]))) {
      if (t[p] == '\n') ++line;
      ++p;
    }
  }
  bool at_end() {
    skip_ws();
    return p >= t.size();
  }
  /// A token: a quoted string (returned without quotes, `quoted` set), or a run of characters up to
  /// whitespace or one of the punctuation characters : ; | @ ( ) [ ] , which are tokens themselves.
  std::string next(bool* quoted = nullptr) {
    skip_ws();
    if (quoted) *quoted = false;
    if (p >= t.size()) return "";
    const char c = t[p];
    if (c == '"') {
      std::string s;
      ++p;
      while (p < t.size() && t[p] != '"') {
        if (t[p] == '\\' && p + 1 < t.size()) ++p;
        if (t[p] == '\n') ++line;
        s += t[p++];
      }
      ++p;
      if (quoted) *quoted = true;
      return s;
    }
    if (std::string_view(":;|@()[],").find(c) != std::string_view::npos) {
      ++p;
      return std::string(1, c);
    }
    std::string s;
    while (p < t.size() && !std::isspace(static_cast<unsigned char>(t[p])) &&
           std::string_view(":;|@()[],\"").find(t[p]) == std::string_view::npos)
      s += t[p++];
    return s;
  }
  std::string peek() {
    const std::size_t save = p;
    const int l = line;
    std::string s = next();
    p = save;
    line = l;
    return s;
  }
  /// Skips the rest of this line and every following line that is indented or blank (the NS_
  /// list, whose entries are keywords themselves).
  void skip_indented_lines() {
    while (p < t.size() && t[p] != '\n') ++p;
    while (p < t.size()) {
      const std::size_t q = p + 1;
      if (q >= t.size() || !(t[q] == ' ' || t[q] == '\t' || t[q] == '\n' || t[q] == '\r')) break;
      ++line;
      p = q;
      while (p < t.size() && t[p] != '\n') ++p;
    }
  }
  void skip_statement() {
    bool q = false;
    for (std::string s = next(&q); !(s.empty() && p >= t.size()); s = next(&q))
      if (!q && s == ";") return;
  }
};

bool to_double(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end && *end == '\0';
}

bool to_ll(const std::string& s, long long& v) {
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return !s.empty() && end && *end == '\0';
}

bool is_keyword_start(const std::string& s) {
  return s == "BO_" || s == "CM_" || s == "BA_" || s == "VAL_" || s == "BA_DEF_" || s == "BA_DEF_DEF_" ||
         s == "BU_" || s == "VERSION" || s == "NS_" || s == "BS_" || s == "VAL_TABLE_" ||
         s == "SG_MUL_VAL_" || s == "BO_TX_BU_" || s == "SIG_VALTYPE_" || s == "EV_" || s == "SG_";
}

}  // namespace

std::string parse_dbc(const std::string& text, DbcFile& out) {
  out = DbcFile{};
  Lexer lx(text);
  auto err = [&](const std::string& what) { return "line " + std::to_string(lx.line) + ": " + what; };
  auto find_msg = [&](long long id) -> DbcMessage* {
    for (DbcMessage& m : out.messages)
      if (m.id == static_cast<std::uint32_t>(id)) return &m;
    return nullptr;
  };
  auto find_sig = [&](DbcMessage* m, const std::string& name) -> DbcSignal* {
    if (!m) return nullptr;
    for (DbcSignal& s : m->signals)
      if (s.name == name) return &s;
    return nullptr;
  };
  while (!lx.at_end()) {
    const std::string kw = lx.next();
    if (kw == "VERSION") {
      lx.next();
    } else if (kw == "NS_") {
      if (lx.next() != ":") return err("expected ':' after NS_");
      lx.skip_indented_lines();
    } else if (kw == "BS_") {
      if (lx.next() != ":") return err("expected ':' after BS_");
      while (!lx.at_end() && !is_keyword_start(lx.peek())) lx.next();
    } else if (kw == "BU_") {
      if (lx.next() != ":") return err("expected ':' after BU_");
      while (!lx.at_end() && !is_keyword_start(lx.peek())) out.nodes.push_back(lx.next());
    } else if (kw == "BO_") {
      DbcMessage m;
      long long id = 0, dlc = 0;
      if (!to_ll(lx.next(), id)) return err("bad message id");
      m.id = static_cast<std::uint32_t>(id);
      m.name = lx.next();
      if (lx.next() != ":") return err("expected ':' after message name");
      if (!to_ll(lx.next(), dlc)) return err("bad dlc");
      m.dlc = static_cast<unsigned>(dlc);
      m.transmitter = lx.next();
      while (lx.peek() == "SG_") {
        lx.next();
        DbcSignal s;
        s.name = lx.next();
        std::string t = lx.next();
        if (t != ":") {
          s.mux = t;
          t = lx.next();
        }
        if (t != ":") return err("expected ':' in SG_ " + s.name);
        long long v = 0;
        if (!to_ll(lx.next(), v)) return err("bad start bit of " + s.name);
        s.start = static_cast<unsigned>(v);
        if (lx.next() != "|") return err("expected '|' in " + s.name);
        if (!to_ll(lx.next(), v)) return err("bad length of " + s.name);
        s.len = static_cast<unsigned>(v);
        if (lx.next() != "@") return err("expected '@' in " + s.name);
        const std::string bo = lx.next();  // e.g. "1+"
        if (bo.size() != 2 || (bo[0] != '0' && bo[0] != '1') || (bo[1] != '+' && bo[1] != '-'))
          return err("bad byte order/sign of " + s.name);
        s.little_endian = bo[0] == '1';
        s.is_signed = bo[1] == '-';
        if (lx.next() != "(" || !to_double(lx.next(), s.factor) || lx.next() != "," ||
            !to_double(lx.next(), s.offset) || lx.next() != ")")
          return err("bad (factor,offset) of " + s.name);
        if (lx.next() != "[" || !to_double(lx.next(), s.min) || lx.next() != "|" ||
            !to_double(lx.next(), s.max) || lx.next() != "]")
          return err("bad [min|max] of " + s.name);
        bool q = false;
        s.unit = lx.next(&q);
        if (!q) return err("unit of " + s.name + " must be quoted");
        s.receivers.push_back(lx.next());
        while (lx.peek() == ",") {
          lx.next();
          s.receivers.push_back(lx.next());
        }
        m.signals.push_back(s);
      }
      out.messages.push_back(m);
    } else if (kw == "CM_") {
      bool q = false;
      std::string t = lx.next(&q);
      if (q) {
        lx.skip_statement();
        continue;
      }
      if (t == "BU_") {
        lx.next();
        lx.next();
      } else if (t == "BO_" || t == "SG_") {
        long long id = 0;
        if (!to_ll(lx.next(), id)) return err("bad id in CM_");
        DbcMessage* m = find_msg(id);
        if (!m) return err("CM_ for an unknown message " + std::to_string(id));
        if (t == "SG_") {
          DbcSignal* s = find_sig(m, lx.next());
          if (!s) return err("CM_ for an unknown signal");
          s->comment = lx.next();
        } else {
          m->comment = lx.next();
        }
      }
      if (lx.next() != ";") return err("expected ';' after CM_");
    } else if (kw == "VAL_") {
      long long id = 0;
      if (!to_ll(lx.next(), id)) return err("bad id in VAL_");
      DbcSignal* s = find_sig(find_msg(id), lx.next());
      if (!s) return err("VAL_ for an unknown signal");
      for (;;) {
        const std::string t = lx.next();
        if (t == ";") break;
        long long v = 0;
        if (!to_ll(t, v)) return err("bad value in VAL_");
        bool q = false;
        const std::string txt = lx.next(&q);
        if (!q) return err("VAL_ text must be quoted");
        s->values.emplace_back(v, txt);
      }
    } else if (kw == "BA_") {
      bool q = false;
      const std::string name = lx.next(&q);
      if (name == "GenMsgCycleTime" && lx.peek() == "BO_") {
        lx.next();
        long long id = 0, v = 0;
        if (!to_ll(lx.next(), id) || !to_ll(lx.next(), v)) return err("bad GenMsgCycleTime");
        if (DbcMessage* m = find_msg(id)) m->cycle_time_ms = v;
        if (lx.next() != ";") return err("expected ';' after BA_");
      } else {
        lx.skip_statement();
      }
    } else if (kw == "BA_DEF_" || kw == "BA_DEF_DEF_" || kw == "VAL_TABLE_" || kw == "SG_MUL_VAL_" ||
               kw == "BO_TX_BU_" || kw == "SIG_VALTYPE_" || kw == "EV_") {
      lx.skip_statement();
    } else {
      return err("unexpected '" + kw + "'");
    }
  }
  return "";
}

}  // namespace mwd::surface
