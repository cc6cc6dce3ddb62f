// mwd-probe-linux: the probe firmware on a Linux board (boards/linux-sbc, boards/linux-host).
//
// One sampling thread (optionally SCHED_FIFO + mlockall, falling back with a warning) runs, frame
// after frame: the firmware's Sampler on LinuxClock (CLOCK_MONOTONIC) → fw::Probe (front end,
// pipeline, CAN telemetry) → a transmit queue (fw::can::TxQueue, the S5 priority/drop rule) →
// SocketCAN, never blocking: a frame the socket refuses (kBusy: ENOBUFS/EAGAIN) stays queued and is
// retried after the next frame; a full queue drops by the queue's rule and counts it. Between frames
// it takes the surface's commands from the bus (fw::can::CommandProcessor, an ack for each) without
// waiting. With --flow-line, the flow switch's line is read before each frame is processed
// (fw::Probe::set_flow; a failed read makes that frame's flow NO_INPUT and is counted). The main
// thread only waits for SIGTERM/SIGINT. Nothing in the sampling loop allocates
// (counted: heap_allocs_in_loop at exit). Run `mwd-probe-linux --help`.
#include <getopt.h>
#include <pthread.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/resource.h>
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <thread>

#include "../app/code_table.hpp"
#include "adc_sources.hpp"
#include "flow_input.hpp"
#include "mwd/board/linux_board.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/can/command.hpp"
#include "mwd/fw/poll_sequence.hpp"
#include "mwd/fw/probe.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/hal/linux/ad7689.hpp"
#include "mwd/hal/linux/gpiod.hpp"
#include "mwd/hal/linux/linux_clock.hpp"
#include "mwd/hal/linux/realtime.hpp"
#include "mwd/hal/linux/socketcan.hpp"
#include "mwd/hal/linux/spidev.hpp"

// ---- heap accounting: every C++ allocation while the loop is armed is counted ------------------
namespace {
std::atomic<bool> g_loop_armed{false};
std::atomic<std::uint64_t> g_loop_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_loop_armed.load(std::memory_order_relaxed)) g_loop_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

namespace fw = mwd::fw;
namespace can = mwd::fw::can;
namespace hal = mwd::hal;
namespace lx = mwd::hal::linux_hal;
namespace tbl = mwd::app::table;
using Scalar = double;
constexpr const char* kMe = "mwd-probe-linux";
const mwd::board::LinuxBoard& kBoard = mwd::board::kLinuxBoard;

struct Options {
  std::string adc = "ad7689";
  std::string can_iface = kBoard.can_iface;
  bool use_can = true;
  std::string gpiochip = kBoard.gpiochip;
  bool use_gpio = true;
  bool drdy = false;
  std::int64_t drdy_timeout_ns = 0;  ///< 0: 3 slots
  std::string mux_readback;  ///< sysfs dir of a gpio-sim chip (…/gpiochipN)
  std::string flow_arg;  ///< --flow-line as given ("" = no flow input)
  mwd::probe_linux::FlowLineSpec flow;
  std::string spidev = kBoard.spidev;
  std::uint32_t spi_hz = kBoard.spi_hz;
  std::int64_t slot_ns = 1'000'000;
  std::uint64_t frames = 0;
  fw::Method method = fw::Method::kAuto;
  int variant = 1;
  int node = kBoard.can_node;
  int rt_prio = 0;
  std::int64_t wake_early_ns = 150'000;
  double btotal_nT = tbl::kBtotalNt, dip_deg = tbl::kDipDeg, gtotal_g = tbl::kGtotalG;
  std::string calib_blob;
  std::string can_log, frames_out;
  int sndbuf = 0;
  bool quiet = false;
};

