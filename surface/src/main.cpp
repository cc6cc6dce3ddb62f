// mwd-decode: the surface decoder of the probe's CAN bus.
//   mwd-decode --candump FILE|-  [--format jsonl|csv|wits|table|none] [--stats] [--wits-tcp PORT]
//                                [--surveys-out FILE] [--dynamics-out FILE]
//   mwd-decode --can IFACE       [...]
//   mwd-decode --write-dbc FILE  (the DBC from the protocol table)
// Exit status: 0 done (bad frames and lines are reported, not fatal), 2 usage or I/O error.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "mwd/surface/candump.hpp"
#include "mwd/surface/dbc.hpp"
#include "mwd/surface/decode.hpp"
#include "mwd/surface/output.hpp"
#include "mwd/surface/reader.hpp"
#include "mwd/surface/survey.hpp"

namespace {

using namespace mwd::surface;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int /*signum*/) {
  g_stop = 1;
}

const char* kMe = "mwd-decode";

/// One-client WITS server on 127.0.0.1:port.
class WitsServer {
 public:
  WitsServer() = default;
  // Owns two socket descriptors: a copy would close them twice.
  WitsServer(const WitsServer&) = delete;
  WitsServer& operator=(const WitsServer&) = delete;
  WitsServer(WitsServer&&) = delete;
  WitsServer& operator=(WitsServer&&) = delete;
  ~WitsServer() {
    if (client_ >= 0) ::close(client_);
    if (listen_ >= 0) ::close(listen_);
  }
  bool open(int port) {
    listen_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (listen_ < 0) return false;
    const int one = 1;
    ::setsockopt(listen_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(listen_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(listen_, 1) != 0)
      return false;
    std::fprintf(stderr, "%s: WITS server listening on 127.0.0.1:%d, waiting for a client\n", kMe, port);
    client_ = ::accept(listen_, nullptr, nullptr);  // the stream starts when the client is there
    if (client_ >= 0) std::fprintf(stderr, "%s: WITS client connected\n", kMe);
    ::fcntl(listen_, F_SETFL, O_NONBLOCK);
    return client_ >= 0;
  }
  void send(const std::string& s) {
    if (client_ < 0) {
      client_ = ::accept(listen_, nullptr, nullptr);  // non-blocking: a new client, if any
      if (client_ < 0) return;
    }
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::send(client_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
      if (n <= 0) {
        ::close(client_);
        client_ = -1;
        return;
      }
      off += static_cast<std::size_t>(n);
    }
  }

 private:
  int listen_ = -1, client_ = -1;
};

enum class Fmt { kNone, kJsonl, kCsv, kWits, kTable };

/// A --surveys-out / --dynamics-out CSV file. Created only when the run has started (options
/// checked, input and WITS server open), so a refused run writes no file.
class RecordFile {
 public:
  RecordFile() = default;
  RecordFile(const RecordFile&) = delete;
  RecordFile& operator=(const RecordFile&) = delete;
  RecordFile(RecordFile&&) = delete;
  RecordFile& operator=(RecordFile&&) = delete;
  ~RecordFile() {
    if (f_) static_cast<void>(std::fclose(f_));  // only on an early error return: close() reports
  }
  bool wanted() const { return !path_.empty(); }
  void set_path(const std::string& p) { path_ = p; }
  /// Creates the file with its header; false (reported) if it cannot be.
  bool open(const char* header) {
    f_ = std::fopen(path_.c_str(), "wb");
    if (!f_ || std::fputs(header, f_) < 0) {
      std::fprintf(stderr, "%s: cannot write '%s': %s\n", kMe, path_.c_str(), std::strerror(errno));
      return false;
    }
    return true;
  }
  void write(const std::string& row) {
    if (f_ && std::fwrite(row.data(), 1, row.size(), f_) != row.size()) failed_ = true;
  }
  void flush() {
    if (f_ && std::fflush(f_) != 0) failed_ = true;
  }
  /// Closes the file; false (reported) if a write failed.
  bool close() {
    if (!f_) return true;
    const bool ok = std::fclose(f_) == 0 && !failed_;
    f_ = nullptr;
    if (!ok) std::fprintf(stderr, "%s: cannot write '%s'\n", kMe, path_.c_str());
    return ok;
  }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  bool failed_ = false;
};

struct Session {
  Fmt fmt = Fmt::kNone;
  Decoder dec;
  SurveyAssembler surveys;
  DynamicsAssembler dynamics;
  LiveTable table;
  WitsServer* wits_server = nullptr;
  RecordFile surveys_out, dynamics_out;
  std::string out, rec, row;
  std::uint64_t diagnostics = 0, max_diagnostics = 20;
  std::chrono::steady_clock::time_point last_render{};

