// Helpers for system tests: temporary files, running a tool with a timeout, reading CSV.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace mwd::test {

inline std::string temp_dir() {
  static std::string dir = [] {
    char tmpl[] = "/tmp/mwd_test_XXXXXX";
    const char* d = mkdtemp(tmpl);
    return std::string(d ? d : "/tmp");
  }();
  return dir;
}

inline std::string write_file(const std::string& name, const std::string& text) {
  std::string path = temp_dir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct RunResult {
  int exit_code = -1;  ///< 124: timed out; 128+n: killed by signal n
  std::string out, err;
};

/// Runs `cmd` through the shell with a hard timeout; stdout and stderr captured.
inline RunResult run(const std::string& cmd, int timeout_s = 60) {
  static int counter = 0;
  const std::string base = temp_dir() + "/run" + std::to_string(getpid()) + "_" + std::to_string(counter++);
  const std::string full = "timeout -s KILL " + std::to_string(timeout_s) + " " + cmd + " >" + base + ".out 2>" +
                           base + ".err";
  const int st = std::system(full.c_str());  // NOLINT(cert-env33-c): the tests run the tools under test through the shell by design
  RunResult r;
  if (WIFEXITED(st)) {
    r.exit_code = WEXITSTATUS(st);
  } else if (WIFSIGNALED(st)) {
    r.exit_code = 128 + WTERMSIG(st);
  }
  r.out = read_file(base + ".out");
  r.err = read_file(base + ".err");
  return r;
}

/// A parsed CSV: header names → column index, rows of fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
  double num(std::size_t row, const std::string& name) const {
    const int c = col(name);
    if (c < 0 || static_cast<std::size_t>(c) >= rows[row].size()) return NAN;
    return std::strtod(rows[row][static_cast<std::size_t>(c)].c_str(), nullptr);
  }
  std::string str(std::size_t row, const std::string& name) const {
    const int c = col(name);
    if (c < 0 || static_cast<std::size_t>(c) >= rows[row].size()) return "";
    return rows[row][static_cast<std::size_t>(c)];
  }
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      f.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  f.push_back(cur);
  return f;
}

inline Csv parse_csv(const std::string& text) {
  Csv csv;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (first) {
      csv.header = split_csv_line(line);
      first = false;
    } else {
      csv.rows.push_back(split_csv_line(line));
    }
  }
  return csv;
}

inline double ang_diff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return std::fabs(d);
}

}  // namespace mwd::test