void usage(FILE* f) {
  std::fprintf(f,
               "Usage: %s [options]\n"
               "The MWD probe firmware on Linux: samples the multiplexed ADC, runs the pipeline and sends\n"
               "the telemetry on SocketCAN; takes the surface's commands from the bus. Runs until SIGTERM\n"
               "or SIGINT (or --frames N), then prints its counters.\n\n"
               "  --adc ad7689|sim     converter: the AD7689 on spidev (default) or the MCU images' code\n"
               "                       table (firmware/app/code_table.hpp) played back, looped\n"
               "  --spidev PATH        AD7689 spidev node (default %s), --spi-hz HZ (default %u)\n"
               "  --gpiochip ID        chip of the mux/power/data-ready lines: name, path, number or\n"
               "                       label (default %s; lines A0..A2 %u %u %u, power %u, data-ready %u)\n"
               "  --no-gpio            no GPIO at all (sim only: no mux lines, no power enable)\n"
               "  --drdy               sim: take each conversion on a data-ready edge (else a timeout)\n"
               "  --drdy-timeout-us US no data-ready edge within US: the conversion fails (default 3 slots)\n"
               "  --mux-readback DIR   sim on gpio-sim: read the address back from DIR/sim_gpioN/value\n"
               "  --flow-line CHIP:OFFSET[:active-low]\n"
               "                       flow switch (pumps on/off) on input line OFFSET of gpiochip CHIP\n"
               "                       (name, path, number or label, as --gpiochip), read before every\n"
               "                       frame: high = flow ON, low = OFF (inverted with :active-low, for a\n"
               "                       switch that pulls the line to ground); flow ON rules out STATIC.\n"
               "                       A failed read: that frame's flow is NO_INPUT, counted\n"
               "                       (flow_read_errors), the probe runs on. Default: none (NO_INPUT)\n"
               "                       e.g. --flow-line gpiochip0:21:active-low\n"
               "  --can IFACE          SocketCAN interface (default %s); --no-can: none\n"
               "  --node N             CAN node id 0..15 (default %u)\n"
               "  --sndbuf BYTES       SO_SNDBUF of the CAN socket (default: the kernel's)\n"
               "  --slot-us US         slot time (default 1000 = the board's 1 ms slots)\n"
               "  --variant 1..4       Table 1 poll sequence (default 1)\n"
               "  --method M           none|seed|resample|track|smooth|auto (default auto)\n"
               "  --btotal-nT B --dip-deg D --gtotal-g G   QC reference (default 50000, 60, 1)\n"
               "  --calib-blob FILE    calibration blob (sim default: the code table's blob)\n"
               "  --frames N           stop after N frames (default 0: until SIGTERM)\n"
               "  --realtime PRIO      sampling thread SCHED_FIFO PRIO + mlockall (needs CAP_SYS_NICE,\n"
               "                       CAP_IPC_LOCK; falls back with a warning); default 0 = off\n"
               "  --wake-early-us US   sleep until US before each conversion, spin the rest (default 150)\n"
               "  --can-log FILE       candump -L log of every frame the socket accepted\n"
               "  --frames-out FILE    frames CSV (README format)\n"
               "  --quiet              only the counters at exit\n"
               "  --help\n"
               "Exit status: 0 clean, 1 ran but lost frames/conversions, 2 usage or setup error.\n",
               kMe, kBoard.spidev, kBoard.spi_hz, kBoard.gpiochip, kBoard.line_a0, kBoard.line_a1, kBoard.line_a2,
               kBoard.line_power, kBoard.line_data_ready, kBoard.can_iface, kBoard.can_node);
}

bool parse_num(const char* s, double lo, double hi, double& out) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (errno || end == s || *end != '\0' || !(v >= lo && v <= hi)) return false;
  out = v;
  return true;
}

