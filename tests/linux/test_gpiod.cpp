// libgpiod backend. Opening a chip that does not exist runs everywhere; the line tests need a
// gpio-sim chip whose label is in MWD_TEST_GPIOCHIP_LABEL (e.g. mwd-sim, with at least 5 lines)
// and skip without it. Wiring used: lines 0..2 = mux A0..A2, 3 = sensor power enable, 4 = ADC
// data-ready, 5 = the flow switch (mwd-probe-linux --flow-line; needs a 6th line). Outputs are read back through /sys/devices/platform/gpio-sim.*/<chip>/sim_gpioN/value,
// the inputs are driven through .../sim_gpioN/pull.
#include <gtest/gtest.h>

#include <glob.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include "mwd/hal/linux/gpiod.hpp"
#include "mwd/hal/linux/linux_clock.hpp"
#include "mwd/hal/linux/mux_lines.hpp"
#include "flow_input.hpp"

namespace {

using mwd::hal::Edge;
using mwd::hal::Status;
using mwd::hal::linux_hal::GpioChip;
using mwd::hal::linux_hal::GpiodEdgeInput;
using mwd::hal::linux_hal::GpiodInput;
using mwd::hal::linux_hal::GpiodOutput;
using mwd::hal::linux_hal::monotonic_ns;
using mwd::hal::linux_hal::MuxLines;

constexpr unsigned kA0 = 0, kA1 = 1, kA2 = 2, kPower = 3, kDrdy = 4, kFlow = 5;

const char* sim_label() {
  const char* v = std::getenv("MWD_TEST_GPIOCHIP_LABEL");
  return (v && *v) ? v : nullptr;
}

/// /sys/devices/platform/gpio-sim.*/<gpiochipN>, or "".
std::string sim_dir(const std::string& chip_name) {
  glob_t g{};
  std::string dir;
  const std::string pat = "/sys/devices/platform/gpio-sim.*/" + chip_name;
  if (glob(pat.c_str(), 0, nullptr, &g) == 0 && g.gl_pathc > 0) dir = g.gl_pathv[0];
  globfree(&g);
  return dir;
}

int sim_value(const std::string& dir, unsigned line) {
  std::ifstream f(dir + "/sim_gpio" + std::to_string(line) + "/value");
  int v = -1;
  f >> v;
  return v;
}

bool sim_pull(const std::string& dir, unsigned line, bool up) {
  std::ofstream f(dir + "/sim_gpio" + std::to_string(line) + "/pull");
  f << (up ? "pull-up" : "pull-down");
  f.flush();
  return static_cast<bool>(f);
}

class GpioSim : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* label = sim_label();
    if (!label) GTEST_SKIP() << "set MWD_TEST_GPIOCHIP_LABEL to a gpio-sim chip label (e.g. mwd-sim) to run";
    ASSERT_EQ(chip.open(label), Status::kOk) << chip.last_error();
    ASSERT_GE(chip.num_lines(), 5u) << "the gpio-sim chip needs at least 5 lines";
    dir = sim_dir(chip.name());
    ASSERT_FALSE(dir.empty()) << "no /sys/devices/platform/gpio-sim.*/" << chip.name();
  }
  GpioChip chip;
  std::string dir;
};

TEST(Gpiod, UnknownChipIsKInvalidWithAMessage) {
  GpioChip c;
  EXPECT_EQ(c.open("mwd-no-such-chip-label"), Status::kInvalid);
  EXPECT_NE(c.last_error().find("mwd-no-such-chip-label"), std::string::npos) << c.last_error();
  EXPECT_EQ(c.open(""), Status::kInvalid);
  GpiodOutput o;
  EXPECT_EQ(o.request(c, 0, "mwd-test"), Status::kInvalid);
  EXPECT_EQ(o.set(true), Status::kInvalid);
  GpiodEdgeInput in;
  Edge e{};
  std::int64_t t = 0;
  EXPECT_EQ(in.wait_edge(0, e, t), Status::kInvalid);
  GpiodInput level_in;
  EXPECT_EQ(level_in.request(c, 0, "mwd-test"), Status::kInvalid);
  EXPECT_FALSE(level_in.last_error().empty());
  bool level = true;
  EXPECT_EQ(level_in.get(level), Status::kInvalid) << "never requested";
  EXPECT_TRUE(level) << "unchanged";
}