  bool write_failed = false;  ///< a write to stdout failed (reported once, at the end)

  RecordStats record_stats() const {
    return {surveys.complete(), surveys.dropped(), dynamics.complete(), dynamics.dropped()};
  }

  void flush() {
    if (!out.empty()) {
      if (std::fwrite(out.data(), 1, out.size(), stdout) != out.size()) write_failed = true;
      out.clear();
    }
    if (std::fflush(stdout) != 0) write_failed = true;
    surveys_out.flush();
    dynamics_out.flush();
  }

  void frame(const CandumpRecord& r) {
    const Decoded d = dec.decode(r);
    switch (fmt) {
      case Fmt::kJsonl:
        append_jsonl(out, r, d);
        break;
      case Fmt::kCsv:
        append_csv(out, r, d);
        break;
      case Fmt::kTable:
        table.feed(r, d);
        break;
      case Fmt::kWits:
      case Fmt::kNone:
        break;
    }
    SurveyRecord sv;
    if (surveys.feed(r, d, sv)) survey(r, sv);
    DynamicsRecord dy;
    if (dynamics.feed(r, d, dy)) dynamic(r, dy);
    if (fmt == Fmt::kTable) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_render > std::chrono::milliseconds(200)) {
        last_render = now;
        table.render(out, dec.stats(), record_stats());
        flush();
      }
    }
    if (out.size() > (1u << 16)) flush();
  }

  /// A complete survey record, closed by frame r.
  void survey(const CandumpRecord& r, const SurveyRecord& sv) {
    switch (fmt) {
      case Fmt::kJsonl:
        append_survey_jsonl(out, r, sv);
        break;
      case Fmt::kCsv:
        append_survey_csv(out, r, sv);
        break;
      case Fmt::kWits:
        rec.clear();
        append_wits07(rec, sv);
        if (wits_server) {
          wits_server->send(rec);
        } else {
          out += rec;
        }
        break;
      case Fmt::kTable:
        table.feed(sv);
        break;
      case Fmt::kNone:
        break;
    }
    if (surveys_out.wanted()) {
      row.clear();
      append_survey_row(row, sv);
      surveys_out.write(row);
    }
  }

  /// A complete dynamics record, closed by frame r.
  void dynamic(const CandumpRecord& r, const DynamicsRecord& dy) {
    switch (fmt) {
      case Fmt::kJsonl:
        append_dynamics_jsonl(out, r, dy);
        break;
      case Fmt::kCsv:
        append_dynamics_csv(out, r, dy);
        break;
      case Fmt::kTable:
        table.feed(dy);
        break;
      case Fmt::kWits:
      case Fmt::kNone:
        break;
    }
    if (dynamics_out.wanted()) {
      row.clear();
      append_dynamics_row(row, dy);
      dynamics_out.write(row);
    }
  }

  /// The run has started: create the record files. False (reported) if one cannot be.
  bool start() {
    return (!surveys_out.wanted() || surveys_out.open(kSurveysCsvHeader)) &&
           (!dynamics_out.wanted() || dynamics_out.open(kDynamicsCsvHeader));
  }

  void malformed(std::uint64_t line_no, const char* why) {
    ++dec.stats().malformed;
    if (++diagnostics <= max_diagnostics) {
      std::fprintf(stderr, "%s: line %llu: %s\n", kMe, static_cast<unsigned long long>(line_no), why);
    } else if (diagnostics == max_diagnostics + 1) {
      std::fprintf(stderr, "%s: further malformed lines are only counted (--stats)\n", kMe);
    }
  }
};

