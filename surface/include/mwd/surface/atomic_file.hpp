// An output file that appears only when the run succeeds: a regular file (or a path that does not
// exist yet) is written to a temporary file beside it (PATH.tmp.XXXXXX, same directory, so the
// rename is atomic) and renamed over it by commit(); discard() (or the destructor) removes the
// temporary file and leaves the target as it was. Standard output ("-"), FIFOs, devices and
// sockets are written directly. Self-contained (POSIX + stdio), header-only.
//
// same_file() tells whether two paths name one file (st_dev/st_ino, so also through different
// paths or links), for refusing an output that is an input or two outputs on one file.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace mwd::surface {

class AtomicFile {
 public:
  AtomicFile() = default;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) = delete;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile() { discard(); }

  /// Opens the output for `path` ("-": standard output). False, with the reason in `err`, if it
  /// cannot be; nothing is created then.
  bool open(const std::string& path, std::string& err) {
    path_ = path;
    if (path == "-") {
      f_ = stdout;
      return true;
    }
    struct stat st {};
    const bool exists = ::stat(path.c_str(), &st) == 0;
    if (exists && !S_ISREG(st.st_mode)) {  // FIFO, device, socket: written as it is
      if (S_ISDIR(st.st_mode)) return fail(err, EISDIR);
      f_ = std::fopen(path.c_str(), "wb");
      return f_ ? true : fail(err, errno);
    }
    tmp_ = path + ".tmp.XXXXXX";
    const int fd = ::mkstemp(tmp_.data());
    if (fd < 0) {
      tmp_.clear();
      return fail(err, errno);
    }
    // mkstemp makes 0600: give the file the target's mode, or what a plain fopen would give it.
    const mode_t mask = ::umask(0);
    ::umask(mask);
    static_cast<void>(::fchmod(fd, exists ? (st.st_mode & 07777) : (0666 & ~mask)));  // best effort
    f_ = ::fdopen(fd, "wb");
    if (!f_) {
      const int e = errno;
      ::close(fd);
      discard();
      return fail(err, e);
    }
    return true;
  }

  std::FILE* get() const { return f_; }
  const std::string& path() const { return path_; }

  /// Flushes and closes the output and renames the temporary file over the target. False, with
  /// the reason in `err`, if a write, the close or the rename failed (the target is left as it was).
  bool commit(std::string& err) {
    if (!f_) return true;
    if (f_ == stdout) {
      f_ = nullptr;
      return std::fflush(stdout) == 0 && !std::ferror(stdout) ? true : fail(err, errno);
    }
    const bool write_error = std::ferror(f_) != 0;
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (write_error || !closed) {
      const int e = errno;
      discard();
      return fail(err, e ? e : EIO);
    }
    if (!tmp_.empty()) {
      if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
        const int e = errno;
        discard();
        return fail(err, e);
      }
      tmp_.clear();
    }
    return true;
  }

  /// Closes the output and removes the temporary file; the target is left as it was.
  void discard() {
    if (f_ && f_ != stdout) static_cast<void>(std::fclose(f_));  // abandoned: its errors do not matter
    f_ = nullptr;
    if (!tmp_.empty()) static_cast<void>(std::remove(tmp_.c_str()));  // ours: best effort
    tmp_.clear();
  }

 private:
  bool fail(std::string& err, int e) {
    err = "cannot write '" + path_ + "': " + std::strerror(e);
    return false;
  }

  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

/// Whether paths a and b ("-": the file of std_fd_a / std_fd_b) name the same file: one inode
/// (also through different paths, hard or symbolic links), or two not yet existing paths in the
/// same directory with the same name. Character devices (/dev/null, a terminal) are never "the
/// same": writing two outputs there, or reading one, does not lose data.
inline bool same_file(const std::string& a, int std_fd_a, const std::string& b, int std_fd_b) {
  struct stat sa {
  }, sb{};
  const bool ea = a == "-" ? ::fstat(std_fd_a, &sa) == 0 : ::stat(a.c_str(), &sa) == 0;
  const bool eb = b == "-" ? ::fstat(std_fd_b, &sb) == 0 : ::stat(b.c_str(), &sb) == 0;
  if (ea && eb) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino && !S_ISCHR(sa.st_mode);
  if (ea || eb || a == "-" || b == "-") return false;
  auto resolved = [](const std::string& p) {  // realpath of the directory + the name
    const std::size_t slash = p.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : p.substr(0, slash);
    char buf[PATH_MAX];
    const char* r = ::realpath(dir.c_str(), buf);
    return (r ? std::string(r) : dir) + "/" + p.substr(slash == std::string::npos ? 0 : slash + 1);
  };
  return resolved(a) == resolved(b);
}

}  // namespace mwd::surface
