#include "mwd/sim/calib_json.hpp"

#include <cmath>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mwd::sim {

namespace {

using json = nlohmann::json;

constexpr const char* kFormat = "mwd-calibration";
constexpr int kVersion = 1;

std::string index_path(const std::string& base, std::size_t i) { return base + "[" + std::to_string(i) + "]"; }

std::string child_path(const std::string& base, const std::string& key) { return base.empty() ? key : base + "." + key; }

std::string shown(const std::string& path) { return path.empty() ? "(top level)" : path; }

/// Tracks where the parser is (as a key path) through the parse callback, so that a syntax error or
/// an overflowing number can be reported with the key it belongs to; also finds duplicate keys,
/// which nlohmann::json would otherwise resolve silently (last one wins).
class PathTracker {
 public:
  bool on_event(json::parse_event_t ev, const json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start:
        stack_.push_back(Level{false, {}, {}, false, 0});
        break;
      case json::parse_event_t::array_start:
        stack_.push_back(Level{true, {}, {}, false, 0});
        break;
      case json::parse_event_t::key:
        if (!stack_.empty()) {
          Level& top = stack_.back();
          top.key = parsed.is_string() ? parsed.get<std::string>() : std::string();
          top.in_value = true;
          for (const std::string& k : top.seen) {
            if (k == top.key && duplicate_.empty()) duplicate_ = path();
          }
          top.seen.push_back(top.key);
        }
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack_.empty()) stack_.pop_back();
        element_done();
        break;
      case json::parse_event_t::value:
        element_done();
        break;
    }
    return true;
  }

  /// The key path of the value being parsed ("" at the top level).
  std::string path() const {
    std::string p;
    for (const Level& l : stack_) {
      if (l.array) {
        p = index_path(p, l.index);
      } else if (l.in_value) {
        p = child_path(p, l.key);
      }
    }
    return p;
  }

  /// The key path of the first duplicate key, "" if none.
  const std::string& duplicate() const { return duplicate_; }

 private:
  struct Level {
    bool array;
    std::string key;                ///< object: the current key
    std::vector<std::string> seen;  ///< object: keys met so far
    bool in_value;                  ///< object: parsing the value of `key`
    std::size_t index;              ///< array: index of the element being parsed
  };

  void element_done() {
    if (stack_.empty()) return;
    Level& top = stack_.back();
    if (top.array) {
      ++top.index;
    } else {
      top.in_value = false;
    }
  }

  std::vector<Level> stack_;
  std::string duplicate_;
};

/// Message of a nlohmann exception without its "[json.exception.xxx.nnn] " prefix.
std::string bare_message(const std::exception& e) {
  const std::string w = e.what();
  const std::size_t p = w.find("] ");
  return (w.rfind("[json.exception.", 0) == 0 && p != std::string::npos) ? w.substr(p + 2) : w;
}

/// Reads the pieces of a calibration document; the first problem ends the read with `error` set.
class Reader {
 public:
  explicit Reader(std::string& error) : error_(error) {}

  bool fail(const std::string& path, const std::string& what) {
    error_ = shown(path) + ": " + what;
    return false;
  }

  bool number(const json& j, const std::string& path, double& out) {
    if (!j.is_number()) return fail(path, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) return fail(path, "not a finite number");
    out = v;
    return true;
  }

  bool polys(const json& j, const std::string& path, std::array<algo::TempPoly<double>, 3>& out) {
    if (!j.is_array() || j.size() != 3) return fail(path, "expected an array of 3 arrays of 4 numbers (x, y, z)");
    for (std::size_t i = 0; i < 3; ++i) {
      const json& row = j[i];
      const std::string rp = index_path(path, i);
      if (!row.is_array() || row.size() != 4) return fail(rp, "expected an array of 4 numbers (c0, c1, c2, c3)");
      for (std::size_t k = 0; k < 4; ++k) {
        if (!number(row[k], index_path(rp, k), out[i].c[k])) return false;
      }
    }
    return true;
  }