int parse(int argc, char** argv, Options& o) {
  enum {
    kAdc = 1000, kDrdyTimeout, kSpidev, kSpiHz, kGpiochip, kNoGpio, kDrdy, kReadback, kFlowLine, kCan, kNoCan, kNode, kSndbuf, kSlot,
    kVariant, kMethod, kBt, kDip, kGt, kBlob, kFrames, kRt, kWake, kCanLog, kFramesOut, kQuiet, kHelp
  };
  static const option opts[] = {
      {"adc", required_argument, nullptr, kAdc},         {"spidev", required_argument, nullptr, kSpidev},
      {"spi-hz", required_argument, nullptr, kSpiHz},    {"gpiochip", required_argument, nullptr, kGpiochip},
      {"no-gpio", no_argument, nullptr, kNoGpio},        {"drdy", no_argument, nullptr, kDrdy},
      {"drdy-timeout-us", required_argument, nullptr, kDrdyTimeout},
      {"mux-readback", required_argument, nullptr, kReadback}, {"can", required_argument, nullptr, kCan},
      {"flow-line", required_argument, nullptr, kFlowLine},
      {"no-can", no_argument, nullptr, kNoCan},          {"node", required_argument, nullptr, kNode},
      {"sndbuf", required_argument, nullptr, kSndbuf},   {"slot-us", required_argument, nullptr, kSlot},
      {"variant", required_argument, nullptr, kVariant}, {"method", required_argument, nullptr, kMethod},
      {"btotal-nT", required_argument, nullptr, kBt},    {"dip-deg", required_argument, nullptr, kDip},
      {"gtotal-g", required_argument, nullptr, kGt},     {"calib-blob", required_argument, nullptr, kBlob},
      {"frames", required_argument, nullptr, kFrames},   {"realtime", required_argument, nullptr, kRt},
      {"wake-early-us", required_argument, nullptr, kWake},
      {"can-log", required_argument, nullptr, kCanLog},  {"frames-out", required_argument, nullptr, kFramesOut},
      {"quiet", no_argument, nullptr, kQuiet},           {"help", no_argument, nullptr, kHelp},
      {nullptr, 0, nullptr, 0}};
  int c = 0;
  double v = 0;
  auto bad = [&](const char* what) {
    std::fprintf(stderr, "%s: bad value for %s: '%s' (see --help)\n", kMe, what, optarg ? optarg : "");
    return 2;
  };
  while ((c = getopt_long(argc, argv, "", opts, nullptr)) != -1) {
    switch (c) {
      case kAdc:
        o.adc = optarg;
        if (o.adc != "ad7689" && o.adc != "sim") return bad("--adc");
        break;
      case kSpidev: o.spidev = optarg; break;
      case kSpiHz:
        if (!parse_num(optarg, 1e5, 4e7, v)) return bad("--spi-hz");
        o.spi_hz = static_cast<std::uint32_t>(v);
        break;
      case kGpiochip: o.gpiochip = optarg; break;
      case kNoGpio: o.use_gpio = false; break;
      case kDrdy: o.drdy = true; break;
      case kDrdyTimeout:
        if (!parse_num(optarg, 10, 1e7, v)) return bad("--drdy-timeout-us");
        o.drdy_timeout_ns = static_cast<std::int64_t>(v) * 1000;
        break;
      case kReadback: o.mux_readback = optarg; break;
      case kFlowLine:
        if (!mwd::probe_linux::parse_flow_line(optarg, o.flow)) {
          std::fprintf(stderr,
                       "%s: bad value for --flow-line: '%s': write CHIP:OFFSET or CHIP:OFFSET:active-low, the\n"
                       "chip as for --gpiochip and the line offset a number, e.g. --flow-line gpiochip0:21 or\n"
                       "--flow-line mwd-sim:5:active-low (see --help)\n",
                       kMe, optarg);
          return 2;
        }
        o.flow_arg = optarg;
        break;
      case kCan: o.can_iface = optarg; break;
      case kNoCan: o.use_can = false; break;
      case kNode:
        if (!parse_num(optarg, 0, 15, v)) return bad("--node");
        o.node = static_cast<int>(v);
        break;
      case kSndbuf:
        if (!parse_num(optarg, 0, 1 << 24, v)) return bad("--sndbuf");
        o.sndbuf = static_cast<int>(v);
        break;
      case kSlot:
        if (!parse_num(optarg, 100, 100000, v)) return bad("--slot-us (100..100000)");
        o.slot_ns = static_cast<std::int64_t>(v) * 1000;
        break;
      case kVariant:
        if (!parse_num(optarg, 1, 4, v)) return bad("--variant");
        o.variant = static_cast<int>(v);
        break;
      case kMethod:
        if (!fw::method_from_name(optarg, o.method)) return bad("--method");
        break;
      case kBt:
        if (!parse_num(optarg, 1000, 100000, o.btotal_nT)) return bad("--btotal-nT");
        break;
      case kDip:
        if (!parse_num(optarg, -90, 90, o.dip_deg)) return bad("--dip-deg");
        break;
      case kGt:
        if (!parse_num(optarg, 0.5, 1.5, o.gtotal_g)) return bad("--gtotal-g");
        break;
      case kBlob: o.calib_blob = optarg; break;
      case kFrames:
        if (!parse_num(optarg, 0, 1e15, v)) return bad("--frames");
        o.frames = static_cast<std::uint64_t>(v);
        break;
      case kRt:
        if (!parse_num(optarg, 0, 99, v)) return bad("--realtime (0..99)");
        o.rt_prio = static_cast<int>(v);
        break;
      case kWake:
        if (!parse_num(optarg, 0, 10000, v)) return bad("--wake-early-us (0..10000)");
        o.wake_early_ns = static_cast<std::int64_t>(v) * 1000;
        break;
      case kCanLog: o.can_log = optarg; break;
      case kFramesOut: o.frames_out = optarg; break;
      case kQuiet: o.quiet = true; break;
      case kHelp: usage(stdout); return 0;
      default: usage(stderr); return 2;
    }
  }
  if (optind < argc) {
    std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", kMe, argv[optind]);
    return 2;
  }
  if (o.adc == "ad7689" && (o.drdy || !o.mux_readback.empty())) {
    std::fprintf(stderr, "%s: --drdy and --mux-readback are for --adc sim (the AD7689 driver has its own EOC)\n", kMe);
    return 2;
  }
  if (!o.use_gpio && (o.drdy || !o.mux_readback.empty() || o.adc == "ad7689")) {
    std::fprintf(stderr, "%s: --no-gpio only with --adc sim and without --drdy/--mux-readback\n", kMe);
    return 2;
  }
  if (!o.use_gpio && !o.flow_arg.empty()) {
    std::fprintf(stderr, "%s: --no-gpio means no GPIO at all: drop --flow-line, or --no-gpio\n", kMe);
    return 2;
  }
  return -1;
}

