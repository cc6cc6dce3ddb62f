// The probe firmware on a Cortex-M image (boards/cortex-m4f, boards/cortex-m0), run under QEMU.
//
// The firmware's Sampler runs from the SysTick interrupt (a 50 µs tick; on the tick nearest each
// slot's deadline it converts that slot, and a completed frame goes into a 2-frame ring) with a
// simulated ADC: a table of codes in flash (code_table.hpp, made by the host simulator). The loop
// takes the frames from the ring (sleeping in WFI while it is empty), so a frame's work overlaps
// the next frame's conversions instead of delaying them. Behind it the Probe (front end, pipeline, CAN
// telemetry) in the board's scalar. For each method of kMethods the whole table is run once and
// written over semihosting to the host's working directory:
//     frames_<method>.csv  the frames CSV (README format)
//     can_<method>.log     the CAN frames, candump -L
//     raw_<method>.csv     the raw frames the probe processed (fw/raw_log.hpp), for the host
// and one console line per method:
//     insns_per_frame <core> <method> <N>   (QEMU -icount shift=0: one instruction per ns)
//     result_hash <core> <method> <hex>     (FNV-1a over every result's bits)
// and at boot, on armv6-m (fixed point with the Thumb-1 kernels of fixed.hpp):
//     fixed_selftest <core> pairs <N> add_fast <A> mul_fast <M> mismatches <K>
// The instructions per frame are the SysTick counts spent in Probe::process for one frame up to
// its result (front end, correction, solution, QC), converted with the instructions per count
// measured at boot on a loop of known length; the rest of the call (the directional module, the
// CAN packing and queueing) is
//     insns_per_frame_telemetry <core> <method> <N>
// and the whole frame, both together, mean and longest frame:
//     insns_per_frame_total <core> <method> mean <N> max <M>
// What the probe does only for the tests and the logs is left out of all three (Probe's untimed
// windows, Captured::untimed_begin/end: the result's capture, the result hash, the simulated bus
// that takes the queued CAN frames), and output formatting (semihosting) too.
//
// Deadline and watchdog (docs/mcu-watchdog.md): a frame's work (Probe::process and its output)
// must be done within one frame period of the frame's last conversion, else it counts as an
// overrun (Sampler::count_deadline_miss) and the next frame the loop takes carries OVERRUN; per method
//     deadline <core> <method> budget_us <B> worst_us <W> misses <M>
// The loop kicks the board's watchdog (hal/cortex_m/watchdog.hpp) once per completed frame; an
// expiry records the cause in .noinit, prints `WATCHDOG <core> frame=<n> pc=0x<stacked pc>` and
// resets the core; every boot first prints `reset_cause <core> power_on` or `reset_cause <core>
// watchdog frame=<n> pc=0x<pc> resets <k>` (k also goes out as MWD_Health's ResetCount); a second
// expiry after a watchdog reset ends the run with exit status 3. At the end: `watchdog <core> timeout_us <T> max_kick_gap_us <G>`.
// Fault injection, words of the command line: slow=N (frame N's work busy-waits kSlowUs more:
// a missed deadline) and hang=N (frame N's work never returns: the watchdog). Also frames=N (the
// first N frames of the table) and quiet (no per-frame text output: timing at a realistic clock).
#include <cstdint>
#include <limits>
#include <new>

// Size, not speed, for what is not a frame's measured work (the M4F builds at -O3; the M0 at -Os
// anyway, so this is for the M4F only). First, at the build's level: the board, the front end,
// the pipeline (correction, solution, QC), the sampler and its clock, ADC and ring (the SysTick
// interrupt). Then, under `optimize("Os")`: the directional module, the CAN packers and schedule,
// fw::Probe's own glue (process, emit, finish), the calibration blob's reader, text output, and
// this file's test harness (from here to its end). GCC does not inline a function that has its own
// optimize attribute into one that has other options, nor a large -O3 function into an -Os one, so
// the pipeline's code stays as it was, out of line. Without this the M4F image, with the
// directional module, was 152 448 B of its 128 KiB (docs/directional-mcu.md). The bits do not
// change: integer arithmetic, and float without contraction (-ffp-contract=off holds under the
// pragma; the images are compared with the host bit for bit).
#include "mwd/board/mcu_board.hpp"
#include "mwd/algo/calibration.hpp"
#include "mwd/fw/board.hpp"
#include "mwd/fw/front_end.hpp"
#include "mwd/fw/pipeline.hpp"
#include "mwd/fw/ring_buffer.hpp"
#include "mwd/fw/sampler.hpp"
#include "mwd/hal/cortex_m/systick_clock.hpp"
#include "mwd/hal/cortex_m/watchdog.hpp"
#include "mwd/hal/sim/table_adc.hpp"
#if defined(__OPTIMIZE__) && !defined(__OPTIMIZE_SIZE__)
#pragma GCC optimize("Os")
#endif
#include "code_table.hpp"
#include "table_setup.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/fw/can/schedule.hpp"
#include "mwd/fw/can/telemetry.hpp"
#include "mwd/fw/directional.hpp"
#include "mwd/fw/probe.hpp"
#include "mwd/fw/raw_log.hpp"
#include "mwd/hal/cortex_m/semihost.hpp"

extern "C" std::uint32_t __stack_bottom[], __stack_top[];

namespace {

namespace bd = mwd::board::mcu;
namespace fw = mwd::fw;
namespace sh = mwd::hal::cortex_m::semihost;
namespace wdt = mwd::hal::cortex_m::watchdog;
using Scalar = bd::Scalar;

constexpr fw::Method kDefaultMethods[] = {fw::Method::kNone, fw::Method::kSeed, fw::Method::kAuto};

/// An object in .bss, constructed at boot (construct()). A semihosting File starts with fd −1, so
/// as a plain global it is initialised data, its buffer included: 268 B of flash each, 1 072 B
/// for the four. Their buffers are 64 B (one SYS_WRITE each; a line may take two or three): the
/// output is the same, and 256 B each was 768 B of the M0's 16 KiB of RAM.
template <class T>
class BssObject {
 public:
  void construct() { new (raw_) T(); }
  T* operator->() { return std::launder(reinterpret_cast<T*>(raw_)); }

