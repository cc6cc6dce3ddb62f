// mwd-decode as a careless user and a hostile input meet it: SIGTERM / SIGINT while it waits (an
// idle pipe, a FIFO, a WITS client that never comes, an endless line) end it with the output so
// far; output files are replaced only when the run is done and a refused run touches none; an
// output that is the input (by any path) is refused; an endless line does not grow memory; one
// timestamp outlier costs only its frame; a BOM, CAN error frames, --wits-tcp without wits.
#include <fcntl.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "../common/test_util.hpp"
#include "mwd/fw/can/messages.hpp"
#include "mwd/fw/can/schedule.hpp"
#include "mwd/surface/candump.hpp"

using namespace mwd::test;
namespace can = mwd::fw::can;
namespace fs = std::filesystem;

namespace {

const std::string kDecode = MWD_DECODE_EXE;

std::string candump_line(const can::Frame& f, std::int64_t t_us) {
  mwd::surface::CandumpRecord r;
  r.frame = f;
  r.t_us = t_us;
  static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "can0"));  // fits
  char buf[128];
  mwd::surface::format_candump_line(r, buf, sizeof buf);
  return buf;
}

/// The probe's stream (FastToolface, Stream*, Health, Dynamics …), n frames, 1 ms ticks.
std::vector<std::string> stream_lines(std::size_t n) {
  can::TxQueue<64> q;
  can::Scheduler<64> s(0, can::Rates{});
  mwd::fw::FrameResult fr;
  can::Health h;
  std::vector<std::string> v;
  for (std::int64_t t = 0; v.size() < n; t += 1000000) {
    fr.seq++;
    fr.tf_deg = static_cast<double>(v.size() % 360);
    s.tick(t, &fr, h, nullptr, q);
    can::Frame f;
    while (q.pop(f) && v.size() < n) v.push_back(candump_line(f, 1700000000000000LL + t / 1000));
  }
  return v;
}

