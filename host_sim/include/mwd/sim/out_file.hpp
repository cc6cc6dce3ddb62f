// What every host tool (mwd-sim, mwd-probe-host, mwd-soak) does with the files it writes and the
// signals that stop it (docs/input-handling.md, "Output files and signals"):
//   - a regular output file (or a new one) is written to a temporary file beside it and renamed
//     over it on success, so that a refused or failed run leaves it as it was; stdout ("-"), FIFOs
//     and devices are written directly;
//   - an output that is also an input, or two outputs on one file, are refused before anything is
//     opened;
//   - SIGINT and SIGTERM set a flag that the loops check per frame; the handlers do not restart
//     system calls, so a blocked read returns, and they put /dev/null under the registered inputs,
//     so a reader inside an endless line meets its end.
// Only the C library: mwd-probe-host links it without the simulator.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace mwd::sim {

// ---- stop signals ----

/// Installs the SIGINT and SIGTERM handlers (sigaction without SA_RESTART).
void install_stop_handlers();
/// The stop handler replaces this descriptor by /dev/null (an input: its reader then sees the end).
void stop_closes_input(int fd);
/// The signal that asked the tool to stop, or 0.
int stop_signal();
inline bool stop_requested() { return stop_signal() != 0; }
/// Exit status of a run ended by a stop signal: 128 + its number, as a shell reports a killed job.
int stop_exit_status();
/// "SIGINT" or "SIGTERM" (for the message a stopped tool prints).
const char* stop_signal_name();

// ---- output files ----

/// One output by name ("-" = stdout). A destructor without commit() removes the temporary file:
/// the target stays as it was.
class OutFile {
 public:
  OutFile() = default;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  OutFile(OutFile&&) = delete;
  OutFile& operator=(OutFile&&) = delete;
  ~OutFile() { discard(); }

  /// Opens `name` for writing: false and `error` ("<reason>") if it cannot be.
  bool open(const std::string& name, std::string& error);
  std::FILE* get() const { return f_; }
  bool is_open() const { return f_ != nullptr; }
  /// Flushes, checks every write, closes and renames the temporary file over the target. False
  /// with `error` if a write failed: the temporary file is removed, the target untouched. True
  /// for a file never opened.
  bool commit(std::string& error);
  /// Removes the temporary file (the target stays as it was); closes a direct output.
  void discard();

 private:
  std::FILE* f_ = nullptr;
  bool is_stdout_ = false;
  std::string target_, tmp_;  ///< tmp_ empty: written directly
};

/// Commits each opened file of `files`, all of them even after a failure: "" or the first error
/// ("<option> '<name>': <reason>"), naming the option of `options` at the same index.
std::string commit_all(const std::vector<OutFile*>& files, const std::vector<std::string>& options,
                       const std::vector<std::string>& names);

/// Flushes stdout and checks every write to it (e.g. `> /dev/full`): "" or why one failed.
std::string stdout_error();
/// The exit status of a tool whose status was `rc` once stdout is checked: a failed write to stdout
/// turns success (0) and bad-rows (3) into 2, with a message naming `tool`.
int check_stdout(const char* tool, int rc);

// ---- inputs against outputs ----

/// The files a run reads and writes, checked before any is opened.
class PathCheck {
 public:
  /// `name` empty or "-" is ignored (stdin/stdout, or the option not given).
  void input(const std::string& option, const std::string& name) { add(option, name, false); }
  void output(const std::string& option, const std::string& name) { add(option, name, true); }
  /// "" or the conflict: an output that is also an input, or two outputs on one file. Regular files
  /// compare by device and inode, new ones by their normalised path; devices and FIFOs never
  /// conflict (two outputs to /dev/null are fine).
  std::string conflict() const;

 private:
  struct Entry {
    std::string option, name, key;
    bool output = false;
  };
  void add(const std::string& option, const std::string& name, bool output);
  std::vector<Entry> entries_;
};

}  // namespace mwd::sim