 private:
  alignas(T) unsigned char raw_[sizeof(T)];
};
BssObject<sh::File<64>> g_console, g_frames, g_can, g_raw;

void say(const char* s) {
  g_console->put(s);
  g_console->flush();
}

/// The harness's text lines: one size, so that the image holds one copy of fw::Line's code (each
/// size is a template instance of its own; the watchdog's handler keeps a small one, for its stack).
using TextLine = fw::Line<400>;

/// fw::Probe on this board: the survey records it keeps (REQUEST_SURVEY), its longest stick-slip
/// window in dynamics periods, its longest toolface smoothing window in frames and its CAN
/// transmit queue (boards/<core>: RAM only, no result changes).
using ImageProbe =
    fw::Probe<Scalar, bd::kSurveysKept, bd::kWindowPeriods, bd::kSmoothFrames, bd::kTxQueueFrames>;
// The table's setup (table_setup.hpp) leaves the directional settings at their defaults, whose
// stick-slip window and smoothing window must fit the board's (else validate_setup refuses them).
static_assert(fw::DirectionalConfig{}.ss_window_s / fw::DirectionalConfig{}.dynamics_period_s <=
                  static_cast<double>(bd::kWindowPeriods),
              "the default stick-slip window is longer than this board keeps");
static_assert(fw::DirectionalConfig{}.vib_smooth_frames <= bd::kSmoothFrames,
              "the default toolface smoothing window is longer than this board keeps");

/// What one Probe::process call released, kept until the measurement window is closed.
struct Captured {
  // One result releases at most 17 CAN frames: 9 of the schedule (fast toolface, 3 stream, 2
  // health, 3 raw), 2 of a dynamics period's end and 6 of a survey record.
  static constexpr std::size_t kMaxFrames = 4, kMaxCan = 24;
  fw::FrameResult frames[kMaxFrames];
  mwd::fw::can::Frame can_frames[kMaxCan];
  std::int64_t can_t_ns[kMaxCan];
  std::size_t nframes = 0, ncan = 0, lost = 0;
  /// The clock, and its count when the first result of a process() call came out (before the
  /// CAN packing of that result): splits the work into processing and telemetry.
  const mwd::hal::cortex_m::SysTickClock* clock = nullptr;
  std::uint64_t first_result_counts = 0;
  /// The counts of this process() call spent in what the probe does only for the tests and the
  /// logs (Probe::untimed: this sink, the result hash, the simulated bus), left out of the frame.
  std::uint64_t untimed_counts = 0, untimed_from = 0;

