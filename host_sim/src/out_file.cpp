#include "mwd/sim/out_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>

namespace mwd::sim {

namespace {

volatile std::sig_atomic_t g_stop = 0;
constexpr int kMaxInputs = 8;
int g_inputs[kMaxInputs];
volatile std::sig_atomic_t g_n_inputs = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_stop != 0) {  // a second signal: the loop did not notice the first; end at once
    static_cast<void>(std::signal(sig, SIG_DFL));
    static_cast<void>(::raise(sig));
    return;
  }
  g_stop = sig;
  const int saved = errno;  // open, dup2 and close are async-signal-safe
  const int null_fd = ::open("/dev/null", O_RDONLY);
  if (null_fd >= 0) {
    for (int i = 0; i < g_n_inputs; ++i) static_cast<void>(::dup2(null_fd, g_inputs[i]));
    static_cast<void>(::close(null_fd));
  }
  errno = saved;
}

/// stdio keeps no errno of a failed buffered write: without one, say what it likely was.
std::string errno_text(int e) {
  return e != 0 ? std::strerror(e) : "a write failed (a full disk or device, or an I/O error)";
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a read blocked on an idle stdin or FIFO returns EINTR
  static_cast<void>(::sigaction(SIGINT, &sa, nullptr));
  static_cast<void>(::sigaction(SIGTERM, &sa, nullptr));
}

void stop_closes_input(int fd) {
  if (fd < 0 || g_n_inputs >= kMaxInputs) return;
  g_inputs[g_n_inputs] = fd;
  g_n_inputs = g_n_inputs + 1;
}

int stop_signal() { return static_cast<int>(g_stop); }
int stop_exit_status() { return 128 + stop_signal(); }
const char* stop_signal_name() { return stop_signal() == SIGTERM ? "SIGTERM" : "SIGINT"; }

bool OutFile::open(const std::string& name, std::string& error) {
  discard();
  if (name == "-") {
    f_ = stdout;
    is_stdout_ = true;
    return true;
  }
  char resolved[PATH_MAX];  // through a symbolic link: replace its target, not the link
  const bool has_target = ::realpath(name.c_str(), resolved) != nullptr;
  const std::string target = has_target ? std::string(resolved) : name;
  struct stat st {};
  if (!has_target && ::lstat(name.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    error = "a symbolic link to nothing (a dangling link)";
    return false;
  }
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) {
    error = std::strerror(EISDIR);
    return false;
  }
  if (exists && !S_ISREG(st.st_mode)) {  // a device or FIFO: written in place
    f_ = std::fopen(target.c_str(), "wb");
    if (!f_) error = std::strerror(errno);
    target_ = target;
    return f_ != nullptr;
  }
  std::string tmpl = target + ".tmp-XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    error = std::strerror(errno);
    return false;
  }
  const mode_t umask_now = ::umask(0);  // mkstemp's file is 0600: give it the mode the output would get
  static_cast<void>(::umask(umask_now));
  static_cast<void>(::fchmod(fd, exists ? (st.st_mode & 07777) : (0666 & ~umask_now)));
  f_ = ::fdopen(fd, "wb");
  if (!f_) {
    error = std::strerror(errno);
    static_cast<void>(::close(fd));
    static_cast<void>(::unlink(tmpl.c_str()));
    return false;
  }
  target_ = target;
  tmp_ = tmpl;
  return true;
}

bool OutFile::commit(std::string& error) {
  if (!f_) return true;
  errno = 0;
  bool ok = std::fflush(f_) == 0;
  int e = ok ? 0 : errno;
  ok = std::ferror(f_) == 0 && ok;
  if (is_stdout_) {
    f_ = nullptr;
    is_stdout_ = false;
    if (!ok) error = errno_text(e);
    std::clearerr(stdout);  // reported here: not once more at the tool's end
    return ok;
  }
  if (ok && !tmp_.empty() && ::fsync(::fileno(f_)) != 0) {
    ok = false;
    e = errno;
  }
  if (std::fclose(f_) != 0 && ok) {
    ok = false;
    e = errno;
  }
  f_ = nullptr;
  if (!tmp_.empty()) {
    if (ok && std::rename(tmp_.c_str(), target_.c_str()) != 0) {
      ok = false;
      e = errno;
    }
    if (!ok) static_cast<void>(::unlink(tmp_.c_str()));  // the target, if any, is as it was
    tmp_.clear();
  }
  if (!ok) error = errno_text(e);
  return ok;
}

void OutFile::discard() {
  if (f_ && !is_stdout_) static_cast<void>(std::fclose(f_));  // dropped: nothing to report
  f_ = nullptr;
  is_stdout_ = false;
  if (!tmp_.empty()) static_cast<void>(::unlink(tmp_.c_str()));
  tmp_.clear();
}

std::string commit_all(const std::vector<OutFile*>& files, const std::vector<std::string>& options,
                       const std::vector<std::string>& names) {
  std::string first;
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::string why;
    if (files[i]->commit(why) || !first.empty()) continue;
    const std::string name = i < names.size() ? names[i] : "";
    first = (i < options.size() ? options[i] : std::string("output")) + " '" + (name == "-" ? "stdout" : name) +
            "': " + why;
  }
  return first;
}

std::string stdout_error() {
  errno = 0;
  const bool flushed = std::fflush(stdout) == 0;
  const int e = flushed ? 0 : errno;
  if (flushed && std::ferror(stdout) == 0) return "";
  return errno_text(e);
}

int check_stdout(const char* tool, int rc) {
  const std::string why = stdout_error();
  if (why.empty()) return rc;
  std::fprintf(stderr, "%s: cannot write to stdout: %s\n", tool, why.c_str());
  return rc == 0 || rc == 3 ? 2 : rc;
}

void PathCheck::add(const std::string& option, const std::string& name, bool output) {
  if (name.empty() || name == "-") return;
  Entry e{option, name, "", output};
  struct stat st {};
  if (::stat(name.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) return;  // devices, FIFOs, directories
    e.key = "i" + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  } else {  // a new file: its directory resolved, and its name
    const std::size_t slash = name.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : name.substr(0, slash);
    const std::string base = slash == std::string::npos ? name : name.substr(slash + 1);
    char resolved[PATH_MAX];
    e.key = ::realpath(dir.c_str(), resolved) != nullptr ? "p" + std::string(resolved) + "/" + base : "p" + name;
  }
  entries_.push_back(e);
}

std::string PathCheck::conflict() const {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    for (std::size_t j = i + 1; j < entries_.size(); ++j) {
      const Entry& a = entries_[i];
      const Entry& b = entries_[j];
      if (a.key != b.key || (!a.output && !b.output)) continue;
      if (a.output && b.output)
        return a.option + " '" + a.name + "' and " + b.option + " '" + b.name +
               "' are the same file; give each output a file of its own";
      const Entry& out = a.output ? a : b;
      const Entry& in = a.output ? b : a;
      return out.option + " '" + out.name + "' is also the input " + in.option + " '" + in.name +
             "'; the run would overwrite what it reads: give the output another name";
    }
  }
  return "";
}

}  // namespace mwd::sim