/// Opens the --candump input (stdin for "-"); nullptr (reported) if it cannot be read.
std::FILE* open_candump(const std::string& path) {
  std::FILE* f = path == "-" ? stdin : std::fopen(path.c_str(), "rb");
  if (!f) {
    std::fprintf(stderr, "%s: cannot open --candump '%s': %s\n", kMe, path.c_str(), std::strerror(errno));
    return nullptr;
  }
  struct stat st {};
  if (::fstat(::fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {  // fopen takes a directory
    std::fprintf(stderr, "%s: cannot open --candump '%s': %s\n", kMe, path.c_str(), std::strerror(EISDIR));
    static_cast<void>(std::fclose(f));  // read only
    return nullptr;
  }
  return f;
}

int run_candump(Session& s, std::FILE* f, const std::string& path) {
  LineReader reader(f);
  std::string_view line;
  bool too_long = false;
  CandumpRecord r;
  std::uint64_t n = 0;
  while (!g_stop && reader.next(line, too_long)) {
    ++n;
    ++s.dec.stats().lines;
    if (too_long) {
      s.malformed(n, "line longer than 4096 characters");
      continue;
    }
    const char* why = nullptr;
    const LineKind k = parse_candump_line(line, r, why);
    if (k == LineKind::kFrame) {
      s.frame(r);
    } else if (k == LineKind::kMalformed) {
      s.malformed(n, why);
    }
  }
  const bool read_error = std::ferror(f) != 0;
  if (f != stdin) static_cast<void>(std::fclose(f));  // read only: nothing is lost if closing fails
  if (read_error) {
    std::fprintf(stderr, "%s: read error on --candump '%s' after line %llu\n", kMe, path.c_str(),
                 static_cast<unsigned long long>(n));
    return 2;
  }
  return 0;
}

/// Opens and binds a CAN_RAW socket on iface; -1 (reported) if it cannot be.
int open_socketcan(const std::string& iface) {
  if (iface.empty() || iface.size() >= IFNAMSIZ || ::if_nametoindex(iface.c_str()) == 0) {
    std::fprintf(
        stderr,
        "%s: no such CAN interface %s (create it with: ip link add dev %s type vcan && ip link set up %s)\n",
        kMe, iface.c_str(), iface.c_str(), iface.c_str());
    return -1;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    std::fprintf(stderr, "%s: cannot open a CAN socket: %s (kernel without SocketCAN? modprobe can_raw)\n",
                 kMe, std::strerror(errno));
    return -1;
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    std::fprintf(
        stderr,
        "%s: no such CAN interface %s (create it with: ip link add dev %s type vcan && ip link set up %s)\n",
        kMe, iface.c_str(), iface.c_str(), iface.c_str());
    ::close(fd);
    return -1;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::fprintf(stderr, "%s: cannot bind to %s: %s\n", kMe, iface.c_str(), std::strerror(errno));
    ::close(fd);
    return -1;
  }
  ::fcntl(fd, F_SETFL, O_NONBLOCK);
  return fd;
}

int run_socketcan(Session& s, int fd, const std::string& iface) {
  CandumpRecord r;
  // Cannot truncate: iface is shorter than IFNAMSIZ (checked above); r.iface holds IFNAMSIZ + 1.
  static_cast<void>(std::snprintf(r.iface, sizeof r.iface, "%s", iface.c_str()));
  while (!g_stop) {
    pollfd p{fd, POLLIN, 0};
    const int pr = ::poll(&p, 1, 200);
    if (pr < 0 && errno != EINTR) break;
    for (;;) {
      can_frame cf{};
      const ssize_t n = ::read(fd, &cf, sizeof cf);
      if (n != static_cast<ssize_t>(sizeof cf)) break;
      timeval tv{};
      ::gettimeofday(&tv, nullptr);
      r.t_us = static_cast<std::int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
      r.frame = mwd::fw::can::Frame{};
      r.frame.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
      r.frame.id = cf.can_id & (r.frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
      r.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
      if (cf.can_id & CAN_ERR_FLAG) continue;
      r.frame.dlc = cf.can_dlc > 8 ? 8 : cf.can_dlc;
      std::memcpy(r.frame.data.data(), cf.data, r.frame.dlc);
      ++s.dec.stats().lines;
      s.frame(r);
    }
    s.flush();
  }
  ::close(fd);
  return 0;
}

void print_stats(const DecodeStats& st, const RecordStats& rs) {
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const auto& b = st.by_status;
  std::fprintf(
      stderr,
      "%s stats: lines %llu, frames %llu, malformed lines %llu\n"
      "  ok %llu, crc %llu, length %llu, counter gap %llu, repeat %llu, stale %llu, unknown id %llu\n"
      "  lost (by counter) %llu, duplicated %llu, corrupt %llu, unknown %llu\n"
      "  survey records %llu, incomplete dropped %llu; dynamics records %llu, incomplete dropped %llu\n",
      kMe, u(st.lines), u(st.frames), u(st.malformed), u(b[0]), u(b[1]), u(b[4]), u(b[2]), u(b[3]), u(b[6]),
      u(b[5]), u(st.lost), u(b[3]), u(b[1] + b[4]), u(b[5]), u(rs.surveys), u(rs.surveys_dropped),
      u(rs.dynamics), u(rs.dynamics_dropped));
}

}  // namespace

static int tool_main(int argc, char** argv) {
  CLI::App app{"mwd-decode: decode the MWD probe's CAN bus (docs/can-protocol.md)"};
  std::string candump, iface, format, write_dbc_path, surveys_path, dynamics_path;
  int wits_port = 0;
  bool stats = false;
  unsigned max_diag = 20;
  auto* in_file = app.add_option("--candump", candump, "Read a candump -l / -L log (- = stdin)");
  auto* in_can = app.add_option("--can", iface, "Read a SocketCAN interface (e.g. can0, vcan0)");
  in_file->excludes(in_can);
  app.add_option("--format", format,
                 "Output: jsonl|csv|wits|table|none (default: table on a terminal, else jsonl)")
      ->check(CLI::IsMember({"jsonl", "csv", "wits", "table", "none"}));
  app.add_option("--wits-tcp", wits_port, "Serve the WITS stream to one TCP client on 127.0.0.1:PORT")
      ->check(CLI::Range(1, 65535));
  app.add_flag("--stats", stats,
               "Print a summary of ok/lost/duplicated/corrupt/unknown frames to stderr at the end");
  app.add_option("--max-diagnostics", max_diag, "Malformed lines reported one by one (then only counted)")
      ->capture_default_str();
  app.add_option("--surveys-out", surveys_path,
                 "Write the survey records as CSV here (the columns of mwd-sim run --surveys-out)");
  app.add_option("--dynamics-out", dynamics_path,
                 "Write the dynamics records as CSV here (the columns of mwd-sim run --dynamics-out)");
  app.add_option("--write-dbc", write_dbc_path, "Write the protocol's DBC file here and exit");
  app.footer("Exit status: 0 done (bad frames are reported with their status), 2 usage or I/O error.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!write_dbc_path.empty()) {
    std::FILE* f = std::fopen(write_dbc_path.c_str(), "wb");
    const std::string t = write_dbc();
    if (!f || std::fwrite(t.data(), 1, t.size(), f) != t.size()) {
      std::fprintf(stderr, "%s: cannot write '%s'\n", kMe, write_dbc_path.c_str());
      if (f) static_cast<void>(std::fclose(f));  // already failed: the error is reported
      return 2;
    }
    if (std::fclose(f) != 0) {  // the last buffered bytes are written here
      std::fprintf(stderr, "%s: cannot write '%s'\n", kMe, write_dbc_path.c_str());
      return 2;
    }
    return 0;
  }
  if (candump.empty() && iface.empty()) {
    std::fprintf(stderr, "%s: give --candump FILE|- or --can IFACE (see --help)\n", kMe);
    return 2;
  }
  if (!surveys_path.empty() && (surveys_path == dynamics_path || surveys_path == candump)) {
    std::fprintf(stderr, "%s: --surveys-out '%s' is also the %s\n", kMe, surveys_path.c_str(),
                 surveys_path == candump ? "--candump input" : "--dynamics-out file");
    return 2;
  }
  if (!dynamics_path.empty() && dynamics_path == candump) {
    std::fprintf(stderr, "%s: --dynamics-out '%s' is also the --candump input\n", kMe, dynamics_path.c_str());
    return 2;
  }
  Session s;
  s.surveys_out.set_path(surveys_path);
  s.dynamics_out.set_path(dynamics_path);
  s.max_diagnostics = max_diag;
  if (format.empty()) format = (wits_port ? "wits" : (::isatty(1) ? "table" : "jsonl"));
  s.fmt = format == "jsonl"   ? Fmt::kJsonl
          : format == "csv"   ? Fmt::kCsv
          : format == "wits"  ? Fmt::kWits
          : format == "table" ? Fmt::kTable
                              : Fmt::kNone;
  if (wits_port && s.fmt != Fmt::kWits) {
    std::fprintf(stderr, "%s: --wits-tcp needs --format wits\n", kMe);
    return 2;
  }
  if (std::signal(SIGINT, on_signal) == SIG_ERR || std::signal(SIGTERM, on_signal) == SIG_ERR) {
    std::fprintf(stderr, "%s: cannot install the SIGINT/SIGTERM handlers\n", kMe);
    return 2;
  }
  // The input first, then the WITS client, then the record files: a run refused on any of them
  // has written nothing.
  std::FILE* in = nullptr;
  int fd = -1;
  if (!candump.empty()) {
    in = open_candump(candump);
    if (!in) return 2;
  } else {
    fd = open_socketcan(iface);
    if (fd < 0) return 2;
  }
  auto close_input = [&] {
    if (in && in != stdin) static_cast<void>(std::fclose(in));  // read only: nothing is lost if it fails
    if (fd >= 0) ::close(fd);
  };
  WitsServer server;
  if (wits_port) {
    if (!server.open(wits_port)) {
      std::fprintf(stderr, "%s: cannot serve WITS on 127.0.0.1:%d: %s\n", kMe, wits_port,
                   std::strerror(errno));
      close_input();
      return 2;
    }
    s.wits_server = &server;
  }
  if (!s.start()) {
    close_input();
    return 2;
  }
  if (s.fmt == Fmt::kCsv) append_csv_header(s.out);
  const int rc = in ? run_candump(s, in, candump) : run_socketcan(s, fd, iface);
  s.surveys.finish();  // a record still open at the end is incomplete
  s.dynamics.finish();
  if (s.fmt == Fmt::kTable) s.table.render(s.out, s.dec.stats(), s.record_stats());
  s.flush();
  const bool surveys_ok = s.surveys_out.close();  // each reports its own error
  const bool dynamics_ok = s.dynamics_out.close();
  if (stats) print_stats(s.dec.stats(), s.record_stats());
  if (s.write_failed) {
    std::fprintf(stderr, "%s: cannot write the output (stdout)\n", kMe);
    return rc != 0 ? rc : 2;
  }
  if (!surveys_ok || !dynamics_ok) return rc != 0 ? rc : 2;
  return rc;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  try {
    return tool_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-decode: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-decode: unknown exception\n");
  }
  return 2;
}