  void untimed_begin() { untimed_from = clock->counts(); }
  void untimed_end() { untimed_counts += clock->counts() - untimed_from; }
  void frame(const fw::FrameResult& r) {
    if (nframes == 0) first_result_counts = untimed_from;  // where the sink's untimed window began
    if (nframes < kMaxFrames) frames[nframes++] = r;
    else ++lost;
  }
  // Surveys and dynamics leave through their CAN frames (the CAN log).
  void survey(const fw::SurveyRecord& /*s*/) {}
  void dynamics(const fw::DynamicsRecord& /*d*/) {}
  void can(std::int64_t t_ns, const mwd::fw::can::Frame& f) {
    if (ncan < kMaxCan) {
      can_t_ns[ncan] = t_ns;
      can_frames[ncan++] = f;
    } else {
      ++lost;
    }
  }
  void write_out() {
    TextLine l;
    for (std::size_t i = 0; i < nframes; ++i) {
      l.clear();
      fw::format_frame_row(frames[i], l);
      g_frames->put(l.c_str(), l.size());
    }
    for (std::size_t i = 0; i < ncan; ++i) {
      l.clear();
      fw::format_candump(can_t_ns[i], "can0", can_frames[i], l);
      g_can->put(l.c_str(), l.size());
    }
    nframes = ncan = 0;
  }
  void discard() { nframes = ncan = 0; }
};

/// Instructions per SysTick count ×1024, from a loop of known length (2 instructions per pass).
std::uint32_t calibrate(mwd::hal::cortex_m::SysTickClock& clk, std::uint64_t& counts_out) {
  constexpr std::uint32_t kPasses = 1000000;
  const std::uint64_t c0 = clk.counts();
  std::uint32_t n = kPasses;
  __asm__ volatile(
      ".syntax unified\n"
      "1: subs %0, #1\n\t"
      "bne 1b\n"
#if __ARM_ARCH_ISA_THUMB == 1
      ".syntax divided\n"  // GCC's own Thumb-1 output is in divided syntax
#endif
      : "+l"(n)
      :
      : "cc");
  const std::uint64_t c1 = clk.counts();
  counts_out = c1 - c0;
  const std::uint64_t d = counts_out == 0 ? 1 : counts_out;
  return static_cast<std::uint32_t>((2ull * kPasses * 1024ull + d / 2) / d);
}

std::uint32_t g_frames_to_run = mwd::app::table::kFrames;
/// quiet: no per-frame text output (the frames CSV, CAN log and raw log keep their headers only),
/// for timing runs at a realistic clock (-icount shift=6): a probe formats no text.
bool g_quiet = false;
/// tickwrap: the sampler's clock starts kTickWrapLead ticks before its 32-bit tick count wraps
/// (as after 59.65 h of running at 50 µs ticks), so that the run crosses the wrap.
constexpr std::uint32_t kTickWrapLead = 20000;
std::uint64_t g_first_tick = 0;

// --- deadline, watchdog, fault injection ---
constexpr std::uint32_t kNoFrame = 0xFFFFFFFFu;
/// Watchdog timeout: 8 frame periods of the table (8 ms). A normal run's longest gap between kicks
/// is one frame period by SysTick, which QEMU's watchdog clock sees as about two (it runs ahead of
/// SysTick while the core sleeps in WFI, docs/mcu-watchdog.md); the `watchdog` line prints it.
constexpr std::uint32_t kWatchdogTimeoutUs = 64000;
/// slow=N: extra busy-wait in frame N's work, 1.5 frame periods: past the one-frame deadline
/// whatever the processing took, well inside the watchdog timeout.
constexpr std::uint32_t kSlowUs = 12000;
constexpr std::uint32_t kResetWatchdog = 0x57444F47u;  // "WDOG"
constexpr std::uint32_t kWatchdogAgainExitStatus = 3;
std::uint32_t g_slow_frame = kNoFrame, g_hang_frame = kNoFrame;
volatile std::uint32_t g_wdt_frame = 0;  // the frame the loop is working on
std::uint32_t g_max_kick_gap_us = 0;
/// The cause of the last reset, kept across a reset (.noinit: not zeroed by the startup code).
/// Written by Watchdog_Handler, read and consumed at boot (mwd_firmware_main: the `reset_cause`
/// line, the CAN Health message's ResetCount). Valid only with magic and check both right, so that
/// the RAM's contents at power-on are not taken for a record.
struct ResetRecord {
  std::uint32_t magic, check, frame, pc, count;
};
__attribute__((section(".noinit"))) volatile ResetRecord g_reset_record;
std::uint32_t g_resets = 0;  ///< watchdog resets since power-on (the Health message's ResetCount)
bool g_after_watchdog = false;  ///< this boot follows a watchdog reset (read_reset_record)

/// Reads and consumes the reset record: true after a watchdog reset (frame and pc of the hang).
bool read_reset_record(std::uint32_t& frame, std::uint32_t& pc) {
  const bool wd = g_reset_record.magic == kResetWatchdog && g_reset_record.check == ~kResetWatchdog;
  if (wd) {
    frame = g_reset_record.frame;
    pc = g_reset_record.pc;
    g_resets = g_reset_record.count;
  } else {
    g_reset_record.count = 0;  // power-on: the RAM held anything
  }
  g_reset_record.magic = 0;  // consumed: the next reset must write its own
  g_reset_record.check = 0;
  return wd;
}
alignas(8) unsigned char g_probe_storage[sizeof(ImageProbe)];
// --- interrupt-driven sampling ---
/// Frames the ring holds. The sampler converts on the SysTick interrupt while the loop processes,
/// so a frame's work may take up to three frame periods before a frame is lost (frame n is out of
/// the ring while it is worked on; n+1 and n+2 wait; n+3 finds it full): a cold start of `auto`
/// (~270 k instructions on the M0, 17 ms at 16 MHz against 8 ms frames) fits. (4 would not fit the
/// M0's 16 KiB beside its stack.)
constexpr std::size_t kRing = 2;
using IsrSampler = fw::Sampler<kRing>;
fw::RingBuffer<fw::RawFrame, kRing> g_ring;  // pushed by the interrupt, popped by the loop
/// The sampler the SysTick interrupt runs (null: none), the frames it still converts and the tick
/// at which its next slot is due.
IsrSampler* volatile g_isr_sampler = nullptr;
volatile std::uint32_t g_isr_frames_left = 0;
volatile std::uint32_t g_due_tick = 0;

/// The slot's tick: the one nearest its deadline. A deadline one slot after the last is that
/// many ticks after it (a slot is a whole number of ticks on both boards: 1 ms = 20 ticks); any
/// other (the start, a resync) takes the divisions (64-bit library calls on the M0, ~600
/// instructions: not on every slot, in the interrupt).
std::int64_t g_last_deadline_ns = -1;
std::uint32_t due_tick(std::int64_t deadline_ns, std::int64_t slot_ns) {
  constexpr std::int64_t kTickNs = static_cast<std::int64_t>(std::uint64_t{bd::kTickCounts} * bd::kNsNum / bd::kNsDen);
  const std::int64_t last = g_last_deadline_ns;
  g_last_deadline_ns = deadline_ns;
  if (last >= 0 && deadline_ns - last == slot_ns && slot_ns % kTickNs == 0)
    return g_due_tick + static_cast<std::uint32_t>(slot_ns / kTickNs);
  const std::uint64_t c = static_cast<std::uint64_t>(deadline_ns < 0 ? 0 : deadline_ns) * bd::kNsDen / bd::kNsNum;
  return static_cast<std::uint32_t>((c + bd::kTickCounts / 2u) / bd::kTickCounts);
}

/// Interrupts off around the loop's side of what the interrupt writes (one core: that is enough).
struct IrqMask {
  std::uint32_t primask;
  IrqMask() {
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
  }
  ~IrqMask() { __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory"); }
  IrqMask(const IrqMask&) = delete;
  IrqMask& operator=(const IrqMask&) = delete;
};

}  // namespace

/// Called by SysTick_Handler (hal/cortex_m startup.cpp) after it counts the tick: the sampler's
/// slot when it is due (a compare on the other ticks).
extern "C" __attribute__((optimize("Os"))) void mwd_systick_hook() {
  IsrSampler* s = g_isr_sampler;
  // Not due yet (compared across the 32-bit tick count's wrap).
  if (s == nullptr || static_cast<std::int32_t>(mwd::hal::cortex_m::g_systick_ticks - g_due_tick) < 0) return;
  constexpr std::int64_t kLeadNs =
      static_cast<std::int64_t>(static_cast<std::uint64_t>(bd::kTickCounts) * bd::kNsNum / bd::kNsDen / 2u);
  if (s->poll(kLeadNs)) {
    if (--g_isr_frames_left == 0) {
      g_isr_sampler = nullptr;
      return;
    }
  }
  g_due_tick = due_tick(s->deadline_ns(), s->slot_ns());
}

namespace {

/// hang=N: never returns (its own function, so that the watchdog's stacked pc names it).
extern "C" [[noreturn]] __attribute__((noinline)) void mwd_inject_hang() {
  for (;;) __asm__ volatile("");
}

/// slow=N / hang=N in frame n's work; out of line, so that the loop's code stays as it was.
__attribute__((noinline, cold)) void inject_fault(std::uint32_t n, mwd::hal::cortex_m::SysTickClock& clk) {
  if (n == g_hang_frame) mwd_inject_hang();
  const std::int64_t until = clk.now_ns() + std::int64_t{kSlowUs} * 1000;
  while (clk.now_ns() < until) {
  }
}

/// `key=N` (decimal, N < 100000): true and v = N, or v = kNoFrame if N is malformed; false if the
/// word is not key=….
bool word_value(const char* w, std::size_t len, const char* key, std::size_t klen, std::uint32_t& v) {
  // (no string_view::substr: its range check would link abort() and, through it, malloc)
  if (len <= klen || __builtin_memcmp(w, key, klen) != 0) return false;
  v = 0;
  for (std::size_t i = klen; i < len; ++i) {
    const char c = w[i];
    v = (c >= '0' && c <= '9' && v < 100000u) ? v * 10u + static_cast<std::uint32_t>(c - '0') : kNoFrame;
  }
  return true;
}

// The stack: the worst path is the loop's frame under the tracker's (4.7 KiB on the M0). So the
// loop's function keeps only what the loop needs, and what comes before it (the calibration, the
// setup, the probe's construction, the command line, the output files) is in functions of its own
// (noinline) whose frames are gone when the loop runs (stack_budget.py; docs/directional-mcu.md).

/// The table's calibration blob read into `cal` (left as it is unless the blob is good): its status.
__attribute__((noinline)) fw::BlobStatus read_calibration(mwd::algo::Calibration<Scalar>& cal,
                                                          mwd::algo::CalibrationIssue* issue = nullptr) {
  return fw::deserialize_calibration<Scalar>(mwd::app::table::kCalibBlob, sizeof(mwd::app::table::kCalibBlob), cal,
                                             issue);
}

/// The probe for method m in g_probe_storage, and the table's frame period. The setup is the
/// table's (table_setup.hpp, the defaults otherwise) with a method this image has (the command
/// line refuses one it has not: fw::method_built), so it is not validated here: fw::validate's
/// checks and their texts would be 3 KiB of the M0's flash.
__attribute__((noinline)) ImageProbe* make_probe(fw::Method m, bool calibrated, std::int64_t& frame_ns) {
  fw::ProbeSetup setup = mwd::app::table::probe_setup(m);
  setup.resets = g_resets;
  frame_ns = setup.frame_ns;
  mwd::algo::Calibration<Scalar> cal = mwd::algo::Calibration<Scalar>::identity();
  if (calibrated) (void)read_calibration(cal);  // the boot's reading: kOk (mwd_firmware_main)
  return new (g_probe_storage) ImageProbe(bd::kBoard, cal, calibrated, setup);
}

/// Opens frames_<name>.csv, can_<name>.log and raw_<name>.csv on the host.
__attribute__((noinline)) bool open_outputs(const char* name) {
  TextLine path;
  path.str("frames_").str(name).str(".csv");
  bool ok = g_frames->open(path.c_str());
  path.clear();
  path.str("can_").str(name).str(".log");
  ok = g_can->open(path.c_str()) && ok;
  path.clear();
  path.str("raw_").str(name).str(".csv");
  ok = g_raw->open(path.c_str()) && ok;
  return ok;
}

/// The frames CSV's and the raw log's headers.
__attribute__((noinline)) void write_headers() {
  g_frames->put(fw::kFramesCsvHeader);
  TextLine l;
  fw::format_raw_header(l);
  g_raw->put(l.c_str(), l.size());
}

/// A frame's text output: its raw row, then what its processing released (outside the timed
/// work; not in quiet runs).
__attribute__((noinline)) void write_frame(const fw::RawFrame& raw, Captured& cap) {
  TextLine l;
  fw::format_raw_row(raw, l);
  g_raw->put(l.c_str(), l.size());
  cap.write_out();
}

/// What run_method measured of a method.
struct MethodStats {
  std::uint64_t counts = 0, tele_counts = 0, frames = 0;  ///< SysTick counts: processing, telemetry
  std::uint64_t max_total = 0;                            ///< the longest frame's whole work, counts
  std::int64_t frame_ns = 0, worst = 0;                  ///< the budget and the longest frame's work
  std::uint32_t misses = 0, first_miss = 0, last_miss = 0;
};

/// A method's summary lines (insns_per_frame, result_hash, frames, deadline; run_image.sh).
__attribute__((noinline)) void report_method(const char* name, const ImageProbe& probe, const IsrSampler& sampler,
                                             const Captured& cap, const MethodStats& st, std::uint32_t ipc_x1024) {
  const std::uint64_t insns = (st.counts * ipc_x1024 + 512u) / 1024u;
  const std::uint64_t tele = (st.tele_counts * ipc_x1024 + 512u) / 1024u;
  const std::uint64_t max_total = (st.max_total * ipc_x1024 + 512u) / 1024u;
  TextLine l;
  l.str("insns_per_frame ").str(bd::kCoreName).ch(' ').str(name).ch(' ').u64(st.frames ? insns / st.frames : 0).ch('\n');
  l.str("insns_per_frame_telemetry ").str(bd::kCoreName).ch(' ').str(name).ch(' ').u64(st.frames ? tele / st.frames : 0).ch('\n');
  l.str("insns_per_frame_total ").str(bd::kCoreName).ch(' ').str(name).str(" mean ");
  l.u64(st.frames ? (insns + tele) / st.frames : 0).str(" max ").u64(max_total).ch('\n');
  say(l.c_str());
  l.clear();
  l.str("result_hash ").str(bd::kCoreName).ch(' ').str(name).ch(' ').hex(probe.hash(), 16).ch('\n');
  l.str("frames ").str(bd::kCoreName).ch(' ').str(name).ch(' ').u64(probe.frames_out());
  l.str(" late ").u64(sampler.counters().late).str(" dropped ").u64(sampler.counters().dropped);
  l.str(" overruns ").u64(sampler.counters().overruns).str(" lost ").u64(cap.lost).ch('\n');
  say(l.c_str());
  l.clear();
  l.str("deadline ").str(bd::kCoreName).ch(' ').str(name).str(" budget_us ").u64(static_cast<std::uint64_t>(st.frame_ns / 1000));
  l.str(" worst_us ").u64(static_cast<std::uint64_t>(st.worst / 1000)).str(" misses ").u64(st.misses).ch('\n');
  if (st.misses > 0) {
    l.str("deadline_misses ").str(bd::kCoreName).ch(' ').str(name).str(" first_frame ").u64(st.first_miss);
    l.str(" last_frame ").u64(st.last_miss).ch('\n');
  }
  say(l.c_str());
}

__attribute__((noinline)) bool run_method(fw::Method m, bool calibrated, std::uint32_t ipc_x1024) {
  using namespace mwd::app;
  std::uint8_t mux_order[table::kOrderLen];
  for (std::size_t k = 0; k < table::kOrderLen; ++k) mux_order[k] = bd::kBoard.mux_address[table::kOrder[k]];
  mwd::hal::sim::TableAdc adc(table::kCodes, table::kConversions, mux_order, table::kOrderLen, bd::kBoard.code_max);
  mwd::hal::cortex_m::SysTickClock clk(bd::kTickCounts, bd::kNsNum, bd::kNsDen);
  clk.start(g_first_tick);
  IsrSampler sampler(adc, clk, bd::kBoard, table::poll_sequence(), table::kSlotNs, g_ring);

  MethodStats st;
  ImageProbe* const probe = make_probe(m, calibrated, st.frame_ns);

  const char* name = fw::to_string(m).data();
  if (!open_outputs(name)) {
    say("FATAL: cannot open output files on the host (semihosting target=native?)\n");
    probe->~Probe();
    return false;
  }
  write_headers();

  static Captured cap;  // static: keeps the main path's stack small (stack_budget.py)
  cap = Captured{};
  cap.clock = &clk;
  // The budget: one frame period from the frame's last conversion (ns on the SysTick clock).
  const std::int64_t budget = st.frame_ns;
  fw::RawFrame raw;
  // What the Probe sees of the sampler, as the host replay rebuilds it from the raw log: the
  // frames taken so far, and one overrun for each frame that carries OVERRUN.
  static fw::SamplerCounters seen;  // static: the main path's stack (stack_budget.py)
  seen = fw::SamplerCounters{};
  bool overrun_next = false;  // a missed deadline: the next frame carries OVERRUN
  g_ring = {};
  g_isr_frames_left = g_frames_to_run;
  g_due_tick = mwd::hal::cortex_m::g_systick_ticks;  // due at once (the count need not start at 0)
  g_last_deadline_ns = -1;
  g_isr_sampler = &sampler;  // from the next tick on, the interrupt converts the slots
  for (std::uint32_t n = 0; n < g_frames_to_run; ++n) {
    g_wdt_frame = n;
    bool got = false, sampling = true;
    while (!got && sampling) {
      {
        const IrqMask off;
        sampling = g_isr_sampler != nullptr;  // read first: a frame it pushes last is still seen
        got = g_ring.pop(raw);
      }
      if (!got && sampling) __asm__ volatile("wfi");  // woken by the next tick
    }
    if (!got) break;  // the sampler is done and a frame was lost to a full ring
    if (overrun_next) raw.flags |= mwd::algo::kFlagOverrun;
    overrun_next = false;
    ++seen.frames;
    if (raw.flags & mwd::algo::kFlagOverrun) ++seen.overruns;
    cap.untimed_counts = 0;
    const std::uint64_t c0 = clk.counts();
    probe->process(raw, seen, cap);
    const std::uint64_t c1 = clk.counts();
    if (n == g_slow_frame || n == g_hang_frame) inject_fault(n, clk);
    // The frame's whole work, less its untimed parts (Captured::untimed_begin): up to the first
    // result (the front end, correction, solution and QC) and after it (the directional module,
    // the CAN packing and queueing, and for a method with a lag any further result).
    const std::uint64_t split = cap.nframes > 0 ? cap.first_result_counts : c1;
    const std::uint64_t total = c1 - c0 - cap.untimed_counts;
    st.counts += split - c0;
    st.tele_counts += total - (split - c0);
    if (total > st.max_total) st.max_total = total;
    ++st.frames;
    if (g_quiet) {
      cap.discard();
    } else {
      write_frame(raw, cap);
    }
    // From the frame's last conversion (a frame with none converted is not timed).
    std::int64_t last = std::numeric_limits<std::int64_t>::min();
    for (std::size_t c = 0; c < mwd::algo::kNumChannels; ++c)
      if (((raw.present >> c) & 1u) && raw.t_ns[c] > last) last = raw.t_ns[c];
    const std::int64_t took = last == std::numeric_limits<std::int64_t>::min() ? 0 : clk.now_ns() - last;
    if (took > st.worst) st.worst = took;
    if (took > budget) {
      const IrqMask off;
      sampler.count_deadline_miss();
      overrun_next = true;
      if (st.misses == 0) st.first_miss = n;
      st.last_miss = n;
      ++st.misses;
    }
    const std::uint32_t gap = wdt::kick();
    if (gap > g_max_kick_gap_us) g_max_kick_gap_us = gap;
  }
  g_isr_sampler = nullptr;
  probe->finish(cap);
  if (g_quiet) cap.discard();
  cap.write_out();
  g_frames->close();
  g_can->close();
  g_raw->close();

  report_method(name, *probe, sampler, cap, st, ipc_x1024);
  // Clean: no overrun but the one slow=N asks for.
  const std::uint64_t expected_overruns = g_slow_frame != kNoFrame ? 1u : 0u;
  const bool clean = probe->frames_out() == g_frames_to_run && sampler.counters().dropped == 0 &&
                     sampler.counters().overruns == expected_overruns && cap.lost == 0 && g_frames->ok() &&
                     g_can->ok() && g_raw->ok();
  probe->~Probe();
  return clean;
}

}  // namespace

/// Fills the unused stack with a pattern, so that the high-water mark can be read at the end.
static __attribute__((noinline)) void paint_stack() {
  std::uint32_t here = 0;
  __asm__ volatile("mov %0, sp" : "=r"(here));
  for (std::uint32_t* p = __stack_bottom; reinterpret_cast<std::uintptr_t>(p) + 64u < here; ++p) *p = 0xA5A5A5A5u;
}

static std::uint32_t stack_high_water() {
  const std::uint32_t* p = __stack_bottom;
  while (p < __stack_top && *p == 0xA5A5A5A5u) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top) - reinterpret_cast<std::uintptr_t>(p));
}