  bool matrix(const json& j, const std::string& path, algo::Mat3<double>& out) {
    if (!j.is_array() || j.size() != 3) return fail(path, "expected an array of 3 rows of 3 numbers");
    for (std::size_t i = 0; i < 3; ++i) {
      const json& row = j[i];
      const std::string rp = index_path(path, i);
      if (!row.is_array() || row.size() != 3) return fail(rp, "expected an array of 3 numbers");
      for (std::size_t k = 0; k < 3; ++k) {
        if (!number(row[k], index_path(rp, k), out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k))))
          return false;
      }
    }
    return true;
  }

  bool triad(const json& j, const std::string& path, const char* bias_key, algo::TriadCal<double>& out) {
    if (!j.is_object()) return fail(path, "expected an object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string p = child_path(path, it.key());
      if (it.key() == bias_key) {
        if (!polys(it.value(), p, out.bias)) return false;
      } else if (it.key() == "scale") {
        if (!polys(it.value(), p, out.scale)) return false;
      } else if (it.key() == "misalignment") {
        if (!matrix(it.value(), p, out.misalignment)) return false;
      } else {
        return fail(p, std::string("unknown key (expected ") + bias_key + ", scale, misalignment)");
      }
    }
    return true;
  }

  bool document(const json& doc, algo::Calibration<double>& out) {
    if (!doc.is_object()) return fail("", "expected a JSON object");
    const auto f = doc.find("format");
    if (f == doc.end()) return fail("format", "missing (expected \"mwd-calibration\")");
    if (!f->is_string() || f->get<std::string>() != kFormat) return fail("format", "expected \"mwd-calibration\"");
    const auto v = doc.find("version");
    if (v == doc.end()) return fail("version", "missing (expected 1)");
    if (!v->is_number_integer()) return fail("version", "expected an integer");
    if (v->get<std::int64_t>() != kVersion) {
      return fail("version", "unsupported version " + std::to_string(v->get<std::int64_t>()) + " (expected 1)");
    }

    algo::Calibration<double> c = algo::Calibration<double>::identity();
    for (auto it = doc.begin(); it != doc.end(); ++it) {
      const std::string& key = it.key();
      const json& val = it.value();
      if (key == "format" || key == "version") {
        continue;
      } else if (key == "serial") {
        if (!val.is_number_unsigned() || val.get<std::uint64_t>() > 0xFFFFFFFFu)
          return fail(key, "expected an unsigned 32-bit integer");
        c.serial = static_cast<std::uint32_t>(val.get<std::uint64_t>());
      } else if (key == "temp_ref_c") {
        if (!number(val, key, c.temp_ref_c)) return false;
      } else if (key == "temp_min_c") {
        if (!number(val, key, c.temp_min_c)) return false;
      } else if (key == "temp_max_c") {
        if (!number(val, key, c.temp_max_c)) return false;
      } else if (key == "vsup_nominal_v") {
        if (!number(val, key, c.vsup_nominal_v)) return false;
      } else if (key == "ratiometric") {
        if (!val.is_boolean()) return fail(key, "expected true or false");
        c.ratiometric = val.get<bool>();
      } else if (key == "accel") {
        if (!triad(val, key, "bias_g", c.accel)) return false;
      } else if (key == "mag") {
        if (!triad(val, key, "bias_nT", c.mag)) return false;
      } else if (key == "comment") {
        if (!val.is_string()) return fail(key, "expected a string");
      } else {
        return fail(key, "unknown key");
      }
    }

    const algo::CalibrationIssue issue = algo::check_calibration(c);
    if (!issue.ok()) {
      std::string p = issue.key;
      if (issue.row >= 0) p = index_path(p, static_cast<std::size_t>(issue.row));
      if (issue.col >= 0) p = index_path(p, static_cast<std::size_t>(issue.col));
      std::string what = issue.what;
      if (issue.at_temp) {
        char t[48];
        static_cast<void>(std::snprintf(t, sizeof t, " at %.1f C", issue.temp_tenths / 10.0));  // fits
        what += t;
      }
      return fail(p, what);
    }
    out = c;
    return true;
  }

 private:
  std::string& error_;
};