/// `n` survey records of node 0 (the six MWD_SurveyRec* each), 2 s apart, from t_us on.
std::vector<std::string> survey_lines(unsigned n, std::int64_t t_us) {
  std::vector<std::string> v;
  const can::Msg msgs[] = {can::Msg::kSurveyRecAngles, can::Msg::kSurveyRecToolface,
                           can::Msg::kSurveyRecField,  can::Msg::kSurveyRecSpread,
                           can::Msg::kSurveyRecTime,   can::Msg::kSurveyRecQc};
  for (unsigned k = 0; k < n; ++k) {
    for (const can::Msg m : msgs) {
      const can::MessageDef& d = can::def(m);
      std::vector<double> phys(d.nsig, 0.0);
      phys[static_cast<std::size_t>(can::signal_index(d, "SurveyNumber"))] = k + 1;
      const int inc = can::signal_index(d, "Inclination");
      if (inc >= 0) phys[static_cast<std::size_t>(inc)] = 10.0 + k;
      v.push_back(candump_line(can::pack(m, 0, static_cast<std::uint8_t>(k & 15u), phys.data(), phys.size()),
                               t_us += 700));
    }
    t_us += 2000000;
  }
  return v;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

/// Moves the timestamp of a candump line by dt seconds.
std::string shifted(const std::string& line, long long dt_s) {
  const std::size_t dot = line.find('.');
  return "(" + std::to_string(std::stoll(line.substr(1, dot - 1)) + dt_s) + line.substr(dot);
}

std::size_t count_of(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

/// Leftover temporary files of the outputs in dir.
std::size_t temp_files(const std::string& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

/// mwd-decode started with `args`, stdin a pipe the test writes (or /dev/null), stderr to a file.
struct Child {
  pid_t pid = -1;
  int in = -1;  ///< write end of its stdin (-1: stdin is /dev/null)
  std::string err_path;

  Child(const std::vector<std::string>& args, bool stdin_pipe, const std::string& out_path = "/dev/null")
      : err_path(next_err_path()) {
    int p[2] = {-1, -1};
    if (stdin_pipe && ::pipe(p) != 0) return;
    pid = ::fork();
    if (pid == 0) {
      const int in_fd = stdin_pipe ? p[0] : ::open("/dev/null", O_RDONLY);
      const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in_fd < 0 || err_fd < 0 || out_fd < 0 || ::dup2(in_fd, 0) < 0 || ::dup2(out_fd, 1) < 0 ||
          ::dup2(err_fd, 2) < 0)
        ::_exit(127);
      if (stdin_pipe) ::close(p[1]);
      std::vector<std::vector<char>> text;  // execv wants char*: writable copies
      text.emplace_back(kDecode.begin(), kDecode.end());
      for (const auto& a : args) text.emplace_back(a.begin(), a.end());
      std::vector<char*> argv;
      for (auto& t : text) {
        t.push_back('\0');
        argv.push_back(t.data());
      }
      argv.push_back(nullptr);
      ::execv(kDecode.c_str(), argv.data());
      ::_exit(127);
    }
    if (stdin_pipe) {
      ::close(p[0]);
      in = p[1];
    }
  }
  static std::string next_err_path() {
    static int n = 0;
    return temp_dir() + "/child" + std::to_string(n++) + ".err";
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  Child(Child&&) = delete;
  Child& operator=(Child&&) = delete;
  ~Child() {
    if (in >= 0) ::close(in);
    if (pid > 0) {  // still running after a failed test: end it
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
  void write_all(const std::string& s) const {
    for (std::size_t off = 0; off < s.size();) {
      const ssize_t n = ::write(in, s.data() + off, s.size() - off);
      ASSERT_GT(n, 0) << std::strerror(errno);
      off += static_cast<std::size_t>(n);
    }
  }
  /// Waits (up to 10 s) until the decoder has read everything written to fd.
  static void wait_drained(int fd) {
    for (int i = 0; i < 1000; ++i) {
      int pending = 0;
      ASSERT_EQ(::ioctl(fd, FIONREAD, &pending), 0);
      if (pending == 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "the decoder did not read its input";
  }
  /// Waits until stderr says `what` (up to 10 s).
  void wait_for_err(const std::string& what) const {
    for (int i = 0; i < 1000; ++i) {
      if (read_file(err_path).find(what) != std::string::npos) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "no '" << what << "' on stderr: " << read_file(err_path);
  }
  /// Sends sig; the exit status if the child ends within `bound_s`, else -1 (then killed).
  int stop(int sig, int bound_s = 3) {
    ::kill(pid, sig);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(bound_s);
    int st = 0;
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
};

/// Each line a complete jsonl object; their number.
std::size_t complete_jsonl_lines(const std::string& text) {
  std::size_t n = 0;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    EXPECT_TRUE(nlohmann::json::accept(l)) << l;
    ++n;
  }
  EXPECT_TRUE(text.empty() || text.back() == '\n');
  return n;
}

}  // namespace

TEST(DecodeSignals, SigtermOnAnIdlePipeEndsTheRunWithTheOutputSoFar) {
  const std::string out = temp_dir() + "/sig_pipe.jsonl";
  Child c({"--candump", "-", "--format", "jsonl", "--output", out, "--stats"}, true);
  ASSERT_GT(c.pid, 0);
  c.write_all(join(stream_lines(40)));
  Child::wait_drained(c.in);
  EXPECT_EQ(c.stop(SIGTERM), 0) << read_file(c.err_path);  // the pipe stays open: only the signal ends it
  EXPECT_EQ(complete_jsonl_lines(read_file(out)), 40u);    // renamed into place, every frame read
  EXPECT_NE(read_file(c.err_path).find("frames 40,"), std::string::npos) << read_file(c.err_path);
  EXPECT_EQ(temp_files(temp_dir()), 0u);
}

TEST(DecodeSignals, WhatIsDecodedGoesOutWhileTheInputIsIdle) {
  const std::string out = temp_dir() + "/idle_stdout.jsonl";
  Child c({"--candump", "-", "--format", "jsonl"}, true, out);
  ASSERT_GT(c.pid, 0);
  c.write_all(join(stream_lines(30)));
  Child::wait_drained(c.in);
  std::size_t lines = 0;
  for (int i = 0; i < 1000 && lines < 30; ++i) {  // stdout written while the decoder waits for more
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    lines = count_of(read_file(out), "\n");
  }
  EXPECT_EQ(lines, 30u);
  EXPECT_EQ(c.stop(SIGTERM), 0) << read_file(c.err_path);
  EXPECT_EQ(complete_jsonl_lines(read_file(out)), 30u);
}

TEST(DecodeSignals, SigintOnAFifoEndsTheRun) {
  const std::string fifo = temp_dir() + "/sig.fifo", out = temp_dir() + "/sig_fifo.jsonl";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Child c({"--candump", fifo, "--format", "jsonl", "--output", out}, false);
  ASSERT_GT(c.pid, 0);
  const int w = ::open(fifo.c_str(), O_WRONLY);  // returns once the decoder has it open
  ASSERT_GE(w, 0);
  const std::string text = join(stream_lines(25));
  ASSERT_EQ(::write(w, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  Child::wait_drained(w);
  EXPECT_EQ(c.stop(SIGINT), 0) << read_file(c.err_path);
  ::close(w);
  EXPECT_EQ(complete_jsonl_lines(read_file(out)), 25u);
  static_cast<void>(std::remove(fifo.c_str()));  // ours
}

TEST(DecodeSignals, SigtermWhileWaitingForAWitsClientEndsTheRun) {
  const std::string sv = temp_dir() + "/sig_wits_surveys.csv";
  const int port = 21000 + static_cast<int>(getpid() % 20000);
  Child c({"--candump", "-", "--format", "wits", "--wits-tcp", std::to_string(port), "--surveys-out", sv},
          false);
  ASSERT_GT(c.pid, 0);
  c.wait_for_err("waiting for a client");
  EXPECT_EQ(c.stop(SIGTERM), 0) << read_file(c.err_path);
  EXPECT_EQ(read_file(sv).substr(0, 7), "survey,");  // the run ended normally: its files are there
}

TEST(DecodeSignals, SigtermInsideAnEndlessLineEndsTheRunAndMemoryStaysBounded) {
  const std::string out = temp_dir() + "/sig_endless.jsonl";
  Child c({"--candump", "-", "--format", "jsonl", "--output", out, "--stats"}, true);
  ASSERT_GT(c.pid, 0);
  c.write_all(join(stream_lines(3)));
  const std::string chunk(1 << 20, 'a');
  for (int i = 0; i < 20; ++i) c.write_all(chunk);  // 20 MB without a newline
  Child::wait_drained(c.in);
  EXPECT_EQ(c.stop(SIGTERM), 0) << read_file(c.err_path);
  EXPECT_EQ(complete_jsonl_lines(read_file(out)), 3u);
  const std::string err = read_file(c.err_path);
  EXPECT_NE(err.find("line 4: line longer than 4096 characters"), std::string::npos) << err;
  EXPECT_NE(err.find("malformed lines 1,"), std::string::npos) << err;
  // Peak memory of 200 MB without a newline, against a run of 3 frames.
  auto rss_kb = [](const std::string& input_cmd) {
    const std::string tf = temp_dir() + "/endless_rss.txt";
    const RunResult r =
        run(input_cmd + " | /usr/bin/time -f %M -o " + tf + " " + kDecode + " --candump - --stats");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("malformed lines " +
                         std::string(input_cmd.find("zero") != std::string::npos ? "1," : "0,")),
              std::string::npos)
        << r.err;
    return std::stol(read_file(tf));
  };
  const long small = rss_kb("cat " + write_file("endless_small.log", join(stream_lines(3))));
  const long endless = rss_kb("head -c 200000000 /dev/zero");
  std::printf("max RSS: 3 frames %ld kB, a 200 MB line %ld kB\n", small, endless);
  EXPECT_LT(endless, small + 4096);
}

TEST(DecodeOutputFiles, ARefusedRunTouchesNoFile) {
  const std::string dir = temp_dir() + "/refuse";
  fs::create_directories(dir);
  const std::string log = dir + "/in.log";
  write_file("refuse/in.log", join(stream_lines(200)) + join(survey_lines(2, 1700000100000000LL)));
  const std::string out = dir + "/out.jsonl", sv = dir + "/sv.csv", dy = dir + "/dy.csv";
  fs::create_symlink(log, dir + "/link.log");
  write_file("refuse/sv.csv", "keep\n");
  fs::create_hard_link(sv, dir + "/sv_hard.csv");  // the same file as sv, another name
  auto refused = [&](const std::string& args, const std::string& why) {
    for (const auto& p : {out, sv, dy}) write_file(p.substr(temp_dir().size() + 1), "keep\n");
    const RunResult r = run(kDecode + " " + args, 20);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << args << ": " << r.err;
    for (const auto& p : {out, sv, dy}) EXPECT_EQ(read_file(p), "keep\n") << args << ": " << p;
    EXPECT_EQ(read_file(log).substr(0, 1), "(") << args;
    EXPECT_EQ(temp_files(dir), 0u) << args;
  };
  const std::string all = " --output " + out + " --surveys-out " + sv + " --dynamics-out " + dy;
  refused("--candump " + log + " --format xml" + all, "--format");
  refused("--candump " + log + " --format csv --wits-tcp 5000" + all, "--wits-tcp needs --format wits");
  refused("--candump " + dir + "/missing.log" + all, "cannot open --candump");
  refused("--candump " + log + " --output " + dir + "/./in.log",
          "--output '" + dir + "/./in.log' is also the --candump input");
  refused("--candump " + dir + "/link.log --surveys-out " + log, "is also the --candump input");
  refused("--candump - --output " + out + " < " + out, "--output '" + out + "' is also the --candump input");
  refused("--candump " + log + " --surveys-out " + sv + " --dynamics-out " + dir + "/sv_hard.csv",
          "--surveys-out '" + sv + "' is also the --dynamics-out file");
  refused(
      "--candump " + log + " --output " + dir + "/new.jsonl --surveys-out " + dir + "/../refuse/new.jsonl",
      "is also the --surveys-out file");  // not there yet: the same directory and name
  EXPECT_FALSE(fs::exists(dir + "/new.jsonl"));
  // An output that cannot be created fails before the run: the others stay as they were.
  refused("--candump " + log + " --output " + out + " --surveys-out " + dir + "/no/such/dir.csv",
          "cannot write '" + dir + "/no/such/dir.csv'");
}

TEST(DecodeOutputFiles, FilesAreReplacedWhenTheRunIsDoneAndDevicesWrittenDirectly) {
  const std::string dir = temp_dir() + "/replace";
  fs::create_directories(dir);
  const std::string log =
      write_file("replace/in.log", join(stream_lines(300)) + join(survey_lines(3, 1700000100000000LL)));
  const std::string out = dir + "/out.jsonl", sv = dir + "/sv.csv";
  write_file("replace/out.jsonl", "old\n");
  ASSERT_EQ(::chmod(out.c_str(), 0640), 0);
  const RunResult to_stdout = run(kDecode + " --candump " + log + " --format jsonl");
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  RunResult r =
      run(kDecode + " --candump " + log + " --format jsonl --output " + out + " --surveys-out " + sv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(out), to_stdout.out);
  EXPECT_EQ(count_of(read_file(sv), "\n"), 1u + 3u);  // header + 3 records
  struct stat st {};
  ASSERT_EQ(::stat(out.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);  // the target's mode kept
  EXPECT_EQ(temp_files(dir), 0u);
  // A FIFO is written as it is (a reader on the other end), /dev/full fails with exit 2.
  const std::string fifo = dir + "/out.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = read_file(fifo); });
  r = run(kDecode + " --candump " + log + " --format jsonl --output " + fifo);
  reader.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(got, to_stdout.out);
  EXPECT_EQ(temp_files(dir), 0u);
  r = run(kDecode + " --candump " + log + " --format jsonl --output /dev/full --surveys-out " + sv);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot write the output (/dev/full)"), std::string::npos) << r.err;
  EXPECT_EQ(count_of(read_file(sv), "\n"), 4u);  // a failed run: the record file as it was
  EXPECT_EQ(temp_files(dir), 0u);
}

TEST(DecodeOutliers, OneFastToolfaceFrameFarAheadCostsOnlyItself) {
  std::vector<std::string> v = stream_lines(3000);
  std::size_t moved = 0;
  for (std::size_t i = 500; i < v.size() && !moved; ++i)
    if (v[i].find(" 18D00030#") != std::string::npos) {
      v[i] = shifted(v[i], 100000000);  // 1e8 s ahead
      moved = i;
    }
  ASSERT_GT(moved, 0u);
  RunResult r =
      run(kDecode + " --candump " + write_file("outlier_tf.log", join(v)) + " --format jsonl --stats");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("ok 2999, crc 0, length 0, counter gap 0, repeat 0, stale 0, time jump 1,"),
            std::string::npos)
      << r.err;
  ASSERT_EQ(count_of(r.out, "\"status\":\"time jump\""), 1u);
  EXPECT_NE(r.out.find("\"t_s\":18000000"), std::string::npos);  // the frame kept, with its time
  // A real gap: from frame 1500 on, every frame 1e6 s later. Accepted at once, nothing flagged.
  v = stream_lines(3000);
  for (std::size_t i = 1500; i < v.size(); ++i) v[i] = shifted(v[i], 1000000);
  r = run(kDecode + " --candump " + write_file("outlier_gap.log", join(v)) + " --format none --stats");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("ok 3000, crc 0, length 0, counter gap 0, repeat 0, stale 0, time jump 0,"),
            std::string::npos)
      << r.err;
}

TEST(DecodeOutliers, OneSurveyAnglesFrameFarAheadKeepsEveryWitsRecord) {
  std::vector<std::string> v = stream_lines(500), s = survey_lines(24, 1700000001000000LL);
  const std::size_t angles_of_5th = std::size_t{4} * 6u, qc_of_9th = std::size_t{8} * 6u + 5u;
  std::vector<std::string> moved_angles = s, moved_qc = s;
  moved_angles[angles_of_5th] = shifted(s[angles_of_5th], 100000000);
  moved_qc[qc_of_9th] = shifted(s[qc_of_9th], 100000000);
  auto wits_records = [&](const std::vector<std::string>& surveys, const std::string& name) {
    const RunResult r =
        run(kDecode + " --candump " + write_file(name, join(v) + join(surveys)) + " --format wits --stats");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("stale 0,"), std::string::npos) << r.err;
    return count_of(r.out, "&&\r\n");
  };
  EXPECT_EQ(wits_records(s, "outlier_sv_clean.log"), 24u);
  EXPECT_EQ(wits_records(moved_angles, "outlier_sv_angles.log"), 24u);  // its angles still count
  EXPECT_EQ(wits_records(moved_qc, "outlier_sv_qc.log"), 23u);          // the closing frame: its record only
}

TEST(DecodeConsistency, ByteOrderMarkErrorFramesAndWitsTcpWithoutWits) {
  const std::string text = join(stream_lines(100));
  const RunResult plain =
      run(kDecode + " --candump " + write_file("plain.log", text) + " --format jsonl --stats");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  // A UTF-8 BOM before the first line: the first frame is kept, the output the same.
  RunResult r =
      run(kDecode + " --candump " + write_file("bom.log", "\xEF\xBB\xBF" + text) + " --format jsonl --stats");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, plain.out);
  EXPECT_NE(r.err.find("frames 100, malformed lines 0"), std::string::npos) << r.err;
  // CAN error frames as candump -L prints them: counted as error frames, not malformed lines.
  r = run(kDecode + " --candump " +
          write_file("errframes.log", "(1700000000.000001) vcan0 20000080#0000000000000000\n" + text +
                                          "(1700000000.900000) can0 20000004#0004000000000000\n") +
          " --format jsonl --stats");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, plain.out);
  EXPECT_NE(r.err.find("lines 102, frames 100, malformed lines 0, error frames 2"), std::string::npos)
      << r.err;
  // --wits-tcp needs --format wits: the help says so, another format is a usage error saying what to do.
  r = run(kDecode + " --help");
  EXPECT_NE(r.out.find("needs --format wits"), std::string::npos) << r.out;
  r = run(kDecode + " --candump " + write_file("wits_fmt.log", text) + " --format jsonl --wits-tcp 5000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--wits-tcp needs --format wits"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("give --format wits or leave --format out"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}