#if defined(MWD_FIXED_THUMB1_ASM)
constexpr std::uint32_t kSelfTestPairs = 40000;
struct FixedSelfTest {
  std::uint32_t add_fast = 0, mul_fast = 0, mismatches = 0;
};
/// Operand pairs for the kernels: high words from the interesting classes (zero, ±small, at and
/// around ±2¹⁵ and ±2¹⁶ where the assembly's product range ends, large, the rails' words) and random low
/// words, from a fixed xorshift sequence.
__attribute__((noinline)) FixedSelfTest fixed_self_test(std::uint32_t pairs) {
  using mwd::algo::fixed::Q32;
  namespace fd = mwd::algo::fixed::detail;
  std::uint32_t x = 0x9E3779B9u;
  auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return x;
  };
  static constexpr std::uint32_t kHi[] = {0u,          0xFFFFFFFFu, 1u,          0xFFFFFFFEu, 0x7FFFu,     0xFFFF8000u,
                                          0x8000u,     0xFFFF7FFFu, 0x7FFFFFFFu, 0x80000000u, 0x7FFFFFFEu, 0x80000001u,
                                          0xFFFFu,     0xFFFF0000u, 0x40000000u, 0x10000u};
  auto operand = [&]() -> std::int64_t {
    const std::uint32_t r = next();
    std::uint32_t hi = 0;
    switch (r & 3u) {
      case 0: hi = kHi[(r >> 2) & 15u]; break;
      case 1: hi = (r >> 2) & 0xFFFFu; hi = (r & 0x80000000u) ? ~hi : hi; break;  // |v| < 2¹⁶
      case 2: hi = (r >> 2) & 0xFu; hi = (r & 0x80000000u) ? ~hi : hi; break;     // |v| < 16
      default: hi = next(); break;
    }
    std::uint32_t lo = next();
    if ((r & 0x70u) == 0) lo = (r & 0x80u) ? 0xFFFFFFFFu : ((r & 0x100u) ? 1u : 0u);  // rails' low words
    const std::uint64_t u = (static_cast<std::uint64_t>(hi) << 32) | lo;
    const auto v = static_cast<std::int64_t>(u);
    return v == std::numeric_limits<std::int64_t>::min() ? -Q32::kMaxRaw : v;  // never a raw value
  };
  // Edge pairs first: sums at INT64_MIN (the C++ gives the negative rail), next to the rails and
  // overflowing; products at the ends of the assembly's range (a1·b1 = 2³⁰, a1 = 2¹⁶).
  static constexpr std::uint64_t kEdges[][2] = {
      {0x8000000100000000u, 0xFFFFFFFF00000000u}, {0xFFFFFFFF00000000u, 0x8000000100000000u},
      {0x8000000100000001u, 0xFFFFFFFEFFFFFFFFu}, {0x7FFFFFFEFFFFFFFFu, 1u},
      {0x7FFFFFFE00000000u, 0x0000000100000000u}, {0x4000000000000000u, 0x4000000000000000u},
      {0x0000800000000000u, 0x0000800000000000u}, {0x00007FFFFFFFFFFFu, 0x0000800000000000u},
      {0x0000FFFFFFFFFFFFu, 0x00003FFFFFFFFFFFu}, {0x0001000000000000u, 0x0000000100000000u},
      {0xFFFF000000000000u, 0xFFFFC00000000001u}, {0xFFFF800000000000u, 0x0000800000000000u},
      // both below 1 in magnitude (the product's a0·b0-only path): the largest, a negative one,
      // and the rounding's half-way point
      {0x00000000FFFFFFFFu, 0x00000000FFFFFFFFu}, {0xFFFFFFFF00000001u, 0x00000000FFFFFFFFu},
      {0x0000000080000000u, 0x0000000000000001u}, {0xFFFFFFFF80000000u, 0xFFFFFFFF80000000u}};
  FixedSelfTest t;
  for (const auto& e : kEdges) {
    const auto a = static_cast<std::int64_t>(e[0]), b = static_cast<std::int64_t>(e[1]);
    if (fd::add_raw_thumb1(a, b) != Q32::add_raw_c(a, b)) ++t.mismatches;
    if (fd::mul_raw_thumb1(a, b) != Q32::mul_raw_c(a, b)) ++t.mismatches;
  }
  for (std::uint32_t i = 0; i < pairs; ++i) {
    const std::int64_t a = operand(), b = operand();
    if (fd::add_thumb1_fits(a, b)) ++t.add_fast;
    if (fd::add_raw_thumb1(a, b) != Q32::add_raw_c(a, b)) ++t.mismatches;
    const auto a0 = static_cast<std::uint32_t>(a), b1 = static_cast<std::uint32_t>(static_cast<std::uint64_t>(b) >> 32);
    if (fd::mul32x32(a0, b1) != fd::mul32x32_c(a0, b1)) ++t.mismatches;
    // The whole assembly product, its way out to mul_raw_c included; mul_fast counts the pairs
    // it takes itself.
    if (fd::mul_thumb1_fits(a, b)) ++t.mul_fast;
    if (fd::mul_raw_thumb1(a, b) != Q32::mul_raw_c(a, b)) ++t.mismatches;
  }
  // Operands below 1 in magnitude (the usual case in the tracker): the product's a0·b0-only path.
  for (std::uint32_t i = 0; i < pairs / 4; ++i) {
    const std::uint32_t r = next();
    const auto a = static_cast<std::int64_t>((r & 1u) ? 0xFFFFFFFF00000000u | next() : next());
    const auto b = static_cast<std::int64_t>((r & 2u) ? 0xFFFFFFFF00000000u | next() : next());
    if (fd::mul_raw_thumb1(a, b) != Q32::mul_raw_c(a, b)) ++t.mismatches;
  }
  return t;
}
#endif

