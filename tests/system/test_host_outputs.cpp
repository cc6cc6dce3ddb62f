// The host tools' output files, their options' bounds and the signals that stop them (mwd-sim run,
// replay, sweep, calib; mwd-probe-host; mwd-soak), run as built: a refused or failed run leaves
// every output as it was, an output that is an input (or two outputs on one file) is refused, a
// write error is an error, and SIGINT/SIGTERM end a long run with what it wrote kept.
#include <gtest/gtest.h>

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "../common/test_util.hpp"

using namespace mwd::test;

namespace {

const std::string kSim = MWD_SIM_EXE;
const std::string kProbeHost = MWD_PROBE_HOST_EXE;
const std::string kSoak = MWD_SOAK_EXE;
const std::string kKeep = "keep\n";

/// A directory of its own per test, so that leftover temporary files are seen.
std::string fresh_dir(const std::string& name) {
  std::string d = temp_dir() + "/" + name;
  static_cast<void>(std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str()));  // NOLINT(cert-env33-c)
  return d;
}

std::vector<std::string> entries(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') names.emplace_back(e->d_name);
    closedir(d);
  }
  return names;
}

/// Names in `dir` holding ".tmp-": temporary output files left behind.
std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> t;
  for (const std::string& n : entries(dir))
    if (n.find(".tmp-") != std::string::npos) t.push_back(n);
  return t;
}