/// A buffered output file with a static buffer (no heap once open).
struct OutFile {
  FILE* f = nullptr;
  char buf[1 << 16];
  bool open(const std::string& path) {
    f = std::fopen(path.c_str(), "w");
    if (f) std::setvbuf(f, buf, _IOFBF, sizeof buf);
    return f != nullptr;
  }
  void put(const char* s, std::size_t n) {
    if (f) std::fwrite(s, 1, n, f);
  }
  void close() {
    if (f) std::fclose(f);
    f = nullptr;
  }
};

struct Counters {
  std::uint64_t frames_out = 0, lost_by_seq = 0, tx_sent = 0, tx_busy = 0, tx_down = 0, tx_invalid = 0;
  std::uint64_t tx_dropped_app = 0, bus_off_events = 0, down_events = 0, error_passive_events = 0;
  std::uint64_t rx_frames = 0, commands = 0, acks = 0, applied = 0, rejected = 0, idle_frames = 0;
  std::uint64_t max_queue = 0, surveys = 0;
};

std::atomic<bool> g_stop{false};
pthread_t g_main_thread;

std::int64_t rss_kb() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  long pages = 0, resident = 0;
  if (f) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/// Everything the sampling thread owns. Static storage: nothing in here is on the heap.
struct App {
  Options o;
  lx::LinuxClock clock{50'000};
  lx::ProbeGpio gpio;
  lx::SpidevTransport spi;
  alignas(lx::Ad7689) unsigned char ad_storage[sizeof(lx::Ad7689)];
  lx::Ad7689* ad = nullptr;
  alignas(mwd::probe_linux::LoopTableAdc) unsigned char sim_storage[sizeof(mwd::probe_linux::LoopTableAdc)];
  mwd::probe_linux::LoopTableAdc* sim = nullptr;
  alignas(mwd::probe_linux::BoardAdc) unsigned char badc_storage[sizeof(mwd::probe_linux::BoardAdc)];
  mwd::probe_linux::BoardAdc* badc = nullptr;
  int rb_fd[3] = {-1, -1, -1};
  lx::GpioChip flow_chip;  ///< the flow line's chip (opened on its own, may be the board's)
  lx::GpiodInput flow_line;
  mwd::probe_linux::FlowInput flow;
  bool flow_failing = false;  ///< the last read failed (reported once per change)
  lx::SocketCan bus;
  fw::RingBuffer<fw::RawFrame, 8> ring;
  alignas(fw::Sampler<8>) unsigned char sampler_storage[sizeof(fw::Sampler<8>)];
  fw::Sampler<8>* sampler = nullptr;
  alignas(fw::Probe<Scalar>) unsigned char probe_storage[sizeof(fw::Probe<Scalar>)];
  fw::Probe<Scalar>* probe = nullptr;
  std::uint64_t probe_tx_dropped_before = 0;  ///< of the Probe objects replaced by a reconfiguration
  mwd::algo::Calibration<Scalar> cal = mwd::algo::Calibration<Scalar>::identity();
  bool calibrated = false;
  can::TxQueue<64> q;
  can::CommandProcessor cmd{0};
  can::ProbeConfig cfg{};
  can::ProbeState state = can::ProbeState::kSampling;
  hal::BusState bus_state = hal::BusState::kOk;
  Counters n;
  OutFile can_log, frames_out;
  std::int64_t rss_warm_kb = 0, rss_end_kb = 0;
  lx::RealtimeResult rt;
  std::uint32_t next_seq = 0;
  bool have_seq = false;
  int exit_code = 0;

  // Probe output sink.
  void frame(const fw::FrameResult& r) {
    ++n.frames_out;
    if (frames_out.f) {
      fw::Line<192> l;
      fw::format_frame_row(r, l);
      frames_out.put(l.c_str(), l.size());
    }
  }
  void can(std::int64_t, const can::Frame& f) { queue(f); }
  // Surveys and dynamics leave through their CAN frames.
  void survey(const fw::SurveyRecord& /*s*/) { ++n.surveys; }
  void dynamics(const fw::DynamicsRecord& /*d*/) {}

  void queue(const can::Frame& f) {
    std::uint8_t node = 0;
    const can::MessageDef* d = can::lookup(f.id, f.extended, node);
    if (!q.push(f, d ? d->function : 0xFF)) ++n.tx_dropped_app;
    if (q.size() > n.max_queue) n.max_queue = q.size();
  }

  /// Hands queued frames to the socket until it refuses one; never waits.
  void pump() {
    if (!o.use_can) {
      can::Frame f;
      while (q.pop(f)) {
      }
      return;
    }
    can::Frame f;
    while (q.pop(f)) {
      const hal::Status s = bus.send(f);
      if (s == hal::Status::kOk) {
        ++n.tx_sent;
        if (can_log.f) {
          fw::Line<64> l;
          fw::format_candump(clock.now_ns(), o.can_iface.c_str(), f, l);
          can_log.put(l.c_str(), l.size());
        }
        continue;
      }
      if (s == hal::Status::kInvalid) {
        ++n.tx_invalid;
        continue;
      }
      // kBusy (ENOBUFS/EAGAIN) or kIoError (down): keep it, retry after the next frame.
      if (s == hal::Status::kBusy) ++n.tx_busy;
      else ++n.tx_down;
      queue(f);
      break;
    }
  }

  /// The flow line, before the frame is processed; a failed read → NO_INPUT for this frame.
  void read_flow() {
    probe->set_flow(flow.read());
    if (flow.failing() != flow_failing) {
      flow_failing = flow.failing();
      if (!o.quiet) {
        fw::Line<160> l;
        l.str(kMe).str(": flow line ").str(o.flow_arg.c_str());
        if (flow_failing) {
          l.str(": read failed (").str(std::strerror(flow_line.last_errno())).str("), flow NO_INPUT until it reads again");
        } else {
          l.str(": reads again");
        }
        l.ch('\n');
        std::fputs(l.c_str(), stderr);
      }
    }
  }

  void watch_bus() {
    if (!o.use_can) return;
    const hal::BusState s = bus.state();
    if (s != bus_state) {
      if (s == hal::BusState::kBusOff) ++n.bus_off_events;
      if (s == hal::BusState::kDown) ++n.down_events;
      if (s == hal::BusState::kErrorPassive) ++n.error_passive_events;
      if (!o.quiet) {
        fw::Line<96> l;
        l.str(kMe).str(": CAN ").str(o.can_iface.c_str()).str(": ").str(hal::to_string(bus_state)).str(" -> ")
            .str(hal::to_string(s)).ch('\n');
        std::fputs(l.c_str(), stderr);
      }
      bus_state = s;
    }
  }

  fw::ProbeSetup setup_for(const can::ProbeConfig& c) const {
    fw::ProbeSetup s;
    s.pipe.method = c.method;
    s.pipe.ref = c.ref;
    s.pipe.expected_mask = fw::kTable1[c.poll_variant - 1].mask();
    s.front.b_ref_nT = c.ref.btotal_nT;
    s.front.g_ref = c.ref.gtotal_g;
    s.node = static_cast<std::uint8_t>(o.node);
    s.frame_ns = o.slot_ns * fw::kTable1[c.poll_variant - 1].count;
    return s;
  }

  void build_probe() {
    if (probe) {
      probe->finish(*this);
      probe_tx_dropped_before += probe->tx_dropped();
      probe->~Probe();
    }
    probe = new (probe_storage) fw::Probe<Scalar>(kBoard.front, cal, calibrated, setup_for(cfg));
  }

  void build_sampler() {
    const fw::PollSequence& seq = fw::kTable1[cfg.poll_variant - 1];
    if (sim) sim->set_first_address(kBoard.front.mux_address[static_cast<std::size_t>(mwd::algo::index(seq.slot[0]))]);
    if (sampler) sampler->~Sampler();
    sampler = new (sampler_storage) fw::Sampler<8>(*badc, clock, kBoard.front, seq, o.slot_ns, ring);
    have_seq = false;
  }

  void commands() {
    if (!o.use_can) return;
    can::Frame f;
    for (int i = 0; i < 16 && bus.receive(f, 0) == hal::Status::kOk; ++i) {
      ++n.rx_frames;
      const can::CommandOutcome out = cmd.process(f, state, cfg, probe ? probe->survey_range() : can::SurveyRange{});
      if (!out.for_us) continue;
      ++n.commands;
      queue(out.ack);
      ++n.acks;
      if (!out.applied) {
        ++n.rejected;
        continue;
      }
      ++n.applied;
      const bool reprobe = out.config.method != cfg.method || out.config.ref.btotal_nT != cfg.ref.btotal_nT ||
                           out.config.ref.dip_deg != cfg.ref.dip_deg || out.config.ref.gtotal_g != cfg.ref.gtotal_g ||
                           out.config.poll_variant != cfg.poll_variant;
      const bool resample = out.config.poll_variant != cfg.poll_variant;
      cfg = out.config;
      state = cfg.mode;
      // (Configuration commands are only accepted while IDLE, so no frame is in flight here.)
      if (resample) build_sampler();
      if (reprobe) build_probe();
      // Rates (SET_RATES, SET_RAW_DIAG) apply in any state; a rebuilt Probe gets them too.
      if (reprobe || !(probe->rates() == cfg.rates)) probe->set_rates(cfg.rates);
      if (out.survey_requested) static_cast<void>(probe->request_survey(out.survey_number));
    }
  }

  void loop() {
    const std::int64_t t_start = clock.now_ns();
    std::uint64_t frames = 0;
    fw::RawFrame raw;
    g_loop_armed.store(true);
    while (!g_stop.load(std::memory_order_relaxed) && (o.frames == 0 || frames < o.frames)) {
      sampler->run_frame();
      ++frames;
      while (ring.pop(raw)) {
        if (have_seq && raw.seq != next_seq) n.lost_by_seq += raw.seq - next_seq;
        next_seq = raw.seq + 1;
        have_seq = true;
        if (state == can::ProbeState::kSampling) {
          if (flow.present()) read_flow();
          probe->process(raw, sampler->counters(), *this);
        } else {
          ++n.idle_frames;
        }
      }
      watch_bus();
      pump();
      commands();
      pump();
      if (frames == 200) {
        g_loop_armed.store(false);
        rss_warm_kb = rss_kb();  // after the warm-up: the soak compares the end with this
        g_loop_armed.store(true);
      }
    }
    g_loop_armed.store(false);
    probe->finish(*this);
    pump();
    rss_end_kb = rss_kb();
    (void)t_start;
  }

  int setup() {
    cmd = can::CommandProcessor(static_cast<std::uint8_t>(o.node));
    cfg.poll_variant = static_cast<std::uint8_t>(o.variant);
    cfg.method = o.method;
    cfg.ref.btotal_nT = o.btotal_nT;
    cfg.ref.dip_deg = o.dip_deg;
    cfg.ref.gtotal_g = o.gtotal_g;
    cfg.mode = can::ProbeState::kSampling;
    // Calibration.
    if (!o.calib_blob.empty()) {
      static std::uint8_t blob[4096];
      FILE* f = std::fopen(o.calib_blob.c_str(), "rb");
      if (!f) return fail("cannot open --calib-blob " + o.calib_blob);
      const std::size_t len = std::fread(blob, 1, sizeof blob, f);
      std::fclose(f);
      mwd::algo::CalibrationIssue issue;
      const fw::BlobStatus st = fw::deserialize_calibration<Scalar>(blob, len, cal, &issue);
      if (st != fw::BlobStatus::kOk) {
        char what[128] = "";
        if (st == fw::BlobStatus::kBadValue) fw::format_issue(issue, what, sizeof what);
        return fail(std::string("calibration blob refused: ") + fw::to_string(st) + (what[0] ? std::string(" (") + what + ")" : ""));
      }
      calibrated = true;
    } else if (o.adc == "sim") {
      calibrated = fw::deserialize_calibration<Scalar>(tbl::kCalibBlob, sizeof tbl::kCalibBlob, cal) == fw::BlobStatus::kOk;
      if (!calibrated) cal = mwd::algo::Calibration<Scalar>::identity();
    } else {
      std::fprintf(stderr, "%s: warning: no --calib-blob, running UNCALIBRATED (frames flagged)\n", kMe);
    }
    // GPIO.
    lx::ProbeLineOffsets off;
    off.a0 = kBoard.line_a0;
    off.a1 = kBoard.line_a1;
    off.a2 = kBoard.line_a2;
    off.power = kBoard.line_power;
    off.data_ready = kBoard.line_data_ready;
    off.power_active_low = kBoard.power_active_low;
    if (o.use_gpio) {
      if (gpio.open(o.gpiochip, off, "mwd-probe") != hal::Status::kOk)
        return fail("GPIO: " + gpio.last_error());
      if (gpio.power().set(true) != hal::Status::kOk) return fail("GPIO: cannot switch the sensor power on");
    }
    if (!o.flow_arg.empty()) {
      if (flow_chip.open(o.flow.chip) != hal::Status::kOk) return fail("--flow-line " + o.flow_arg + ": " + flow_chip.last_error());
      const hal::Status fs = flow_line.request(flow_chip, o.flow.offset, "mwd-probe-flow", o.flow.active_low);
      if (fs != hal::Status::kOk)
        return fail("--flow-line " + o.flow_arg + ": " + flow_line.last_error() +
                    (fs == hal::Status::kBusy ? " (held by another consumer, or one of the probe's own lines on that chip)"
                                              : ""));
      flow.attach(&flow_line);
    }
    if (!o.mux_readback.empty()) {
      const unsigned lines[3] = {kBoard.line_a0, kBoard.line_a1, kBoard.line_a2};
      for (int b = 0; b < 3; ++b) {
        const std::string p = o.mux_readback + "/sim_gpio" + std::to_string(lines[b]) + "/value";
        rb_fd[b] = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
        if (rb_fd[b] < 0) return fail("--mux-readback: cannot open " + p + ": " + std::strerror(errno));
      }
    }
    // ADC.
    hal::Adc* inner = nullptr;
    if (o.adc == "sim") {
      sim = new (sim_storage) mwd::probe_linux::LoopTableAdc(tbl::kCodes, tbl::kFrames, kBoard.front.code_max, 0);
      inner = sim;
    } else {
      lx::SpidevConfig sc;
      sc.path = o.spidev;
      sc.speed_hz = o.spi_hz;
      if (spi.open(sc) != hal::Status::kOk) return fail("SPI: " + spi.last_error());
      ad = new (ad_storage) lx::Ad7689(spi, clock, lx::Ad7689Config{}, nullptr, o.use_gpio ? &gpio.data_ready() : nullptr);
      const hal::Status s = ad->init();
      if (s != hal::Status::kOk) return fail(std::string("AD7689 init: ") + hal::to_string(s));
      inner = ad;
    }
    badc = new (badc_storage) mwd::probe_linux::BoardAdc(*inner, o.use_gpio ? &gpio.mux() : nullptr,
                                                         o.drdy ? &gpio.data_ready() : nullptr,
                                                         o.drdy_timeout_ns > 0 ? o.drdy_timeout_ns : 3 * o.slot_ns);
    if (rb_fd[0] >= 0) badc->set_readback(rb_fd);
    // CAN: receive only MWD_Command frames addressed to this node.
    if (o.use_can) {
      lx::SocketCanConfig cc;
      cc.iface = o.can_iface;
      cc.filters[0].id = can::kIdBase | static_cast<std::uint32_t>(can::def(can::Msg::kCommand).function) << 4 |
                         static_cast<std::uint32_t>(o.node);
      cc.filters[0].mask = 0x1FFFFFFFu;
      cc.filters[0].extended = true;
      cc.n_filters = 1;
      cc.sndbuf_bytes = o.sndbuf;
      if (bus.open(cc) != hal::Status::kOk) return fail("CAN: " + bus.last_error());
      bus_state = bus.state();
    }
    if (!o.can_log.empty() && !can_log.open(o.can_log)) return fail("cannot write --can-log " + o.can_log);
    if (!o.frames_out.empty()) {
      if (!frames_out.open(o.frames_out)) return fail("cannot write --frames-out " + o.frames_out);
      frames_out.put(fw::kFramesCsvHeader, std::strlen(fw::kFramesCsvHeader));
    }
    build_sampler();
    build_probe();
    return 0;
  }

  int fail(const std::string& why) {
    std::fprintf(stderr, "%s: %s\n", kMe, why.c_str());
    return 2;
  }

  void report() {
    const fw::SamplerCounters& s = sampler->counters();
    const std::uint64_t tx_dropped = n.tx_dropped_app + probe_tx_dropped_before + probe->tx_dropped();
    std::printf("%s: frames=%llu frames_out=%llu lost_by_seq=%llu late=%llu dropped_conversions=%llu overruns=%llu "
                "resyncs=%llu clock_jumps=%llu idle_frames=%llu\n",
                kMe, static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(n.frames_out),
                static_cast<unsigned long long>(n.lost_by_seq), static_cast<unsigned long long>(s.late),
                static_cast<unsigned long long>(s.dropped), static_cast<unsigned long long>(s.overruns),
                static_cast<unsigned long long>(s.resyncs), static_cast<unsigned long long>(s.clock_jumps),
                static_cast<unsigned long long>(n.idle_frames));
    std::printf("%s: can=%s tx_sent=%llu tx_busy=%llu tx_down=%llu tx_dropped=%llu tx_queue_max=%llu "
                "bus_off_events=%llu down_events=%llu error_passive_events=%llu error_frames=%llu reopens=%llu\n",
                kMe, o.use_can ? o.can_iface.c_str() : "-", static_cast<unsigned long long>(n.tx_sent),
                static_cast<unsigned long long>(n.tx_busy), static_cast<unsigned long long>(n.tx_down),
                static_cast<unsigned long long>(tx_dropped), static_cast<unsigned long long>(n.max_queue),
                static_cast<unsigned long long>(n.bus_off_events), static_cast<unsigned long long>(n.down_events),
                static_cast<unsigned long long>(n.error_passive_events),
                static_cast<unsigned long long>(bus.error_frames()), static_cast<unsigned long long>(bus.reopens()));
    std::printf("%s: rx_frames=%llu commands=%llu acks=%llu applied=%llu rejected=%llu rx_crc_errors=%u state=%s "
                "method=%s variant=%u\n",
                kMe, static_cast<unsigned long long>(n.rx_frames), static_cast<unsigned long long>(n.commands),
                static_cast<unsigned long long>(n.acks), static_cast<unsigned long long>(n.applied),
                static_cast<unsigned long long>(n.rejected), cmd.rx_crc_errors(),
                state == can::ProbeState::kSampling ? "SAMPLING" : "IDLE", fw::to_string(cfg.method).data(),
                cfg.poll_variant);
    std::printf("%s: flow=%s flow_line=%s flow_reads=%llu flow_on_reads=%llu flow_off_reads=%llu "
                "flow_read_errors=%llu surveys=%llu\n",
                kMe, mwd::probe_linux::flow_name(flow.last()), o.flow_arg.empty() ? "-" : o.flow_arg.c_str(),
                static_cast<unsigned long long>(flow.reads()), static_cast<unsigned long long>(flow.on_reads()),
                static_cast<unsigned long long>(flow.off_reads()), static_cast<unsigned long long>(flow.read_errors()),
                static_cast<unsigned long long>(n.surveys));
    if (badc) {
      std::printf("%s: drdy_edges=%llu drdy_stale=%llu drdy_timeouts=%llu mux_readbacks=%llu mux_mismatches=%llu "
                  "mux_readback_errors=%llu mux_errors=%llu mux_trace=",
                  kMe, static_cast<unsigned long long>(badc->edges()), static_cast<unsigned long long>(badc->edges_stale()),
                  static_cast<unsigned long long>(badc->edge_timeouts()),
                  static_cast<unsigned long long>(badc->readbacks()),
                  static_cast<unsigned long long>(badc->readback_mismatches()),
                  static_cast<unsigned long long>(badc->readback_errors()),
                  static_cast<unsigned long long>(badc->mux_errors()));
      for (std::size_t i = 0; i < badc->trace_len(); ++i) std::printf("%s%u", i ? "," : "", badc->trace()[i]);
      std::printf("\n");
    }
    std::printf("%s: realtime=%s heap_allocs_in_loop=%llu rss_kb_warm=%lld rss_kb_end=%lld\n", kMe,
                o.rt_prio == 0 ? "off" : (rt.status == hal::Status::kOk ? "fifo+mlock" : "fallback"),
                static_cast<unsigned long long>(g_loop_allocs.load()), static_cast<long long>(rss_warm_kb),
                static_cast<long long>(rss_end_kb));
    std::fflush(stdout);
    const bool clean = n.lost_by_seq == 0 && s.dropped == 0 && s.overruns == 0;
    exit_code = clean ? 0 : 1;
  }
};

App g_app;

void sampling_thread() {
  App& a = g_app;
  a.clock.set_wake_early_ns(a.o.wake_early_ns);
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);  // 1 ns timer slack for this thread
  if (a.o.rt_prio > 0) {
    a.rt = lx::make_realtime(a.o.rt_prio);
    if (a.rt.status != hal::Status::kOk)
      std::fprintf(stderr, "%s: warning: real-time sampling not available, running without it: %s\n", kMe,
                   a.rt.warning.c_str());
  }
  a.loop();
  pthread_kill(g_main_thread, SIGUSR1);  // wake the main thread (finished by --frames)
}

}  // namespace