namespace {

/// The boot's first line: `reset_cause <core> power_on`, or the watchdog's record.
__attribute__((noinline)) void report_reset_cause() {
  std::uint32_t wd_frame = 0, wd_pc = 0;
  const bool after_watchdog = read_reset_record(wd_frame, wd_pc);
  g_after_watchdog = after_watchdog;
  TextLine r;
  r.str("reset_cause ").str(bd::kCoreName);
  if (after_watchdog) {
    r.str(" watchdog frame=").u64(wd_frame).str(" pc=0x").hex(wd_pc, 8).str(" resets ").u64(g_resets).ch('\n');
  } else {
    r.str(" power_on\n");
  }
  say(r.c_str());
}

/// Instructions per SysTick count ×1024 (calibrate), said; then the clock's monotonicity check:
/// it must never read backwards (the sampler would flag TIME_ORDER): 20 000 reads across ~10
/// SysTick wraps; run_image.sh requires "backwards 0".
__attribute__((noinline)) std::uint32_t report_clock(mwd::hal::cortex_m::SysTickClock& clk) {
  std::uint64_t cal_counts = 0;
  const std::uint32_t ipc_x1024 = calibrate(clk, cal_counts);
  TextLine l;
  l.str("mwd-probe ").str(bd::kCoreName).str(": calibration loop 2000000 instructions = ").u64(cal_counts);
  l.str(" SysTick counts; instructions per count x1024 = ").u64(ipc_x1024).ch('\n');
  say(l.c_str());
  std::int64_t prev = clk.now_ns();
  std::uint32_t back = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t t = clk.now_ns();
    back += t < prev ? 1u : 0u;
    prev = t;
  }
  l.clear();
  l.str("clock_check ").str(bd::kCoreName).str(" reads 20000 backwards ").u64(back).ch('\n');
  say(l.c_str());
  return ipc_x1024;
}

