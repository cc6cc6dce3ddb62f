// mwd-decode: the surface decoder of the probe's CAN bus.
//   mwd-decode --candump FILE|-  [--format jsonl|csv|wits|table|none] [--output FILE|-] [--stats]
//                                [--wits-tcp PORT] [--surveys-out FILE] [--dynamics-out FILE]
//   mwd-decode --can IFACE       [...]
//   mwd-decode --write-dbc FILE  (the DBC from the protocol table)
// Exit status: 0 done (bad frames and lines are reported, not fatal; also when ended by SIGINT or
// SIGTERM), 2 usage or I/O error. Output files are written beside their target and renamed over
// it when the run is done (atomic_file.hpp): a refused or failed run leaves them as they were.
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
#include <vector>

#include <CLI/CLI.hpp>

#include "mwd/surface/atomic_file.hpp"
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

/// SIGINT and SIGTERM set g_stop. Without SA_RESTART: a blocking call (poll, read, accept) returns
/// EINTR, and every wait of the tool is a poll() with a timeout that looks at g_stop.
bool install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  return ::sigaction(SIGINT, &sa, nullptr) == 0 && ::sigaction(SIGTERM, &sa, nullptr) == 0;
}

constexpr int kPollMs = 100;  ///< how often a wait looks at g_stop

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
  /// Listens and waits for the first client; true also when a stop ends the wait (no client then).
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
    ::fcntl(listen_, F_SETFL, O_NONBLOCK);
    while (!g_stop) {  // the stream starts when the client is there
      pollfd p{listen_, POLLIN, 0};
      const int pr = ::poll(&p, 1, kPollMs);
      if (pr < 0 && errno != EINTR) return false;
      if (pr <= 0) continue;
      client_ = ::accept(listen_, nullptr, nullptr);
      if (client_ >= 0) {
        std::fprintf(stderr, "%s: WITS client connected\n", kMe);
        return true;
      }
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNABORTED) return false;
    }
    return true;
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
/// checked, input and WITS server open), so a refused run writes no file; renamed over its target
/// by commit() when the run is done.
class RecordFile {
 public:
  bool wanted() const { return !path_.empty(); }
  void set_path(const std::string& p) { path_ = p; }
  /// Creates the file with its header; false (reported) if it cannot be.
  bool open(const char* header) {
    std::string err;
    if (!file_.open(path_, err) || std::fputs(header, file_.get()) < 0) {
      std::fprintf(stderr, "%s: %s\n", kMe,
                   err.empty() ? ("cannot write '" + path_ + "'").c_str() : err.c_str());
      file_.discard();
      return false;
    }
    return true;
  }
  void write(const std::string& row) {
    if (file_.get() && std::fwrite(row.data(), 1, row.size(), file_.get()) != row.size()) failed_ = true;
  }
  void flush() {
    if (file_.get() && std::fflush(file_.get()) != 0) failed_ = true;
  }
  /// Closes the file and renames it over its target; false (reported) if a write failed.
  bool commit() {
    std::string err;
    if (failed_) {
      file_.discard();
      std::fprintf(stderr, "%s: cannot write '%s'\n", kMe, path_.c_str());
      return false;
    }
    if (!file_.commit(err)) {
      std::fprintf(stderr, "%s: %s\n", kMe, err.c_str());
      return false;
    }
    return true;
  }
  void discard() { file_.discard(); }

 private:
  std::string path_;
  AtomicFile file_;
  bool failed_ = false;
};

struct Session {
  Fmt fmt = Fmt::kNone;
  Decoder dec;
  SurveyAssembler surveys;
  DynamicsAssembler dynamics;
  LiveTable table;
  WitsServer* wits_server = nullptr;
  TimeJudge clock;
  std::FILE* output = stdout;  ///< --output (stdout or its temporary file)
  RecordFile surveys_out, dynamics_out;
  std::string out, rec, row;
  std::uint64_t diagnostics = 0, max_diagnostics = 20;
  std::chrono::steady_clock::time_point last_render{};

  bool write_failed = false;  ///< a write to the output failed (reported once, at the end)

  RecordStats record_stats() const {
    return {surveys.complete(), surveys.dropped(), dynamics.complete(), dynamics.dropped()};
  }

  void flush() {
    if (!out.empty()) {
      if (std::fwrite(out.data(), 1, out.size(), output) != out.size()) write_failed = true;
      out.clear();
    }
    if (std::fflush(output) != 0) write_failed = true;
    surveys_out.flush();
    dynamics_out.flush();
  }

  /// A frame as read: through the bus clock (at most one frame late) to decode().
  void frame(const CandumpRecord& r) {
    clock.feed(r, [this](const CandumpRecord& x, bool time_jump) { decode(x, time_jump); });
  }
  /// The end of the input, or a pause of a live bus: the frame the bus clock holds, if any.
  void settle() {
    clock.finish([this](const CandumpRecord& x, bool time_jump) { decode(x, time_jump); });
  }

