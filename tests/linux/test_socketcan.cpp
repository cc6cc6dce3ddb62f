// SocketCAN backend. The pure parts (errno mapping, error-frame decoding, frame conversion, a
// missing interface) run everywhere; the bus tests need a vcan interface named by
// MWD_TEST_CAN_IFACE (e.g. vcan0, as root: ip link add dev vcan0 type vcan && ip link set vcan0 up)
// and skip without it. MWD_TEST_CAN_EXPECT_BUSY=1 (a rig that throttles the interface, e.g. with
// a tbf qdisc) makes the flood test require at least one kBusy.
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "mwd/hal/linux/linux_clock.hpp"
#include "mwd/hal/linux/socketcan.hpp"

namespace {

using Frame = mwd::hal::CanFrame;
using mwd::hal::BusState;
using mwd::hal::Status;
using mwd::hal::linux_hal::monotonic_ns;
using mwd::hal::linux_hal::SocketCan;
using mwd::hal::linux_hal::SocketCanConfig;
namespace sc = mwd::hal::linux_hal::socketcan;

const char* can_iface() {
  const char* v = std::getenv("MWD_TEST_CAN_IFACE");
  return (v && *v) ? v : nullptr;
}

#define REQUIRE_VCAN()                                                                           \
  const char* iface = can_iface();                                                               \
  if (!iface) {                                                                                  \
    GTEST_SKIP() << "set MWD_TEST_CAN_IFACE to a vcan interface (e.g. vcan0) to run";            \
  }                                                                                              \
  static_assert(true)

Frame make(std::uint32_t id, bool ext, std::uint8_t dlc, std::uint8_t seed) {
  Frame f;
  f.id = id;
  f.extended = ext;
  f.dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(seed + i);
  return f;
}

// ---- everywhere ------------------------------------------------------------------------------

TEST(SocketCanPure, SendErrnoMapping) {
  bool down = true;
  EXPECT_EQ(sc::send_errno_status(EAGAIN, down), Status::kBusy);
  EXPECT_FALSE(down);
  EXPECT_EQ(sc::send_errno_status(ENOBUFS, down), Status::kBusy);
  EXPECT_FALSE(down);
  EXPECT_EQ(sc::send_errno_status(ENETDOWN, down), Status::kIoError);
  EXPECT_TRUE(down);
  EXPECT_EQ(sc::send_errno_status(ENODEV, down), Status::kIoError);
  EXPECT_TRUE(down);
  EXPECT_EQ(sc::send_errno_status(EIO, down), Status::kIoError);
  EXPECT_FALSE(down);
}

TEST(SocketCanPure, ErrorFramesBecomeStates) {
  std::uint8_t d[8] = {};
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, d, 8, BusState::kOk), BusState::kBusOff);
  d[1] = CAN_ERR_CRTL_TX_PASSIVE;
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8, BusState::kOk), BusState::kErrorPassive);
  d[1] = CAN_ERR_CRTL_RX_PASSIVE;
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8, BusState::kOk), BusState::kErrorPassive);
  d[1] = CAN_ERR_CRTL_ACTIVE;
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8, BusState::kErrorPassive), BusState::kOk);
  d[1] = CAN_ERR_CRTL_TX_WARNING;
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8, BusState::kErrorPassive), BusState::kOk);
  d[1] = CAN_ERR_CRTL_RX_OVERFLOW;  // says nothing about the state
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d, 8, BusState::kErrorPassive),
            BusState::kErrorPassive);
  d[1] = 0;
  EXPECT_EQ(sc::state_from_error_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, 8, BusState::kBusOff), BusState::kOk);
  EXPECT_EQ(sc::state_from_error_frame(0x123, d, 8, BusState::kBusOff), BusState::kBusOff) << "not an error frame";
}

TEST(SocketCanPure, FrameConversionMapsExtendedIds) {
  can_frame cf{};
  ASSERT_EQ(sc::to_can(make(0x18FF1234, true, 8, 1), cf), Status::kOk);
  EXPECT_EQ(cf.can_id, 0x18FF1234u | CAN_EFF_FLAG);
  EXPECT_EQ(cf.len, 8);
  EXPECT_EQ(cf.data[7], 8);
  Frame back;
  ASSERT_TRUE(sc::from_can(cf, back));
  EXPECT_TRUE(back.extended);
  EXPECT_EQ(back.id, 0x18FF1234u);
  EXPECT_EQ(back.data, make(0x18FF1234, true, 8, 1).data);
  ASSERT_EQ(sc::to_can(make(0x7FF, false, 3, 9), cf), Status::kOk);
  EXPECT_EQ(cf.can_id, 0x7FFu);
  ASSERT_TRUE(sc::from_can(cf, back));
  EXPECT_FALSE(back.extended);
  EXPECT_EQ(back.dlc, 3);
  EXPECT_EQ(sc::to_can(make(0x800, false, 0, 0), cf), Status::kInvalid) << "11-bit overflow";
  EXPECT_EQ(sc::to_can(make(0x20000000, true, 0, 0), cf), Status::kInvalid) << "29-bit overflow";
  Frame big = make(1, true, 0, 0);
  big.dlc = 9;
  EXPECT_EQ(sc::to_can(big, cf), Status::kInvalid);
  cf.can_id = 0x123 | CAN_RTR_FLAG;
  EXPECT_FALSE(sc::from_can(cf, back));
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  EXPECT_FALSE(sc::from_can(cf, back));
}