#if defined(MWD_FIXED_THUMB1_ASM)
/// The fixed-point kernels' Thumb-1 assembly against their C++ (fixed.hpp): every operand pair
/// the assembly takes must give the C++'s bits; run_image.sh requires "mismatches 0" and both
/// fast counts > 0.
__attribute__((noinline)) void report_fixed_self_test() {
  const FixedSelfTest t = fixed_self_test(kSelfTestPairs);
  TextLine l;
  l.str("fixed_selftest ").str(bd::kCoreName).str(" pairs ").u64(kSelfTestPairs).str(" add_fast ").u64(t.add_fast);
  l.str(" mul_fast ").u64(t.mul_fast).str(" mismatches ").u64(t.mismatches).ch('\n');
  say(l.c_str());
}
#endif

/// The table's calibration blob, checked and said (`calibration blob: ok`); true if it is good
/// (each method's probe reads it again: make_probe).
__attribute__((noinline)) bool report_calibration() {
  mwd::algo::Calibration<Scalar> cal = mwd::algo::Calibration<Scalar>::identity();
  mwd::algo::CalibrationIssue issue;
  const fw::BlobStatus st = read_calibration(cal, &issue);
  TextLine l;
  l.str("calibration blob: ").str(fw::to_string(st));
  if (st == fw::BlobStatus::kBadValue) {
    char what[96];
    fw::format_issue(issue, what, sizeof what);
    l.str(" (").str(what).ch(')');
  }
  l.ch('\n');
  say(l.c_str());
  return st == fw::BlobStatus::kOk;
}