TEST_F(GpioSim, OpensByLabelAndByName) {
  EXPECT_EQ(chip.label(), sim_label());
  GpioChip by_name;
  ASSERT_EQ(by_name.open(chip.name()), Status::kOk) << by_name.last_error();
  EXPECT_EQ(by_name.label(), sim_label());
}

TEST_F(GpioSim, OutputLinesReadBackThroughTheSim) {
  GpiodOutput power;
  ASSERT_EQ(power.request(chip, kPower, "mwd-test", false), Status::kOk) << power.last_error();
  EXPECT_EQ(sim_value(dir, kPower), 0);
  ASSERT_EQ(power.set(true), Status::kOk);
  EXPECT_EQ(sim_value(dir, kPower), 1);
  ASSERT_EQ(power.set(false), Status::kOk);
  EXPECT_EQ(sim_value(dir, kPower), 0);
  GpiodOutput again;
  EXPECT_EQ(again.request(chip, kPower, "mwd-test-2"), Status::kBusy) << "the line is held";
  GpiodOutput beyond;
  EXPECT_EQ(beyond.request(chip, chip.num_lines(), "mwd-test"), Status::kInvalid);
}

TEST_F(GpioSim, MuxLinesWriteTheAddress) {
  GpiodOutput a0, a1, a2;
  ASSERT_EQ(a0.request(chip, kA0, "mwd-mux-a0"), Status::kOk) << a0.last_error();
  ASSERT_EQ(a1.request(chip, kA1, "mwd-mux-a1"), Status::kOk) << a1.last_error();
  ASSERT_EQ(a2.request(chip, kA2, "mwd-mux-a2"), Status::kOk) << a2.last_error();
  MuxLines mux(a0, a1, a2);
  ASSERT_EQ(mux.set(5), Status::kOk);
  EXPECT_EQ(sim_value(dir, kA0), 1);
  EXPECT_EQ(sim_value(dir, kA1), 0);
  EXPECT_EQ(sim_value(dir, kA2), 1);
  EXPECT_EQ(mux.address(), 5);
  for (std::uint8_t a = 0; a < 8; ++a) {
    ASSERT_EQ(mux.set(a), Status::kOk);
    EXPECT_EQ(sim_value(dir, kA0), a & 1) << int(a);
    EXPECT_EQ(sim_value(dir, kA1), (a >> 1) & 1) << int(a);
    EXPECT_EQ(sim_value(dir, kA2), (a >> 2) & 1) << int(a);
  }
  EXPECT_EQ(mux.set(8), Status::kInvalid);
  EXPECT_EQ(mux.address(), 7) << "unchanged by a rejected address";
}

