// Garbage into the real binaries (issue S8): mwd-decode (candump log, every output format),
// `mwd-sim replay --input` and `mwd-probe-host --raw`, fed deterministic pseudo-random bytes,
// truncated and byte-flipped valid files, a 1 MB line without newline, binary zeros, NaN/inf/
// overflowing numbers, an empty file, a nonexistent file and a directory. For every case: the
// process ends by itself within 10 s (else it is killed and the test fails), is not killed by a
// signal, exits with 0 or its documented code, a refusal or a bad line is reported on stderr naming
// the file or the line, and what was good before the garbage is still in the output.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../common/test_util.hpp"

using namespace mwd::test;

namespace {

const std::string kSim = MWD_SIM_EXE;
const std::string kDecode = MWD_DECODE_EXE;
const std::string kProbeHost = MWD_PROBE_HOST_EXE;
constexpr std::size_t kKiB = 1024;

struct Proc {
  bool timed_out = false;
  int signal = 0;     ///< the signal that ended it, 0 if it exited
  int code = -1;      ///< exit code if it exited
  long maxrss_kb = 0;  ///< its peak resident memory
  std::string out, err;
};

/// Runs argv (no shell) with stdin from /dev/null; killed after timeout_s.
Proc run_tool(const std::vector<std::string>& argv, int timeout_s = 10) {
  static int n = 0;
  const std::string base = temp_dir() + "/g" + std::to_string(getpid()) + "_" + std::to_string(n++);
  const std::string out_path = base + ".out", err_path = base + ".err";
  // execv's argument vector, built before the fork: writable copies of the strings.
  std::vector<std::string> args = argv;
  std::vector<char*> a;
  a.reserve(args.size() + 1);
  for (auto& s : args) a.push_back(s.data());
  a.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int in = open("/dev/null", O_RDONLY);
    const int o = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(in, 0);
    dup2(o, 1);
    dup2(e, 2);
    execv(a[0], a.data());
    _exit(127);
  }
  Proc p;
  int st = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  struct rusage ru {};
  for (;;) {
    const pid_t r = wait4(pid, &st, WNOHANG, &ru);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      p.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  p.maxrss_kb = ru.ru_maxrss;
  if (!p.timed_out) {
    if (WIFEXITED(st)) p.code = WEXITSTATUS(st);
    if (WIFSIGNALED(st)) p.signal = WTERMSIG(st);
  }
  p.out = read_file(out_path);
  p.err = read_file(err_path);
  return p;
}

/// Ended by itself, not by a signal, with one of `codes`.
void expect_exit(const Proc& p, std::initializer_list<int> codes, const std::string& what) {
  EXPECT_FALSE(p.timed_out) << what << ": still running after 10 s (hang)";
  EXPECT_EQ(p.signal, 0) << what << ": killed by signal " << p.signal << "\n" << p.err.substr(0, 2000);
  bool ok = false;
  for (int c : codes) ok = ok || p.code == c;
  EXPECT_TRUE(ok) << what << ": exit code " << p.code << "\n" << p.err.substr(0, 2000);
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s;
  s.reserve(n);
  for (std::size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(rng() & 0xFF));
  return s;
}

/// Every `step`-th byte from `from` on XOR-ed with 0x5A.
std::string flipped(std::string s, std::size_t from, std::size_t step) {
  for (std::size_t i = from; i < s.size(); i += step) s[i] = static_cast<char>(s[i] ^ 0x5A);
  return s;
}

/// The first `n` lines of text (each with its '\n').
std::string first_lines(const std::string& text, std::size_t n) {
  std::size_t p = 0;
  for (std::size_t i = 0; i < n && p != std::string::npos; ++i) {
    p = text.find('\n', p);
    if (p != std::string::npos) ++p;
  }
  return p == std::string::npos ? text : text.substr(0, p);
}

std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

std::string huge_line() { return std::string(1u << 20, 'Z'); }

std::string directory() {
  std::string d = temp_dir() + "/a_directory";
  mkdir(d.c_str(), 0755);
  return d;
}

// ---- mwd-decode ---------------------------------------------------------------------------------

const char* const kFormats[] = {"jsonl", "csv", "wits", "table", "none"};

std::string can_log() {
  static const std::string text = [] {
    const std::string path = temp_dir() + "/garbage_probe.log";
    const RunResult r = run(kSim + " run --frames 150 --format none --can-log " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_file(path);
  }();
  return text;
}

/// "frames N" of mwd-decode's --stats.
long stats_frames(const std::string& err) {
  const std::size_t p = err.find("frames ");
  return p == std::string::npos ? -1 : std::strtol(err.c_str() + p + 7, nullptr, 10);
}

Proc decode(const std::string& file, const std::string& fmt) {
  return run_tool({kDecode, "--candump", file, "--format", fmt, "--stats"});
}

/// `good` (whole lines) then `garbage`: the garbage is reported, the good frames stay in the output.
void decode_keeps_good_prefix(const std::string& name, const std::string& good, const std::string& garbage,
                              const std::string& expect_err) {
  const std::string good_path = write_file(name + "_good.log", good);
  const std::string bad_path = write_file(name + ".log", good + garbage);
  for (const char* fmt : kFormats) {
    const std::string what = name + " --format " + fmt;
    const Proc g = decode(good_path, fmt);
    const Proc b = decode(bad_path, fmt);
    expect_exit(b, {0}, what);
    ASSERT_GT(stats_frames(g.err), 10) << what << g.err;
    EXPECT_GE(stats_frames(b.err), stats_frames(g.err)) << what << ": good frames lost\n" << b.err;
    if (std::string(fmt) == "jsonl" || std::string(fmt) == "csv" || std::string(fmt) == "wits") {
      // WITS record 07 comes from survey records only; a log of a moving probe has none.
      if (std::string(fmt) != "wits") {
        ASSERT_FALSE(g.out.empty()) << what;
      }
      EXPECT_TRUE(starts_with(b.out, g.out)) << what << ": the output of the good part is not kept";
    } else if (std::string(fmt) == "table") {
      EXPECT_FALSE(b.out.empty()) << what;
    }
    if (!expect_err.empty()) {
      EXPECT_NE(b.err.find(expect_err), std::string::npos) << what << "\n" << b.err;
    }
  }
}

}  // namespace

TEST(GarbageDecode, RandomBytesAndZerosAreReportedNeverFatal) {
  const std::string rnd = write_file("rnd.log", random_bytes(256 * kKiB, 1));
  const std::string zeros = write_file("zeros.log", std::string(64 * kKiB, '\0'));
  for (const char* fmt : kFormats) {
    const Proc r = decode(rnd, fmt);
    expect_exit(r, {0}, std::string("random --format ") + fmt);
    EXPECT_NE(r.err.find("mwd-decode: line 1: "), std::string::npos) << fmt << r.err.substr(0, 500);
    EXPECT_NE(r.err.find("further malformed lines are only counted"), std::string::npos) << fmt;
    EXPECT_EQ(stats_frames(r.err), 0) << fmt << r.err;
    const Proc z = decode(zeros, fmt);
    expect_exit(z, {0}, std::string("zeros --format ") + fmt);
    EXPECT_NE(z.err.find("mwd-decode: line 1: line longer than 4096 characters"), std::string::npos) << fmt << z.err;
  }
}

TEST(GarbageDecode, GoodFramesBeforeGarbageAreKept) {
  const std::string good = first_lines(can_log(), 100);
  decode_keeps_good_prefix("then_random", good, random_bytes(64 * kKiB, 2), "mwd-decode: line 101: ");
  decode_keeps_good_prefix("then_zeros", good, std::string(10000, '\0'), "mwd-decode: line 101: ");
  decode_keeps_good_prefix("then_huge_line", good, huge_line(), "line 101: line longer than 4096 characters");
  // The rest of a log, every 7th byte flipped.
  const std::string rest = can_log().substr(good.size());
  decode_keeps_good_prefix("then_flipped", good, flipped(rest, 3, 7), "mwd-decode: line ");
  // Truncated in the middle of a line (the partial frame may decode as a short frame or not).
  decode_keeps_good_prefix("truncated", good, rest.substr(0, rest.find('\n') / 2), "");
  // Numbers out of range or not numbers at all, then good lines again.
  const std::string numbers =
      "(99999999999999999999.000000) can0 18D00030#2020060077110000\n"
      "(nan) can0 18D00030#2020060077110000\n"
      "(inf.000000) can0 18D00030#2020060077110000\n"
      "(-1.000000) can0 18D00030#2020060077110000\n"
      "(1700000000.0000000001) can0 18D00030#2020060077110000\n"
      "(1700000000.000000) can0 FFFFFFFFFFFFFFFFFFFF#00\n"
      "(1700000000.000000) can0 18D00030#202006007711000000\n";
  decode_keeps_good_prefix("numbers", good, numbers + rest, "mwd-decode: line 107: ");
  const Proc p = decode(write_file("numbers_all.log", good + numbers + rest), "jsonl");
  for (int line = 101; line <= 107; ++line)
    EXPECT_NE(p.err.find("mwd-decode: line " + std::to_string(line) + ": "), std::string::npos) << line << p.err;
  // Every good line after the bad ones decoded too (one jsonl line each; the survey and dynamics
  // records the frames close are lines of their own, not counted here).
  std::size_t records = 0;
  for (std::size_t at = p.out.find("\"record\":"); at != std::string::npos; at = p.out.find("\"record\":", at + 1))
    ++records;
  EXPECT_EQ(count_lines(p.out) - records, count_lines(good) + count_lines(rest)) << p.err;
}

TEST(GarbageDecode, EmptyMissingAndDirectoryInputs) {
  const std::string empty = write_file("empty.log", "");
  for (const char* fmt : kFormats) {
    const Proc e = decode(empty, fmt);
    expect_exit(e, {0}, std::string("empty --format ") + fmt);
    EXPECT_NE(e.err.find("lines 0, frames 0"), std::string::npos) << fmt << e.err;
  }
  const std::string missing = temp_dir() + "/no/such/file.log";
  const Proc m = decode(missing, "jsonl");
  expect_exit(m, {2}, "nonexistent");
  EXPECT_NE(m.err.find("cannot open --candump '" + missing + "': No such file"), std::string::npos) << m.err;
  EXPECT_TRUE(m.out.empty());
  const Proc d = decode(directory(), "jsonl");
  expect_exit(d, {2}, "directory");
  EXPECT_NE(d.err.find("cannot open --candump '" + directory() + "': Is a directory"), std::string::npos) << d.err;
}

// ---- mwd-sim replay -----------------------------------------------------------------------------

namespace {

/// A sample log of 30 frames (variant 1: 8 rows a frame, then the header line).
std::string sample_log() {
  static const std::string text = [] {
    const std::string path = temp_dir() + "/garbage_samples.csv";
    const RunResult r = run(kSim + " run --frames 30 --format none --samples " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_file(path);
  }();
  return text;
}
constexpr std::size_t kRowsPerFrame = 8;

Proc replay(const std::string& file, const std::vector<std::string>& extra = {}, int timeout_s = 10) {
  std::vector<std::string> a = {kSim, "replay", "--method", "none", "--input", file};
  a.insert(a.end(), extra.begin(), extra.end());
  return run_tool(a, timeout_s);
}

/// Frame rows of a frames CSV (without the header).
std::vector<std::string> rows_of(const std::string& csv) {
  std::vector<std::string> v;
  std::size_t p = csv.find('\n');
  while (p != std::string::npos && p + 1 < csv.size()) {
    const std::size_t e = csv.find('\n', p + 1);
    v.push_back(csv.substr(p + 1, e == std::string::npos ? std::string::npos : e - p - 1));
    p = e;
  }
  return v;
}

/// A frames CSV row without its seq column (the 10th): the frame's content.
std::string without_seq(const std::string& row) {
  std::vector<std::string> f = split_csv_line(row);
  if (f.size() > 9) f.erase(f.begin() + 9);
  std::string s;
  for (const auto& x : f) s += x + ",";
  return s;
}

/// Rows of `csv` that are, seq aside, rows of the replay of the whole good log: good frames kept.
std::size_t good_rows_kept(const std::string& csv) {
  static const std::vector<std::string> good = [] {
    std::vector<std::string> v;
    const Proc p = replay(write_file("all_good.csv", sample_log()));
    EXPECT_EQ(p.code, 0) << p.err;
    for (const auto& r : rows_of(p.out)) v.push_back(without_seq(r));
    return v;
  }();
  std::size_t n = 0;
  for (const auto& r : rows_of(csv)) {
    const std::string k = without_seq(r);
    for (const auto& g : good) {
      if (g == k) {
        ++n;
        break;
      }
    }
  }
  return n;
}

void expect_finite(const std::string& out, const std::string& what) {
  EXPECT_EQ(out.find("nan"), std::string::npos) << what;
  EXPECT_EQ(out.find("inf"), std::string::npos) << what;
}

/// Header + 10 good frames, then `garbage` (and `tail`): exit 3, the garbage's first line named,
/// the 10 frames' rows exactly as without the garbage, at least `min_good` frames of the good log
/// (those after the garbage too) unchanged in the output.
void replay_keeps_good_prefix(const std::string& name, const std::string& garbage, const std::string& tail,
                              std::size_t min_good, const std::string& expect_err) {
  const std::string good = first_lines(sample_log(), 1 + 10 * kRowsPerFrame);
  const Proc g = replay(write_file(name + "_good.csv", good));
  ASSERT_EQ(g.code, 0) << g.err;
  ASSERT_EQ(rows_of(g.out).size(), 10u);
  const std::string path = write_file(name + ".csv", good + garbage + tail);
  const Proc b = replay(path);
  expect_exit(b, {3}, name);
  expect_finite(b.out, name);
  const auto gr = rows_of(g.out), br = rows_of(b.out);
  ASSERT_GE(br.size(), gr.size()) << name << ": good frames lost\n" << b.err;
  for (std::size_t i = 0; i < gr.size(); ++i) EXPECT_EQ(br[i], gr[i]) << name << ": row " << i;
  EXPECT_GE(good_rows_kept(b.out), min_good) << name << ": good frames lost\n" << b.out;
  EXPECT_NE(b.err.find("mwd-sim replay: " + path + ": " + expect_err), std::string::npos) << name << "\n" << b.err;
  EXPECT_NE(b.err.find("bad lines, their frames flagged"), std::string::npos) << name << "\n" << b.err;
  // Also in the other arithmetics and as a table: the same exit, nothing non-finite.
  for (const auto& extra : {std::vector<std::string>{"--scalar", "fixed"},
                            std::vector<std::string>{"--scalar", "float", "--format", "table"}}) {
    const Proc x = replay(path, extra);
    expect_exit(x, {3}, name + " " + extra[1]);
    expect_finite(x.out, name + " " + extra[1]);
  }
}

void replay_refused(const std::string& name, const std::string& text, const std::string& expect_err) {
  const std::string path = write_file(name + ".csv", text);
  const Proc p = replay(path);
  expect_exit(p, {2}, name);
  EXPECT_NE(p.err.find("mwd-sim replay: " + path + ": " + expect_err), std::string::npos) << name << "\n" << p.err;
  EXPECT_TRUE(rows_of(p.out).empty()) << name << ": frames written for a refused input";
}

}  // namespace

TEST(GarbageReplay, InputsThatAreNotSampleLogsAreRefusedWithTheLine) {
  replay_refused("random", random_bytes(64 * kKiB, 3), "line 1: expected header 't_s,channel,value', got");
  replay_refused("zeros", std::string(64 * kKiB, '\0'), "line 1: expected header 't_s,channel,value', got binary data");
  replay_refused("huge_first_line", huge_line(), "line 1: expected header 't_s,channel,value', got an overlong line");
  replay_refused("empty", "", "line 0: no header 't_s,channel,value' (empty input?)");
  replay_refused("header_only", "t_s,channel,value\n", "line 1: no valid sample rows after the header");
  replay_refused("flipped_header", flipped(first_lines(sample_log(), 9), 0, 3), "line 1: expected header");
}

TEST(GarbageReplay, GoodFramesBeforeGarbageAreKept) {
  const std::string rest = sample_log().substr(first_lines(sample_log(), 1 + 10 * kRowsPerFrame).size());
  replay_keeps_good_prefix("then_random", random_bytes(20000, 4), "", 10, "line 82: ");
  replay_keeps_good_prefix("then_zeros", std::string(10000, '\0'), "", 10, "line 82: line longer than 4096 bytes");
  // Bad lines between frames 9 and 10 flag frame 10 (no frame of their own): the other 29 unchanged.
  replay_keeps_good_prefix("then_huge_line", huge_line() + "\n", rest, 29, "line 82: line longer than 4096 bytes");
  replay_keeps_good_prefix("then_huge_line_at_eof", huge_line(), "", 10, "line 82: line longer than 4096 bytes");
  // The frames after the 10th with every 97th byte flipped.
  replay_keeps_good_prefix("then_flipped", flipped(rest, 5, 97), "", 10, "line ");
  // Truncated in the middle of the channel field of frame 21's first row.
  const std::string cut = rest.substr(0, first_lines(rest, 10 * kRowsPerFrame).size() + 13);
  replay_keeps_good_prefix("truncated", cut, "", 20, "line 162: truncated last line");
  // Numbers: not a number, infinite, overflowing, beyond int64 nanoseconds, a flags overflow.
  const std::string numbers =
      "nan,gx,0.1\n0.5,gy,inf\n0.5,gz,1e999\n1e300,mx,1\n-9.3e9,my,1\n0.5,mz,-nan\n"
      "0.5,mz,99999999999999999999999999\n0.5,vsup,24,99999999999\n";
  replay_keeps_good_prefix("numbers", numbers, rest, 29, "line 82: t_s is not a finite number: 'nan'");
  const Proc p = replay(write_file("numbers_all.csv", first_lines(sample_log(), 81) + numbers + rest));
  const std::vector<std::string> want = {
      "line 82: t_s is not a finite number", "line 83: value is not a finite number",
      "line 84: value is not a finite number", "line 85: t_s out of range",
      "line 86: t_s out of range", "line 87: value is not a finite number",
      "line 88: absurd magnitude for mz", "line 89: flags column is not an unsigned integer"};
  for (const auto& w : want) EXPECT_NE(p.err.find(w), std::string::npos) << w << "\n" << p.err;
}

TEST(GarbageReplay, MissingFileAndDirectoryAreRefused) {
  const std::string missing = temp_dir() + "/no/such/samples.csv";
  const Proc m = replay(missing);
  expect_exit(m, {2}, "nonexistent");
  EXPECT_NE(m.err.find("mwd-sim replay: cannot open input '" + missing + "': No such file"), std::string::npos)
      << m.err;
  EXPECT_TRUE(m.out.empty());
  const Proc d = replay(directory());
  expect_exit(d, {2}, "directory");
  EXPECT_NE(d.err.find("mwd-sim replay: cannot open input '" + directory() + "': Is a directory"), std::string::npos)
      << d.err;
  EXPECT_TRUE(d.out.empty());
}

// A never-ending binary input (no newline ever) is refused from its first bytes, not read forever.
TEST(GarbageReplay, DevZeroIsRefusedAtOnce) {
  const Proc p = replay("/dev/zero");
  expect_exit(p, {2}, "/dev/zero");
  EXPECT_NE(p.err.find("mwd-sim replay: /dev/zero: line 1: expected header 't_s,channel,value', got binary data"),
            std::string::npos)
      << p.err;
  EXPECT_TRUE(rows_of(p.out).empty());
}

// A frame that never closes: 2 M bad rows after the first frame are counted, not kept (they took
// 598 MB when they were kept). The frame after them is flagged, the good ones around stay.
TEST(GarbageReplay, FrameThatNeverClosesKeepsMemoryBounded) {
  constexpr std::size_t kBad = 2000000;
  std::string text = first_lines(sample_log(), 1 + kRowsPerFrame);
  text.reserve(text.size() + kBad * 10 + 4096);
  for (std::size_t i = 0; i < kBad; ++i) text += "0.01,zz,1\n";
  text += sample_log().substr(first_lines(sample_log(), 1 + kRowsPerFrame).size());
  const Proc p = replay(write_file("endless_frame.csv", text), {}, 60);
  expect_exit(p, {3}, "2 M bad rows");
  EXPECT_NE(p.err.find("30 frames written; 2000000 bad lines, their frames flagged"), std::string::npos) << p.err;
#if defined(__SANITIZE_ADDRESS__)
  constexpr long kMaxKb = 800L * 1024;  // ASan: its quarantine (256 MB) and shadow; 522 MB measured
#else
  constexpr long kMaxKb = 64L * 1024;
#endif
  EXPECT_LT(p.maxrss_kb, kMaxKb) << "peak memory " << p.maxrss_kb << " kB";
  const auto rows = rows_of(p.out);
  ASSERT_EQ(rows.size(), 30u);
  EXPECT_NE(rows[1].find("BAD_INPUT"), std::string::npos) << rows[1];
  EXPECT_EQ(rows[0].find("BAD_INPUT"), std::string::npos) << rows[0];
  EXPECT_EQ(rows[2].find("BAD_INPUT"), std::string::npos) << rows[2];
}

namespace {

/// The flag names of each frame of a frames CSV, WARMUP left out (an outlier that restarts the
/// dynamic correction may leave its neighbours in warm-up: that spoils no frame).
std::vector<std::string> flags_but_warmup(const std::string& csv) {
  std::vector<std::string> v;
  for (const auto& r : rows_of(csv)) {
    const std::vector<std::string> f = split_csv_line(r);
    std::string names = f.size() > 10 ? f[10] : "";
    for (const std::string w : {"WARMUP|", "|WARMUP", "WARMUP"}) {
      const std::size_t at = names.find(w);
      if (at != std::string::npos) names.erase(at, w.size());
    }
    v.push_back(names);
  }
  return v;
}

/// Line `line` of text with its t_s moved by dt seconds.
std::string with_t_shifted(const std::string& text, std::size_t line, double dt) {
  const std::size_t b = first_lines(text, line).size(), e = text.find('\n', b);
  const std::string row = text.substr(b, e - b);
  char t[48];
  static_cast<void>(std::snprintf(t, sizeof t, "%.9f", std::strtod(row.c_str(), nullptr) + dt));  // fits
  return text.substr(0, b) + t + row.substr(row.find(',')) + text.substr(e);
}

}  // namespace

// One row of a 500-frame log moved 1000 s ahead (or back) costs its own frame (and, where the
// correction restarts, WARMUP on its neighbours), not the rest of the log.
TEST(GarbageReplay, OneTimestampOutlierCostsOnlyItsFrame) {
  const std::string path = temp_dir() + "/outlier_base.csv";
  const RunResult w = run(kSim + " run --frames 500 --format none --samples " + path);
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const std::string base = read_file(path);
  const Proc clean = run_tool({kSim, "replay", "--input", path});
  expect_exit(clean, {0}, "clean");
  const auto want = flags_but_warmup(clean.out);
  ASSERT_EQ(want.size(), 500u);
  for (const double dt : {1000.0, -1000.0}) {
    for (const std::size_t row : {0u, 4u}) {  // the frame's first row, one in its middle
      const std::size_t line = 1 + 250 * kRowsPerFrame + row;
      const std::string name = "outlier_" + std::to_string(static_cast<int>(dt)) + "_" + std::to_string(row) + ".csv";
      const Proc p = run_tool({kSim, "replay", "--input", write_file(name, with_t_shifted(base, line, dt))});
      expect_exit(p, {3}, name);
      EXPECT_NE(p.err.find("line " + std::to_string(line + 1) + ": timestamp "), std::string::npos) << p.err;
      const auto got = flags_but_warmup(p.out);
      ASSERT_EQ(got.size(), 500u) << name;
      std::size_t spoiled = 0;
      for (std::size_t k = 0; k < got.size(); ++k) spoiled += got[k] != want[k];
      EXPECT_GE(spoiled, 1u) << name << ": the outlier's frame is not flagged";
      EXPECT_LE(spoiled, 2u) << name;
      EXPECT_NE(got[250].find("TIME_ORDER"), std::string::npos) << name << ": " << got[250];
    }
  }
}

// A bad line right after a complete frame: no frame of its own; every seq and every other row
// as in the clean log, the next frame flagged BAD_INPUT.
TEST(GarbageReplay, BadLineAfterCompleteFrameKeepsEverySeq) {
  const std::string good = sample_log();
  const std::string head = first_lines(good, 1 + 10 * kRowsPerFrame);
  const Proc c = replay(write_file("seq_clean.csv", good));
  expect_exit(c, {0}, "clean");
  for (const char* bad : {"zz\n", "0.5,gw,1\n", "\n\x01\x02\n"}) {
    const Proc p = replay(write_file("seq_bad.csv", head + bad + good.substr(head.size())));
    expect_exit(p, {3}, bad);
    const auto a = rows_of(c.out), b = rows_of(p.out);
    ASSERT_EQ(b.size(), a.size()) << bad;
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (k == 10) {
        EXPECT_EQ(split_csv_line(b[k])[9], "10") << b[k];
        EXPECT_NE(b[k].find("BAD_INPUT"), std::string::npos) << b[k];
        EXPECT_EQ(split_csv_line(b[k])[0], split_csv_line(a[k])[0]) << "t_s of frame 10";
      } else {
        EXPECT_EQ(b[k], a[k]) << bad << " frame " << k;
      }
    }
  }
}

// ---- mwd-sim run: scenario and calibration blob files ------------------------------------------

// Inputs with no end read with a bound: refused with the reason, exit 2, nothing run.
TEST(GarbageRun, EndlessScenarioAndCalibBlobAreRefused) {
  const std::string out = temp_dir() + "/endless_frames.csv";
  const Proc s = run_tool({kSim, "run", "--frames", "5", "--scenario", "/dev/zero", "--frames-out", out}, 20);
  expect_exit(s, {2}, "--scenario /dev/zero");
  EXPECT_NE(s.err.find("larger than 1 MiB"), std::string::npos) << s.err;
  EXPECT_LT(s.maxrss_kb, 400L * 1024) << "peak memory " << s.maxrss_kb << " kB";
  const Proc b = run_tool({kSim, "run", "--frames", "5", "--calib-blob", "/dev/zero", "--frames-out", out}, 20);
  expect_exit(b, {2}, "--calib-blob /dev/zero");
  EXPECT_NE(b.err.find("--calib-blob '/dev/zero' is larger than 4096 bytes: not a calibration blob"), std::string::npos)
      << b.err;
  // A blob file up to a flash sector is read (and this one refused at boot: the run goes on).
  const Proc z = run_tool({kSim, "run", "--frames", "5", "--format", "none", "--calib-blob",
                           write_file("zeros_4096.bin", std::string(4096, '\0'))});
  expect_exit(z, {0}, "4096 zero bytes");
  EXPECT_NE(z.err.find("refused"), std::string::npos) << z.err;
  const Proc l = run_tool({kSim, "run", "--frames", "5", "--format", "none", "--calib-blob",
                           write_file("zeros_4097.bin", std::string(4097, '\0'))});
  expect_exit(l, {2}, "4097 bytes");
}

// ---- mwd-probe-host ------------------------------------------------------------------------------

namespace {

std::string raw_log() {
  static const std::string text = [] {
    const std::string path = temp_dir() + "/garbage_raw.csv";
    const RunResult r = run(kSim + " run --frames 20 --format none --raw-out " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return read_file(path);
  }();
  return text;
}

Proc probe_host(const std::string& file, const std::string& board = "cortex-m4f") {
  return run_tool({kProbeHost, "--board", board, "--method", "none", "--raw", file, "--frames-out",
                   file + ".frames.csv"});
}

}  // namespace

TEST(GarbageProbeHost, GarbageRawLogsAreRefusedWithTheLine) {
  struct Case {
    std::string name, text, err;
  };
  const std::string good = raw_log();
  const std::string int64_ends = "9,0,255" + [] {
    std::string s;
    for (int i = 0; i < 8; ++i) s += i == 1 ? ",30000,9223372036854775807,0" : ",30000,-9223372036854775807,0";
    return s;
  }() + "\n";
  const std::vector<Case> cases = {
      {"random", random_bytes(64 * kKiB, 5), "mwd-probe-host: line 1: "},
      {"zeros", std::string(64 * kKiB, '\0'), "mwd-probe-host: line 1: "},
      {"huge_line", good + huge_line(), "mwd-probe-host: line 22: longer than 1023 bytes; not a raw-frame log"},
      {"then_random", good + random_bytes(4096, 6), "mwd-probe-host: line 22: "},
      {"flipped", flipped(good, 400, 13), "mwd-probe-host: line "},
      {"t_ns_int64_ends", good + int64_ends, "mwd-probe-host: line 22: bad t_ns; not a raw-frame log row"},
      {"code_overflow", good + "9,0,255,99999999999999999999999\n", "mwd-probe-host: line 22: bad code"},
      {"nan", good + "nan,0,0\n", "mwd-probe-host: line 22: bad seq"},
  };
  for (const auto& c : cases) {
    for (const char* board : {"cortex-m4f", "cortex-m0"}) {
      const Proc p = probe_host(write_file(c.name + ".raw", c.text), board);
      expect_exit(p, {2}, c.name + " " + board);
      EXPECT_NE(p.err.find(c.err), std::string::npos) << c.name << " " << board << "\n" << p.err;
      EXPECT_EQ(p.out.find("result_hash"), std::string::npos) << c.name << ": a result for a refused log";
    }
  }
  // The good log alone: every frame out (method none holds none back).
  const Proc g = probe_host(write_file("good.raw", good));
  expect_exit(g, {0}, "good");
  EXPECT_NE(g.out.find("frames cortex-m4f none 20"), std::string::npos) << g.out;
}

TEST(GarbageProbeHost, EmptyMissingAndDirectory) {
  const Proc e = probe_host(write_file("empty.raw", ""));
  expect_exit(e, {2}, "empty");  // no frames: nothing to run (docs/fault-catalogue.md)
  EXPECT_NE(e.err.find("no frame row in the raw-frame log"), std::string::npos) << e.err;
  const std::string missing = temp_dir() + "/no/such/raw.csv";
  const Proc m = probe_host(missing);
  expect_exit(m, {2}, "nonexistent");
  EXPECT_NE(m.err.find("cannot open --raw '" + missing + "'"), std::string::npos) << m.err;
  const Proc d = probe_host(directory());
  expect_exit(d, {2}, "directory");
  EXPECT_NE(d.err.find("cannot open --raw '" + directory() + "': Is a directory"), std::string::npos) << d.err;
}