/// The methods to run and the other words of the semihosting command line after the program
/// name (QEMU: -append "none auto"), else all of kDefaultMethods; false (and a FATAL line) on a
/// word it does not take.
__attribute__((noinline)) bool parse_command_line(fw::Method (&methods)[8], std::size_t& nmethods) {
  nmethods = 0;
  char cmdline[96] = {};
  if (sh::command_line(cmdline, sizeof cmdline)) {
    const char* p = cmdline;
    while (*p != '\0' && *p != ' ') ++p;  // the program name
    while (*p != '\0' && nmethods < 8) {
      while (*p == ' ') ++p;
      const char* w = p;
      while (*p != '\0' && *p != ' ') ++p;
      if (p == w) break;
      fw::Method m{};
      const auto len = static_cast<std::size_t>(p - w);
      std::uint32_t v = 0;
      if (len == 5 && __builtin_memcmp(w, "quiet", 5) == 0) {
        g_quiet = true;
        continue;
      }
      if (len == 8 && __builtin_memcmp(w, "tickwrap", 8) == 0) {
        g_first_tick = (std::uint64_t{1} << 32) - kTickWrapLead;
        continue;
      }
      if (word_value(w, len, "frames=", 7, v)) {
        if (v == 0 || v > mwd::app::table::kFrames) {
          say("FATAL: frames=N must be 1..the table's frames\n");
          return false;
        }
        g_frames_to_run = v;
        continue;
      }
      std::uint32_t* fault = word_value(w, len, "slow=", 5, v)   ? &g_slow_frame
                             : word_value(w, len, "hang=", 5, v) ? &g_hang_frame
                                                                 : nullptr;
      if (fault != nullptr) {
        if (v >= mwd::app::table::kFrames) {
          say("FATAL: slow=N / hang=N must be 0..frames-1\n");
          return false;
        }
        *fault = v;
        continue;
      }
      if (fw::method_from_name(std::string_view(w, static_cast<std::size_t>(p - w)), m)) {
        if (!fw::method_built(m)) {
          // MWD_PIPELINE_NO_RESAMPLE (the M0): refused here, before any frame runs.
          say("FATAL: method resample is not built into this image (methods: none seed track auto)\n");
          return false;
        }
        methods[nmethods++] = m;
      } else {
        say(fw::kResampleBuilt ? "FATAL: unknown word on the command line (methods: none seed resample track auto; "
                                 "frames=N slow=N hang=N quiet tickwrap)\n"
                               : "FATAL: unknown word on the command line (methods: none seed track auto; "
                                 "frames=N slow=N hang=N quiet tickwrap)\n");
        return false;
      }
    }
  }
  if (nmethods == 0) {
    for (fw::Method m : kDefaultMethods) methods[nmethods++] = m;
  }
  for (const std::uint32_t f : {g_slow_frame, g_hang_frame}) {
    if (f != kNoFrame && f >= g_frames_to_run) {
      say("FATAL: slow=N / hang=N must be 0..frames-1\n");
      return false;
    }
  }
  if (g_after_watchdog && (g_slow_frame != kNoFrame || g_hang_frame != kNoFrame)) {
    // A fault word is a one-shot test: after the reset it caused, the run goes through (QEMU
    // passes the same command line again).
    g_slow_frame = g_hang_frame = kNoFrame;
    say("fault words ignored after a watchdog reset\n");
  }
  if (g_quiet) say("quiet: no per-frame output (the CSVs and the CAN log keep their headers only)\n");
  TextLine l;
  if (g_first_tick != 0) {
    constexpr std::uint64_t kTickNs = std::uint64_t{bd::kTickCounts} * bd::kNsNum / bd::kNsDen;
    l.str("tickwrap: the clock starts ").u64(kTickWrapLead).str(" ticks before its 32-bit tick count wraps, at ns ")
        .u64((std::uint64_t{1} << 32) * kTickNs).ch('\n');
    say(l.c_str());
  }
  if (g_slow_frame != kNoFrame || g_hang_frame != kNoFrame) {
    l.clear();
    if (g_slow_frame != kNoFrame) l.str("fault slow frame=").u64(g_slow_frame).str(" busy_us ").u64(kSlowUs).ch('\n');
    if (g_hang_frame != kNoFrame) l.str("fault hang frame=").u64(g_hang_frame).ch('\n');
    say(l.c_str());
  }
  return true;
}