  void decode(const CandumpRecord& r, bool time_jump) {
    const Decoded d = dec.decode(r, time_jump);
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
    if (out.size() > (1u << 20)) flush();  // large writes: the fewest system calls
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

/// Opens the --candump input (stdin for "-"); -1 (reported) if it cannot be read. A FIFO is opened
/// without blocking (open would wait for a writer, deaf to a signal) and stays non-blocking: the
/// reader waits in poll().
int open_candump(const std::string& path) {
  const int fd = path == "-" ? 0 : ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  struct stat st {};
  const int e = fd < 0 ? errno : ::fstat(fd, &st) != 0 ? errno : S_ISDIR(st.st_mode) ? EISDIR : 0;
  if (e != 0) {
    std::fprintf(stderr, "%s: cannot open --candump '%s': %s\n", kMe, path.c_str(), std::strerror(e));
    if (fd > 0) ::close(fd);
    return -1;
  }
  if (fd > 0 && !S_ISFIFO(st.st_mode)) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return fd;
}

int run_candump(Session& s, int fd, const std::string& path) {
  LineReader reader(fd, &g_stop);
  // Waiting for input: what is decoded goes out (a frame the bus clock holds stays held: a pipe
  // that is empty for a moment says nothing about the next frame's time).
  reader.on_idle([](void* session) { static_cast<Session*>(session)->flush(); }, &s);
  std::string_view line;
  bool too_long = false;
  CandumpRecord r;
  std::uint64_t n = 0;
  // The reader ends at a stop before it reads more: the lines already read are decoded.
  while (reader.next(line, too_long)) {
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
    } else if (k == LineKind::kErrorFrame) {
      ++s.dec.stats().error_frames;
    } else if (k == LineKind::kMalformed) {
      s.malformed(n, why);
    }
  }
  if (fd > 0) ::close(fd);  // read only: nothing is lost if closing fails
  if (reader.error()) {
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
    const int pr = ::poll(&p, 1, kPollMs);
    if (pr < 0 && errno != EINTR) break;
    if (pr == 0) s.settle();  // a pause of the bus: nothing contradicts a held frame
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
      ++s.dec.stats().lines;
      if (cf.can_id & CAN_ERR_FLAG) {
        ++s.dec.stats().error_frames;
        continue;
      }
      r.frame.dlc = cf.can_dlc > 8 ? 8 : cf.can_dlc;
      std::memcpy(r.frame.data.data(), cf.data, r.frame.dlc);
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
      "%s stats: lines %llu, frames %llu, malformed lines %llu, error frames %llu\n"
      "  ok %llu, crc %llu, length %llu, counter gap %llu, repeat %llu, stale %llu, time jump %llu, unknown "
      "id "
      "%llu\n"
      "  lost (by counter) %llu, duplicated %llu, corrupt %llu, unknown %llu\n"
      "  survey records %llu, incomplete dropped %llu; dynamics records %llu, incomplete dropped %llu\n",
      kMe, u(st.lines), u(st.frames), u(st.malformed), u(st.error_frames), u(b[0]), u(b[1]), u(b[4]), u(b[2]),
      u(b[3]), u(b[6]), u(b[7]), u(b[5]), u(st.lost), u(b[3]), u(b[1] + b[4]), u(b[5]), u(rs.surveys),
      u(rs.surveys_dropped), u(rs.dynamics), u(rs.dynamics_dropped));
}

/// --write-dbc: the DBC, written atomically.
int write_dbc_file(const std::string& path) {
  AtomicFile f;
  std::string err;
  const std::string t = write_dbc();
  if (!f.open(path, err) || std::fwrite(t.data(), 1, t.size(), f.get()) != t.size() || !f.commit(err)) {
    std::fprintf(stderr, "%s: %s\n", kMe,
                 err.empty() ? ("cannot write '" + path + "'").c_str() : err.c_str());
    return 2;
  }
  return 0;
}

struct Named {
  const char* option;
  std::string path;
};

/// Refuses (reported, false) an output that is the --candump input, or two outputs on one file.
bool outputs_distinct(const std::string& candump, const std::vector<Named>& outs) {
  for (std::size_t i = 0; i < outs.size(); ++i) {
    if (outs[i].path.empty()) continue;
    if (!candump.empty() && same_file(outs[i].path, 1, candump, 0)) {
      std::fprintf(stderr, "%s: %s '%s' is also the --candump input (it would be overwritten)\n", kMe,
                   outs[i].option, outs[i].path.c_str());
      return false;
    }
    for (std::size_t j = i + 1; j < outs.size(); ++j) {
      if (outs[j].path.empty() || !same_file(outs[i].path, 1, outs[j].path, 1)) continue;
      std::fprintf(stderr, "%s: %s '%s' is also the %s file\n", kMe, outs[i].option, outs[i].path.c_str(),
                   outs[j].option);
      return false;
    }
  }
  return true;
}

Fmt parse_format(const std::string& f) {
  return f == "jsonl"   ? Fmt::kJsonl
         : f == "csv"   ? Fmt::kCsv
         : f == "wits"  ? Fmt::kWits
         : f == "table" ? Fmt::kTable
                        : Fmt::kNone;
}

}  // namespace