TEST(SocketCanPure, MissingInterfaceIsAClearError) {
  SocketCan bus;
  SocketCanConfig c;
  c.iface = "mwdnosuch0";
  EXPECT_EQ(bus.open(c), Status::kInvalid);
  EXPECT_NE(bus.last_error().find("no such interface 'mwdnosuch0'"), std::string::npos) << bus.last_error();
  EXPECT_EQ(bus.state(), BusState::kDown);
  EXPECT_EQ(bus.send(make(1, true, 1, 0)), Status::kIoError);
  Frame f;
  EXPECT_EQ(bus.receive(f, 1'000'000), Status::kIoError);
  c.iface = "";
  EXPECT_EQ(bus.open(c), Status::kInvalid);
  c.iface = std::string(40, 'x');
  EXPECT_EQ(bus.open(c), Status::kInvalid);
}

// ---- vcan ------------------------------------------------------------------------------------

SocketCanConfig config(const char* iface) {
  SocketCanConfig c;
  c.iface = iface;
  c.recovery_interval_ns = 50'000'000;
  return c;
}

TEST(SocketCanVcan, RoundTripBetweenTwoSockets) {
  REQUIRE_VCAN();
  SocketCan a, b;
  ASSERT_EQ(a.open(config(iface)), Status::kOk) << a.last_error();
  ASSERT_EQ(b.open(config(iface)), Status::kOk) << b.last_error();
  EXPECT_EQ(a.state(), BusState::kOk);
  Frame f;
  while (b.receive(f, 0) == Status::kOk) {
  }
  const Frame sent[] = {make(0x18FF0A01, true, 8, 0x10), make(0x123, false, 2, 0x20), make(0x0, true, 0, 0)};
  for (const Frame& s : sent) ASSERT_EQ(a.send(s), Status::kOk);
  for (const Frame& s : sent) {
    ASSERT_EQ(b.receive(f, 500'000'000), Status::kOk);
    EXPECT_EQ(f.id, s.id);
    EXPECT_EQ(f.extended, s.extended);
    EXPECT_EQ(f.dlc, s.dlc);
    EXPECT_EQ(f.data, s.data);
  }
  const std::int64_t t0 = monotonic_ns();
  EXPECT_EQ(b.receive(f, 20'000'000), Status::kNoData);
  EXPECT_GE(monotonic_ns() - t0, 20'000'000);
}

TEST(SocketCanVcan, FiltersDropOtherIds) {
  REQUIRE_VCAN();
  SocketCan a, b;
  SocketCanConfig cb = config(iface);
  cb.filters[0] = {0x123, 0x7FF, false};
  cb.filters[1] = {0x18FF0001, 0x1FFFFFFF, true};
  cb.n_filters = 2;
  ASSERT_EQ(a.open(config(iface)), Status::kOk) << a.last_error();
  ASSERT_EQ(b.open(cb), Status::kOk) << b.last_error();
  ASSERT_EQ(a.send(make(0x124, false, 1, 1)), Status::kOk);
  ASSERT_EQ(a.send(make(0x123, true, 1, 2)), Status::kOk);  // extended 0x123: not the std filter
  ASSERT_EQ(a.send(make(0x18FF0002, true, 1, 3)), Status::kOk);
  ASSERT_EQ(a.send(make(0x123, false, 1, 4)), Status::kOk);
  ASSERT_EQ(a.send(make(0x18FF0001, true, 1, 5)), Status::kOk);
  Frame f;
  ASSERT_EQ(b.receive(f, 500'000'000), Status::kOk);
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.data[0], 4);
  ASSERT_EQ(b.receive(f, 500'000'000), Status::kOk);
  EXPECT_EQ(f.id, 0x18FF0001u);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(b.receive(f, 50'000'000), Status::kNoData);
}