int main(int argc, char** argv) {
  const int pr = parse(argc, argv, g_app.o);
  if (pr >= 0) return pr;
  // SIGTERM/SIGINT/SIGUSR1 are taken by sigwait in this thread only; SIGPIPE is ignored.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  g_main_thread = pthread_self();
  if (const int rc = g_app.setup()) return rc;
  if (!g_app.o.quiet)
    std::fprintf(stderr, "%s: board %s, adc %s, can %s, gpio %s, flow %s, slot %lld us, variant %d, method %s, %s\n",
                 kMe, kBoard.front.name, g_app.o.adc.c_str(), g_app.o.use_can ? g_app.o.can_iface.c_str() : "off",
                 g_app.o.use_gpio ? g_app.o.gpiochip.c_str() : "off",
                 g_app.o.flow_arg.empty() ? "none" : g_app.o.flow_arg.c_str(), static_cast<long long>(g_app.o.slot_ns / 1000),
                 g_app.o.variant, fw::to_string(g_app.o.method).data(),
                 g_app.calibrated ? "calibrated" : "UNCALIBRATED");
  std::thread t(sampling_thread);
  int sig = 0;
  sigwait(&set, &sig);
  g_stop.store(true);
  t.join();
  g_app.report();
  g_app.can_log.close();
  g_app.frames_out.close();
  if (g_app.o.use_gpio) (void)g_app.gpio.power().set(false);
  return g_app.exit_code;
}