/// The run's last lines: the stack's high-water mark, the watchdog's figures, done or FAILED.
__attribute__((noinline)) void report_end(bool ok) {
  TextLine l;
  l.str("stack_used ").str(bd::kCoreName).ch(' ').u64(stack_high_water()).str(" of ")
      .u64(static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(__stack_top) - reinterpret_cast<std::uintptr_t>(__stack_bottom)))
      .ch('\n');
  say(l.c_str());
  l.clear();
  l.str("watchdog ").str(bd::kCoreName).ch(' ').str(wdt::kName).str(" timeout_us ").u64(kWatchdogTimeoutUs);
  l.str(" max_kick_gap_us ").u64(g_max_kick_gap_us).ch('\n');
  say(l.c_str());
  say(ok ? "mwd-probe: done\n" : "mwd-probe: FAILED\n");
}

}  // namespace

extern "C" int mwd_firmware_main() {
  paint_stack();
  g_console.construct();
  g_frames.construct();
  g_can.construct();
  g_raw.construct();
  g_console->open(":tt");
  report_reset_cause();
  mwd::hal::cortex_m::SysTickClock clk(bd::kTickCounts, bd::kNsNum, bd::kNsDen);
  clk.start();
  const std::uint32_t ipc_x1024 = report_clock(clk);
#if defined(MWD_FIXED_THUMB1_ASM)
  report_fixed_self_test();
#endif
  const bool calibrated = report_calibration();
  fw::Method methods[8];
  std::size_t nmethods = 0;
  if (!parse_command_line(methods, nmethods)) return 1;
  wdt::start(kWatchdogTimeoutUs);
  bool ok = true;
  for (std::size_t i = 0; i < nmethods; ++i) ok = run_method(methods[i], calibrated, ipc_x1024) && ok;
  report_end(ok);
  g_console->close();
  return ok ? 0 : 1;
}

/// The watchdog expired (startup.cpp: Watchdog_Entry, with the stacked exception frame): the loop
/// has not completed a frame for kWatchdogTimeoutUs. Records the cause, says so, and resets the
/// core (SYSRESETREQ), as the watchdog of a real probe would; the next boot reads the record.
/// A second expiry after a watchdog reset ends the run instead (exit status 3): a hang that is not
/// the one-shot `hang=N` would otherwise reset QEMU forever.
extern "C" void Watchdog_Handler(const std::uint32_t* frame) {
  const std::uint32_t n = g_wdt_frame, pc = frame[6];
  const std::uint32_t count = g_resets;  // since power-on (read_reset_record)
  g_reset_record.frame = n;
  g_reset_record.pc = pc;
  g_reset_record.count = count < 0xFFFFFFFFu ? count + 1 : count;
  g_reset_record.check = ~kResetWatchdog;
  g_reset_record.magic = kResetWatchdog;
  fw::Line<64> l;
  l.str("WATCHDOG ").str(bd::kCoreName).str(" frame=").u64(n).str(" pc=0x").hex(pc, 8).ch('\n');
  const std::int32_t tt = sh::open_write(":tt");
  if (tt >= 0) (void)sh::write(tt, l.c_str(), l.size());
  if (count > 0) {
    static constexpr char kAgain[] = "watchdog again after a watchdog reset: the run ends (exit status 3)\n";
    if (tt >= 0) (void)sh::write(tt, kAgain, sizeof kAgain - 1);
    sh::exit_code(kWatchdogAgainExitStatus);
  }
  // SCB->AIRCR: VECTKEY | SYSRESETREQ (ARMv6-M and ARMv7-M alike), after the record is in RAM.
  __asm__ volatile("dsb" ::: "memory");
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED0Cu) = 0x05FA0004u;
  __asm__ volatile("dsb" ::: "memory");
  for (;;) __asm__ volatile("");
}