TEST(SocketCanVcan, FloodNeverBlocksAndFullQueueIsBusy) {
  REQUIRE_VCAN();
  SocketCan a;
  SocketCanConfig c = config(iface);
  c.sndbuf_bytes = 1;  // the kernel's minimum: the socket queue fills as soon as anything lags
  ASSERT_EQ(a.open(c), Status::kOk) << a.last_error();
  std::int64_t worst_ns = 0;
  long ok = 0, busy = 0, other = 0;
  const std::int64_t t_end = monotonic_ns() + 300'000'000;
  for (int i = 0; i < 200000 && monotonic_ns() < t_end; ++i) {
    const std::int64_t t0 = monotonic_ns();
    const Status s = a.send(make(0x18FF0000u | static_cast<std::uint32_t>(i & 0xFF), true, 8, 0));
    const std::int64_t dt = monotonic_ns() - t0;
    if (dt > worst_ns) worst_ns = dt;
    if (s == Status::kOk) ++ok;
    else if (s == Status::kBusy) ++busy;
    else ++other;
  }
  RecordProperty("sent_ok", std::to_string(ok));
  RecordProperty("busy", std::to_string(busy));
  std::printf("flood: %ld ok, %ld busy, %ld other, worst call %lld ns\n", ok, busy, other,
              static_cast<long long>(worst_ns));
  EXPECT_EQ(other, 0);
  // A send() never waits for the bus; the bound is wall time, so a VM under TCG (a vCPU preempted
  // by the host) may set MWD_TEST_CAN_MAX_SEND_NS higher.
  const char* max_env = std::getenv("MWD_TEST_CAN_MAX_SEND_NS");
  const std::int64_t max_ns = max_env && *max_env ? std::atoll(max_env) : 10'000'000;
  EXPECT_LT(worst_ns, max_ns) << "a send() took longer than " << max_ns << " ns";
  const char* expect_busy = std::getenv("MWD_TEST_CAN_EXPECT_BUSY");
  if (expect_busy && *expect_busy == '1') {
    EXPECT_GT(busy, 0);
  }
}

/// Sets IFF_UP on an interface (needs CAP_NET_ADMIN); false if refused.
bool set_link_up(const char* iface, bool up) {
  const int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface, IFNAMSIZ - 1);
  bool ok = ioctl(fd, SIOCGIFFLAGS, &ifr) == 0;
  if (ok) {
    if (up) ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    else ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    ok = ioctl(fd, SIOCSIFFLAGS, &ifr) == 0;
  }
  close(fd);
  return ok;
}

TEST(SocketCanVcan, InterfaceDownFailsFastAndRecoversWhenUp) {
  REQUIRE_VCAN();
  SocketCan a, b;
  ASSERT_EQ(a.open(config(iface)), Status::kOk) << a.last_error();
  ASSERT_EQ(b.open(config(iface)), Status::kOk) << b.last_error();
  ASSERT_EQ(a.send(make(0x100, false, 1, 0)), Status::kOk);
  if (!set_link_up(iface, false)) GTEST_SKIP() << "cannot set " << iface << " down (needs CAP_NET_ADMIN)";
  struct Restore {
    const char* i;
    ~Restore() { set_link_up(i, true); }
  } restore{iface};

  std::int64_t t0 = monotonic_ns();
  EXPECT_EQ(a.send(make(0x101, false, 1, 0)), Status::kIoError);
  EXPECT_LT(monotonic_ns() - t0, 10'000'000);
  EXPECT_EQ(a.state(), BusState::kDown);
  t0 = monotonic_ns();
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.send(make(0x101, false, 1, 0)), Status::kIoError);
  EXPECT_LT(monotonic_ns() - t0, 10'000'000) << "sending while down must fail fast";
  EXPECT_EQ(b.state(), BusState::kDown);

  ASSERT_TRUE(set_link_up(iface, true));
  std::this_thread::sleep_for(std::chrono::milliseconds(60));  // > recovery_interval_ns
  EXPECT_EQ(a.state(), BusState::kOk);
  EXPECT_EQ(b.state(), BusState::kOk);
  EXPECT_GE(a.reopens(), 1u);
  Frame f;
  while (b.receive(f, 0) == Status::kOk) {
  }
  ASSERT_EQ(a.send(make(0x102, false, 1, 7)), Status::kOk);
  ASSERT_EQ(b.receive(f, 500'000'000), Status::kOk);
  EXPECT_EQ(f.id, 0x102u);
}

TEST(SocketCanVcan, ErrorFramesAreStatesNotData) {
  REQUIRE_VCAN();
  SocketCan b;
  ASSERT_EQ(b.open(config(iface)), Status::kOk) << b.last_error();
  // Inject an error frame from a plain raw socket (vcan loops it back to the other sockets).
  const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(fd, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(iface));
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  can_frame cf{};
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  cf.len = CAN_ERR_DLC;
  const bool written = write(fd, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf);
  Frame f;
  const Status s = b.receive(f, 100'000'000);
  if (!written || b.error_frames() == 0) {
    close(fd);
    GTEST_SKIP() << "this kernel does not deliver a user-sent error frame; decoding is covered by "
                    "SocketCanPure.ErrorFramesBecomeStates";
  }
  EXPECT_EQ(s, Status::kNoData) << "an error frame is not data";
  EXPECT_EQ(b.state(), BusState::kBusOff);
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  ASSERT_EQ(write(fd, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf));
  EXPECT_EQ(b.receive(f, 100'000'000), Status::kNoData);
  EXPECT_EQ(b.state(), BusState::kOk);
  close(fd);
}

}  // namespace