std::string num(double v) { return json(v).dump(); }

void write_rows(std::string& s, const char* key, const std::vector<std::vector<double>>& rows, bool last) {
  s += "    \"";
  s += key;
  s += "\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    s += "      [";
    for (std::size_t k = 0; k < rows[i].size(); ++k) {
      if (k) s += ", ";
      s += num(rows[i][k]);
    }
    s += i + 1 < rows.size() ? "],\n" : "]\n";
  }
  s += last ? "    ]\n" : "    ],\n";
}

void write_triad(std::string& s, const char* name, const char* bias_key, const algo::TriadCal<double>& t, bool last) {
  auto polys = [](const std::array<algo::TempPoly<double>, 3>& p) {
    std::vector<std::vector<double>> r;
    r.reserve(p.size());
    for (const auto& q : p) r.emplace_back(q.c.begin(), q.c.end());
    return r;
  };
  std::vector<std::vector<double>> mis(3, std::vector<double>(3));
  for (Eigen::Index i = 0; i < 3; ++i)
    for (Eigen::Index k = 0; k < 3; ++k)
      mis[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = t.misalignment(i, k);
  s += "  \"";
  s += name;
  s += "\": {\n";
  write_rows(s, bias_key, polys(t.bias), false);
  write_rows(s, "scale", polys(t.scale), false);
  write_rows(s, "misalignment", mis, true);
  s += last ? "  }\n" : "  },\n";
}

}  // namespace

bool calibration_from_json(const std::string& text, algo::Calibration<double>& out, std::string& error) {
  if (text.size() > kMaxCalibJsonBytes) {
    error = "(top level): larger than 1 MiB (a calibration file is a few kB)";
    return false;
  }
  try {
    PathTracker tracker;
    json doc;
    try {
      doc = json::parse(text, [&tracker](int, json::parse_event_t ev, json& parsed) {
        return tracker.on_event(ev, parsed);
      });
    } catch (const json::parse_error& e) {
      error = shown(tracker.path()) + ": JSON " + bare_message(e);
      return false;
    } catch (const json::exception& e) {
      error = shown(tracker.path()) + ": " + bare_message(e);
      return false;
    }
    if (!tracker.duplicate().empty()) {
      error = tracker.duplicate() + ": duplicate key";
      return false;
    }
    Reader r(error);
    return r.document(doc, out);
  } catch (const std::exception& e) {
    error = std::string("calibration: ") + e.what();
  } catch (...) {
    error = "calibration: unexpected error";
  }
  return false;
}

std::string calibration_to_json(const algo::Calibration<double>& cal) {
  std::string s = "{\n";
  s += "  \"format\": \"" + std::string(kFormat) + "\",\n";
  s += "  \"version\": " + std::to_string(kVersion) + ",\n";
  s += "  \"serial\": " + std::to_string(cal.serial) + ",\n";
  s += "  \"temp_ref_c\": " + num(cal.temp_ref_c) + ",\n";
  s += "  \"temp_min_c\": " + num(cal.temp_min_c) + ",\n";
  s += "  \"temp_max_c\": " + num(cal.temp_max_c) + ",\n";
  s += std::string("  \"ratiometric\": ") + (cal.ratiometric ? "true" : "false") + ",\n";
  s += "  \"vsup_nominal_v\": " + num(cal.vsup_nominal_v) + ",\n";
  write_triad(s, "accel", "bias_g", cal.accel, false);
  write_triad(s, "mag", "bias_nT", cal.mag, true);
  s += "}\n";
  return s;
}

}  // namespace mwd::sim