static int tool_main(int argc, char** argv) {
  CLI::App app{"mwd-decode: decode the MWD probe's CAN bus (docs/can-protocol.md)"};
  std::string candump, iface, format, write_dbc_path, output_path, surveys_path, dynamics_path;
  int wits_port = 0;
  bool stats = false;
  unsigned max_diag = 20;
  auto* in_file = app.add_option("--candump", candump, "Read a candump -l / -L log (- = stdin)");
  auto* in_can = app.add_option("--can", iface, "Read a SocketCAN interface (e.g. can0, vcan0)");
  in_file->excludes(in_can);
  app.add_option("--format", format,
                 "Output: jsonl|csv|wits|table|none (default: wits with --wits-tcp, else table on a "
                 "terminal, else jsonl)")
      ->check(CLI::IsMember({"jsonl", "csv", "wits", "table", "none"}));
  app.add_option("--output", output_path, "Write the output here instead of stdout (- = stdout)");
  app.add_option("--wits-tcp", wits_port,
                 "Serve the WITS stream to one TCP client on 127.0.0.1:PORT (needs --format wits, the "
                 "default with this option)")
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
  app.footer(
      "Exit status: 0 done (bad frames are reported with their status; also when ended by SIGINT or "
      "SIGTERM, with the output so far), 2 usage or I/O error (no output file touched).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!write_dbc_path.empty()) return write_dbc_file(write_dbc_path);
  if (candump.empty() && iface.empty()) {
    std::fprintf(stderr, "%s: give --candump FILE|- or --can IFACE (see --help)\n", kMe);
    return 2;
  }
  const std::string out_path = output_path.empty() ? "-" : output_path;
  if (!outputs_distinct(candump, {{"--output", output_path == "-" ? "" : output_path},
                                  {"--surveys-out", surveys_path},
                                  {"--dynamics-out", dynamics_path}}))
    return 2;
  Session s;
  s.surveys_out.set_path(surveys_path);
  s.dynamics_out.set_path(dynamics_path);
  s.max_diagnostics = max_diag;
  if (format.empty()) format = (wits_port ? "wits" : (out_path == "-" && ::isatty(1) ? "table" : "jsonl"));
  s.fmt = parse_format(format);
  if (wits_port && s.fmt != Fmt::kWits) {
    std::fprintf(stderr,
                 "%s: --wits-tcp needs --format wits (the TCP client gets the WITS records): give --format "
                 "wits or leave --format out\n",
                 kMe);
    return 2;
  }
  if (!install_signal_handlers()) {
    std::fprintf(stderr, "%s: cannot install the SIGINT/SIGTERM handlers\n", kMe);
    return 2;
  }
  // The input first, then the WITS client, then the output files: a run refused on any of them
  // has written nothing.
  const int in = !candump.empty() ? open_candump(candump) : open_socketcan(iface);
  if (in < 0) return 2;
  auto close_input = [&] {
    if (in > 0) ::close(in);  // read only: nothing is lost if it fails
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
  AtomicFile output;
  std::string err;
  if (!output.open(out_path, err)) {
    std::fprintf(stderr, "%s: %s\n", kMe, err.c_str());
    close_input();
    return 2;
  }
  s.output = output.get();
  if (!s.start()) {
    close_input();
    return 2;  // the files opened so far are discarded by their destructors
  }
  if (s.fmt == Fmt::kCsv) append_csv_header(s.out);
  const int rc = !candump.empty() ? run_candump(s, in, candump) : run_socketcan(s, in, iface);
  s.settle();
  s.surveys.finish();  // a record still open at the end is incomplete
  s.dynamics.finish();
  if (s.fmt == Fmt::kTable) s.table.render(s.out, s.dec.stats(), s.record_stats());
  s.flush();
  if (stats) print_stats(s.dec.stats(), s.record_stats());
  if (rc != 0 || s.write_failed) {  // not done: every output file stays as it was
    if (s.write_failed) std::fprintf(stderr, "%s: cannot write the output (%s)\n", kMe, out_path.c_str());
    s.surveys_out.discard();
    s.dynamics_out.discard();
    output.discard();
    return rc != 0 ? rc : 2;
  }
  bool ok = output.commit(err);
  if (!ok) std::fprintf(stderr, "%s: %s\n", kMe, err.c_str());
  ok = s.surveys_out.commit() && ok;  // each reports its own error
  ok = s.dynamics_out.commit() && ok;
  return ok ? 0 : 2;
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