std::string put(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

/// A sample log of 20 frames (made once).
const std::string& sample_log() {
  static const std::string p = [] {
    std::string path = temp_dir() + "/outputs_base.csv";
    const RunResult r = run(kSim + " run --frames 20 --format none --samples " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return path;
  }();
  return p;
}

/// A raw-frame log of 40 frames (made once).
const std::string& raw_log() {
  static const std::string p = [] {
    std::string path = temp_dir() + "/outputs_raw.csv";
    const RunResult r = run(kSim + " run --frames 40 --format none --raw-out " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return path;
  }();
  return p;
}

// ---- a child process to signal ----

struct Child {
  pid_t pid = -1;
};

/// Starts args[0] with `in_fd` as stdin (-1: /dev/null) and stdout/stderr to `out`/`err`.
Child spawn(const std::vector<std::string>& args, int in_fd, const std::string& out, const std::string& err) {
  std::vector<std::string> a = args;
  std::vector<char*> argv;
  argv.reserve(a.size() + 1);
  for (std::string& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (in_fd >= 0) {
    posix_spawn_file_actions_adddup2(&fa, in_fd, 0);
  } else {
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  }
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  Child c;
  if (posix_spawn(&c.pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) c.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return c;
}

/// Waits until `ready()` or the child ended or 30 s passed; true if ready.
template <class F>
bool wait_until(const Child& c, F ready) {
  for (int i = 0; i < 3000; ++i) {
    if (ready()) return true;
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) return false;  // ended on its own: a failure
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

struct Ended {
  int code = -1;  ///< exit status; 128 + n when killed by signal n; -1 not ended within the bound
  double after_signal_s = 0;
};

/// Sends `sig`, then waits at most `bound_s` for the end (SIGKILL after it).
Ended stop(const Child& c, int sig, double bound_s = 10) {
  const auto t0 = std::chrono::steady_clock::now();
  kill(c.pid, sig);
  Ended e;
  for (;;) {
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
      e.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      break;
    }
    e.after_signal_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (e.after_signal_s > bound_s) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &st, 0);
      return e;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  e.after_signal_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

/// A temporary file of `target` in its directory bigger than `min_bytes`: the run is writing.
bool writing(const std::string& dir, const std::string& target, long min_bytes) {
  for (const std::string& n : temporaries(dir)) {
    struct stat st {};
    if (n.rfind(target + ".tmp-", 0) == 0 && ::stat((dir + "/" + n).c_str(), &st) == 0 && st.st_size > min_bytes)
      return true;
  }
  return false;
}

/// Every line of a CSV complete (ends in '\n'), the header first: the number of rows.
std::size_t complete_rows(const std::string& text, const std::string& header_start) {
  EXPECT_EQ(text.rfind(header_start, 0), 0u) << text.substr(0, 200);
  EXPECT_TRUE(!text.empty() && text.back() == '\n') << "last line cut";
  std::size_t lines = 0;
  for (char ch : text) lines += ch == '\n';
  return lines > 0 ? lines - 1 : 0;
}

}  // namespace

// ---- a refused run touches no file ----

TEST(HostOutputs, RefusedRunLeavesEveryOutputAsItWas) {
  const std::string d = fresh_dir("refused_run");
  for (const char* opt : {"--frames-out", "--samples", "--can-log", "--raw-out", "--write-calib-blob", "--truth",
                          "--surveys-out", "--dynamics-out"}) {
    const std::string f = put(d + "/out", kKeep);
    for (const char* bad : {"--slot-s 5", "--inc-rate-deg-s 1e300", "--frames 0", "--order gx,gx",
                                  "--btotal-nT 5", "--fault bogus:gx"}) {
      const RunResult r = run(kSim + " run --frames 5 --format none " + opt + " " + f + " " + bad);
      EXPECT_EQ(r.exit_code, 2) << opt << " " << bad << ": " << r.err;
      EXPECT_EQ(read_file(f), kKeep) << opt << " " << bad;
    }
  }
  EXPECT_TRUE(temporaries(d).empty());
  // A refused run creates nothing either.
  const RunResult r = run(kSim + " run --frames 5 --slot-s 5 --frames-out " + d + "/new.csv --plot " + d + "/p.png");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(entries(d), std::vector<std::string>{"out"});
  // A sweep checks every point before it makes its directory.
  const RunResult sw = run(kSim + " sweep --frames 50 --slots-s 0.001 5 --out-dir " + d + "/sweep");
  EXPECT_EQ(sw.exit_code, 2) << sw.err;
  EXPECT_NE(sw.err.find("--slot-s must be within 0..1 s"), std::string::npos) << sw.err;
  EXPECT_EQ(entries(d), std::vector<std::string>{"out"});
}

TEST(HostOutputs, RefusedReplayLeavesTheOutputsAsTheyWere) {
  const std::string d = fresh_dir("refused_replay");
  const std::string base = read_file(sample_log());
  const std::string header_only = put(d + "/header.csv", base.substr(0, base.find('\n') + 1));
  const std::string no_header = put(d + "/noheader.csv", base.substr(base.find('\n') + 1));
  const std::string out = d + "/out.csv", surveys = d + "/s.csv", dynamics = d + "/d.csv";
  struct Case {
    std::string input, opts;
  } const cases[] = {
      {sample_log(), "--btotal-nT 5"},         {sample_log(), "--dip-deg 100"},
      {sample_log(), "--mtf-threshold-deg nan"}, {sample_log(), "--vsup-min-V -5"},
      {header_only, ""},                       {no_header, ""},
      {d + "/missing.csv", ""},
  };
  for (const Case& c : cases) {
    for (const std::string& f : {out, surveys, dynamics}) put(f, kKeep);
    const RunResult r = run(kSim + " replay --input " + c.input + " --output " + out + " --surveys-out " + surveys +
                            " --dynamics-out " + dynamics + " " + c.opts);
    EXPECT_EQ(r.exit_code, 2) << c.input << " " << c.opts << ": " << r.err;
    for (const std::string& f : {out, surveys, dynamics}) EXPECT_EQ(read_file(f), kKeep) << c.input << " " << c.opts;
  }
  EXPECT_TRUE(temporaries(d).empty());
}

TEST(HostOutputs, FinishedRunsReplaceTheirOutputsEvenWithBadRows) {
  const std::string d = fresh_dir("replace");
  const std::string out = put(d + "/out.csv", kKeep);
  RunResult r = run(kSim + " replay --input " + sample_log() + " --output " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(complete_rows(read_file(out), "t_s,"), 20u);
  // A bad row: exit 3, and the frames are written.
  std::string text = read_file(sample_log());
  text.insert(text.find('\n', text.find('\n') + 1) + 1, "0.0001,zz,1\n");
  put(out, kKeep);
  r = run(kSim + " replay --input " + put(d + "/bad.csv", text) + " --output " + out);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_GE(complete_rows(read_file(out), "t_s,"), 19u);
  // Through a symbolic link: the link stays, its target is replaced.
  const std::string target = put(d + "/target.csv", kKeep);
  ASSERT_EQ(symlink(target.c_str(), (d + "/link.csv").c_str()), 0);
  r = run(kSim + " run --frames 5 --format none --frames-out " + d + "/link.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(lstat((d + "/link.csv").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(complete_rows(read_file(target), "t_s,"), 5u);
  // Devices are written in place: two outputs on one device are fine (/dev/zero: a character
  // device that discards what is written, as /dev/null does).
  ASSERT_EQ(stat("/dev/zero", &st), 0);
  ASSERT_TRUE(S_ISCHR(st.st_mode));
  r = run(kSim + " run --frames 5 --format none --frames-out /dev/zero --samples /dev/zero");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(temporaries(d).empty());
}

// ---- an output that is an input, two outputs on one file ----

TEST(HostOutputs, AnOutputThatIsAnInputIsRefused) {
  const std::string d = fresh_dir("in_is_out");
  const std::string base = read_file(sample_log());
  const std::string s = put(d + "/s.csv", base);
  for (const std::string& as : {s, d + "/./s.csv", d + "/../in_is_out/s.csv"}) {
    const RunResult r = run(kSim + " replay --input " + s + " --output " + as);
    EXPECT_EQ(r.exit_code, 2) << as << ": " << r.err;
    EXPECT_NE(r.err.find("is also the input --input"), std::string::npos) << r.err;
    EXPECT_EQ(read_file(s), base) << as;
  }
  ASSERT_EQ(symlink(s.c_str(), (d + "/link.csv").c_str()), 0);
  RunResult r = run(kSim + " replay --input " + d + "/link.csv --surveys-out " + s + " --output /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(s), base);
  const std::string sc = put(d + "/sc.json", "{\"frames\": 5}");
  r = run(kSim + " run --scenario " + sc + " --frames-out " + sc);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(sc), "{\"frames\": 5}");
  const std::string blob = d + "/blob.bin";
  ASSERT_EQ(run(kSim + " run --frames 5 --format none --write-calib-blob " + blob).exit_code, 0);
  const std::string blob_bytes = read_file(blob);
  r = run(kSim + " run --frames 5 --calib-blob " + blob + " --write-calib-blob " + blob);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run(kSim + " calib --blob-in " + blob + " --json-out " + blob);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(blob), blob_bytes);
  const std::string raw = put(d + "/raw.csv", read_file(raw_log()));
  r = run(kProbeHost + " --raw " + raw + " --frames-out " + raw);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--frames-out '" + raw + "' is also the input --raw"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(raw), read_file(raw_log()));
  EXPECT_TRUE(temporaries(d).empty());
}

TEST(HostOutputs, TwoOutputsOnOneFileAreRefused) {
  const std::string d = fresh_dir("two_outs");
  RunResult r = run(kSim + " run --frames 5 --samples " + d + "/x.csv --frames-out " + d + "/x.csv");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("are the same file"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(d + "/x.csv"));
  const std::string x = put(d + "/x.csv", kKeep);
  r = run(kSim + " run --frames 5 --can-log " + x + " --raw-out " + d + "/../two_outs/x.csv");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run(kSim + " replay --input " + sample_log() + " --output " + x + " --dynamics-out " + x);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run(kProbeHost + " --raw " + raw_log() + " --frames-out " + x + " --can-log " + x);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(x), kKeep);
  EXPECT_TRUE(temporaries(d).empty());
}

// ---- write errors ----

TEST(HostOutputs, AWriteErrorIsAnErrorAndLeavesNoFile) {
  for (const std::string& cmd :
       {kSim + " run --frames 10", kSim + " run --frames 10 --format none --frames-out -",
        kSim + " replay --input " + sample_log(), kProbeHost + " --raw " + raw_log(),
        kSoak + " --frames 100 --no-faults", kSim + " calib --blob-in /dev/null"}) {
    const RunResult r = run("sh -c \"" + cmd + " > /dev/full\"");
    if (cmd.find("calib --blob-in /dev/null") != std::string::npos) {
      EXPECT_EQ(r.exit_code, 3) << cmd << ": " << r.err;  // refused input: its own status stays
      continue;
    }
    EXPECT_EQ(r.exit_code, 2) << cmd << ": " << r.err;
    const bool named = r.err.find("cannot write to stdout") != std::string::npos ||
                       r.err.find("cannot write --frames-out 'stdout'") != std::string::npos ||
                       r.err.find("cannot write --output 'stdout'") != std::string::npos;
    EXPECT_TRUE(named) << cmd << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
  }
  for (const std::string& cmd : {kSim + " run --frames 10 --format none --frames-out /dev/full",
                                kSim + " replay --input " + sample_log() + " --output /dev/full",
                                kProbeHost + " --raw " + raw_log() + " --can-log /dev/full"}) {
    const RunResult r = run(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("'/dev/full': "), std::string::npos) << cmd << ": " << r.err;
  }
}

// ---- bounds of the numeric options ----

TEST(HostOutputs, RatesAndAnglesOutOfTheirBoundsAreRefused) {
  struct Case {
    std::string opt, value, named;
  } const refused[] = {
      {"--inc-rate-deg-s", "1e300", "--inc-rate-deg-s"}, {"--azi-rate-deg-s", "1e300", "--azi-rate-deg-s"},
      {"--temp-rate-c-s", "1e300", "--temp-rate-c-s"},   {"--phi0-deg", "1e300", "--phi0-deg"},
      {"--inc-rate-deg-s", "10.5", "--inc-rate-deg-s"},  {"--azi-rate-deg-s", "-10.5", "--azi-rate-deg-s"},
      {"--temp-rate-c-s", "11", "--temp-rate-c-s"},      {"--phi0-deg", "361", "--phi0-deg"},
      {"--azi-deg", "1e300", "--azi-deg"},               {"--freq2-hz", "200", "--freq2-hz"},
      {"--ref-btotal-error-nT", "1e300", "--ref-btotal-error-nT"}, {"--amp2-deg", "nan", "--amp2-deg"},
  };
  for (const Case& c : refused) {
    const RunResult r = run(kSim + " run --frames 10 " + c.opt + " " + c.value);
    EXPECT_EQ(r.exit_code, 2) << c.opt << " " << c.value << ": " << r.out;
    EXPECT_NE(r.err.find("mwd-sim run: " + c.named + " "), std::string::npos) << c.opt << ": " << r.err;
    EXPECT_EQ(r.out.find("inf"), std::string::npos) << r.out;
  }
  // The same bound holds for the scenario file's key.
  const std::string sc = write_file("rate_scenario.json", "{\"inc_rate_deg_s\": 1e300}");
  RunResult r = run(kSim + " run --frames 10 --scenario " + sc);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("scenario key inc_rate_deg_s"), std::string::npos) << r.err;
  // The bounds themselves are accepted, and the angles stay finite.
  r = run(kSim + " run --frames 10 --inc-rate-deg-s 10 --azi-rate-deg-s -10 --temp-rate-c-s 10 --phi0-deg -360");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("inf"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
}

TEST(HostOutputs, AnEmptyOrderIsRefused) {
  RunResult r = run(kSim + " run --frames 5 --order ''");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("--order ''"), std::string::npos) << r.err;
  const std::string sc = write_file("empty_order.json", "{\"order\": \"\"}");
  r = run(kSim + " run --frames 5 --scenario " + sc);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.err.find("order"), std::string::npos) << r.err;
}

// ---- mwd-probe-host: usage errors and the empty log ----

TEST(HostOutputs, ProbeHostUsageErrorsExit2AndAnEmptyLogIsNoRun) {
  for (const char* args : {"--bogus", "--board foo", "--method", "--raw"}) {
    const RunResult r = run(kProbeHost + " " + args + " < /dev/null");
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
  }
  const std::string d = fresh_dir("probe_empty");
  const std::string raw = read_file(raw_log());
  for (const std::string& text : {std::string(), raw.substr(0, raw.find('\n') + 1), std::string("# a comment\n")}) {
    const std::string out = put(d + "/f.csv", kKeep);
    const RunResult r = run(kProbeHost + " --raw " + put(d + "/r.csv", text) + " --frames-out " + out);
    EXPECT_EQ(r.exit_code, 2) << text;
    EXPECT_NE(r.err.find("no frame row in the raw-frame log"), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("result_hash"), std::string::npos) << r.out;
    EXPECT_EQ(read_file(out), kKeep);
  }
}

// ---- SIGINT and SIGTERM ----

TEST(HostSignals, ALongRunStopsOnTheSignalAndKeepsWhatItWrote) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string d = fresh_dir("sig_run" + std::to_string(sig));
    const std::string frames = put(d + "/f.csv", kKeep);
    const Child c = spawn({kSim, "run", "--frames", "100000000", "--format", "none", "--frames-out", frames,
                           "--samples", d + "/s.csv", "--truth", d + "/t.json"},
                          -1, d + "/stdout", d + "/stderr");
    ASSERT_GT(c.pid, 0);
    ASSERT_TRUE(wait_until(c, [&] { return writing(d, "f.csv", 100000); })) << read_file(d + "/stderr");
    const Ended e = stop(c, sig);
    EXPECT_EQ(e.code, 128 + sig) << read_file(d + "/stderr");
    std::printf("mwd-sim run: signal %d, ended %.3f s after it\n", sig, e.after_signal_s);
    EXPECT_NE(read_file(d + "/stderr").find("stopped by"), std::string::npos) << read_file(d + "/stderr");
    EXPECT_GT(complete_rows(read_file(frames), "t_s,"), 100u);
    EXPECT_GT(complete_rows(read_file(d + "/s.csv"), "t_s,"), 100u);
    EXPECT_FALSE(exists(d + "/t.json"));  // the truth of frames never run is not written
    EXPECT_TRUE(temporaries(d).empty());
  }
}

TEST(HostSignals, ReplayAndProbeHostStopWhileBlockedOnAnIdleStdin) {
  const std::string log = read_file(sample_log());
  const std::string raw = read_file(raw_log());
  struct Case {
    std::vector<std::string> args;
    std::string input, out_header;
  } const cases[] = {
      {{kSim, "replay", "--input", "-", "--output"}, log, "t_s,"},
      {{kProbeHost, "--raw", "-", "--frames-out"}, raw, "t_s,"},
  };
  for (const Case& k : cases) {
    for (const int sig : {SIGINT, SIGTERM}) {
      const std::string d = fresh_dir("sig_stdin" + std::to_string(sig));
      int p[2];
      ASSERT_EQ(pipe(p), 0);
      std::vector<std::string> args = k.args;
      args.push_back(d + "/f.csv");
      const Child c = spawn(args, p[0], d + "/stdout", d + "/stderr");
      close(p[0]);
      ASSERT_GT(c.pid, 0);
      ASSERT_EQ(write(p[1], k.input.data(), k.input.size()), static_cast<ssize_t>(k.input.size()));
      // The input so far is read (the pipe's rows in frames) and the tool waits for more.
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const Ended e = stop(c, sig);
      close(p[1]);
      EXPECT_EQ(e.code, 128 + sig) << args[0] << ": " << read_file(d + "/stderr");
      std::printf("%s: signal %d on an idle stdin, ended %.3f s after it\n", args[0].c_str(), sig, e.after_signal_s);
      EXPECT_GE(complete_rows(read_file(d + "/f.csv"), k.out_header), 10u) << args[0];
      EXPECT_TRUE(temporaries(d).empty());
    }
  }
}

TEST(HostSignals, SoakSweepAndAnEndlessLineStopOnTheSignal) {
  const std::string d = fresh_dir("sig_others");
  {
    const Child c = spawn({kSoak, "--frames", "100000000"}, -1, d + "/soak.out", d + "/soak.err");
    ASSERT_TRUE(wait_until(c, [&] { return read_file(d + "/soak.out").find("mwd-soak:") != std::string::npos; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const Ended e = stop(c, SIGINT);
    EXPECT_EQ(e.code, 130) << read_file(d + "/soak.err");
    EXPECT_NE(read_file(d + "/soak.err").find("stopped by SIGINT"), std::string::npos) << read_file(d + "/soak.err");
    std::printf("mwd-soak: SIGINT, ended %.3f s after it\n", e.after_signal_s);
  }
  {
    const Child c = spawn({kSim, "sweep", "--out-dir", d + "/sweep", "--frames", "100000000", "--freqs-hz", "1",
                           "--variants", "1", "--methods", "none"},
                          -1, d + "/sweep.out", d + "/sweep.err");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const Ended e = stop(c, SIGTERM);
    EXPECT_EQ(e.code, 143) << read_file(d + "/sweep.err");
    EXPECT_EQ(complete_rows(read_file(d + "/sweep/sweep.csv"), "method,"), 0u);
    EXPECT_TRUE(temporaries(d + "/sweep").empty());
    std::printf("mwd-sim sweep: SIGTERM, ended %.3f s after it\n", e.after_signal_s);
  }
  {
    // A line that never ends, from a writer that never stops: the reader sees its end once the
    // signal came (its input is replaced by /dev/null).
    static_cast<void>(signal(SIGPIPE, SIG_IGN));  // the writer's end once the tool is gone
    int p[2];
    ASSERT_EQ(pipe(p), 0);
    const Child c = spawn({kSim, "replay", "--input", "-", "--output", d + "/z.csv"}, p[0], d + "/z.out", d + "/z.err");
    close(p[0]);
    std::thread writer([fd = p[1]] {
      const std::string head = "t_s,channel,value\n0.001,gx,";
      if (write(fd, head.data(), head.size()) < 0) return;
      const std::string ones(4096, '1');
      while (write(fd, ones.data(), ones.size()) > 0) {
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const Ended e = stop(c, SIGINT);
    writer.join();  // ends with EPIPE once the tool is gone
    close(p[1]);
    EXPECT_EQ(e.code, 130) << read_file(d + "/z.err");
    std::printf("mwd-sim replay inside an endless line: SIGINT, ended %.3f s after it\n", e.after_signal_s);
  }
}