TEST_F(GpioSim, DataReadyEdgesWithIncreasingTimestamps) {
  ASSERT_TRUE(sim_pull(dir, kDrdy, false));
  GpiodEdgeInput drdy;
  ASSERT_EQ(drdy.request(chip, kDrdy, "mwd-drdy"), Status::kOk) << drdy.last_error();
  Edge e{};
  std::int64_t t = 0;
  while (drdy.wait_edge(0, e, t) == Status::kOk) {
  }
  EXPECT_EQ(drdy.wait_edge(10'000'000, e, t), Status::kNoData);
  std::int64_t prev = 0;
  for (int i = 0; i < 6; ++i) {
    const bool up = i % 2 == 0;
    const std::int64_t before = monotonic_ns();
    ASSERT_TRUE(sim_pull(dir, kDrdy, up));
    ASSERT_EQ(drdy.wait_edge(1'000'000'000, e, t), Status::kOk) << "edge " << i;
    EXPECT_EQ(e, up ? Edge::kRising : Edge::kFalling) << "edge " << i;
    EXPECT_GT(t, prev) << "edge " << i;
    EXPECT_GE(t, before - 1'000'000) << "stamp on CLOCK_MONOTONIC";
    EXPECT_LE(t, monotonic_ns());
    prev = t;
    bool level = !up;
    ASSERT_EQ(drdy.get(level), Status::kOk);
    EXPECT_EQ(level, up);
  }
}

TEST_F(GpioSim, LevelInputFollowsThePullAndActiveLowInverts) {
  ASSERT_GE(chip.num_lines(), 6u) << "the flow line is line 5";
  ASSERT_TRUE(sim_pull(dir, kFlow, false));
  GpiodInput in;
  ASSERT_EQ(in.request(chip, kFlow, "mwd-flow"), Status::kOk) << in.last_error();
  ASSERT_TRUE(in.is_requested());
  for (int i = 0; i < 6; ++i) {
    const bool up = i % 2 == 0;
    ASSERT_TRUE(sim_pull(dir, kFlow, up));
    bool level = !up;
    ASSERT_EQ(in.get(level), Status::kOk) << "read " << i;
    EXPECT_EQ(level, up) << "read " << i;
    ASSERT_EQ(in.get(level), Status::kOk) << "a second read without a change: the same level";
    EXPECT_EQ(level, up) << "read " << i;
  }
  GpiodInput again;
  EXPECT_EQ(again.request(chip, kFlow, "mwd-flow-2"), Status::kBusy) << "the line is held";
  EXPECT_NE(again.last_error().find("request input 5"), std::string::npos) << again.last_error();
  GpiodInput beyond;
  EXPECT_EQ(beyond.request(chip, chip.num_lines(), "mwd-flow"), Status::kInvalid);
  in.release();
  EXPECT_FALSE(in.is_requested());
  bool level = false;
  EXPECT_EQ(in.get(level), Status::kInvalid) << "released";
  // Active-low: a switch to ground (pull-down = closed = flow on).
  GpiodInput low;
  ASSERT_EQ(low.request(chip, kFlow, "mwd-flow", true), Status::kOk) << low.last_error();
  ASSERT_TRUE(sim_pull(dir, kFlow, false));
  ASSERT_EQ(low.get(level), Status::kOk);
  EXPECT_TRUE(level) << "active-low: physical low reads as 1";
  ASSERT_TRUE(sim_pull(dir, kFlow, true));
  ASSERT_EQ(low.get(level), Status::kOk);
  EXPECT_FALSE(level) << "active-low: physical high reads as 0";
  EXPECT_EQ(low.last_errno(), 0);
}

TEST_F(GpioSim, FlowInputFollowsTheLine) {
  ASSERT_GE(chip.num_lines(), 6u) << "the flow line is line 5";
  ASSERT_TRUE(sim_pull(dir, kFlow, false));
  GpiodInput line;
  ASSERT_EQ(line.request(chip, kFlow, "mwd-flow"), Status::kOk) << line.last_error();
  mwd::probe_linux::FlowInput flow(&line);
  EXPECT_EQ(flow.read(), mwd::fw::Flow::kOff);
  ASSERT_TRUE(sim_pull(dir, kFlow, true));
  EXPECT_EQ(flow.read(), mwd::fw::Flow::kOn);
  EXPECT_EQ(flow.read(), mwd::fw::Flow::kOn);
  ASSERT_TRUE(sim_pull(dir, kFlow, false));
  EXPECT_EQ(flow.read(), mwd::fw::Flow::kOff);
  EXPECT_EQ(flow.reads(), 4u);
  EXPECT_EQ(flow.on_reads(), 2u);
  EXPECT_EQ(flow.read_errors(), 0u);
  // Read time: one ioctl, it must not wait (bound generous for a TCG VM).
  const std::int64_t t0 = monotonic_ns();
  for (int i = 0; i < 100; ++i) ASSERT_EQ(flow.read(), mwd::fw::Flow::kOff);
  EXPECT_LT(monotonic_ns() - t0, 100 * 2'000'000LL) << "100 reads";
}

TEST_F(GpioSim, ProbeGpioRequestsEverythingInOneCall) {
  mwd::hal::linux_hal::ProbeGpio probe;
  ASSERT_EQ(probe.open(sim_label()), Status::kOk) << probe.last_error();
  ASSERT_EQ(probe.mux().set(6), Status::kOk);
  EXPECT_EQ(sim_value(dir, kA0), 0);
  EXPECT_EQ(sim_value(dir, kA1), 1);
  EXPECT_EQ(sim_value(dir, kA2), 1);
  EXPECT_EQ(sim_value(dir, kPower), 0) << "power starts off";
  ASSERT_EQ(probe.power().set(true), Status::kOk);
  EXPECT_EQ(sim_value(dir, kPower), 1);
  mwd::hal::linux_hal::ProbeGpio second;
  EXPECT_EQ(second.open(sim_label()), Status::kBusy) << "the lines are held by the first";
  EXPECT_FALSE(second.last_error().empty());
  probe.close();
  EXPECT_EQ(second.open(sim_label()), Status::kOk) << second.last_error();
}

}  // namespace
