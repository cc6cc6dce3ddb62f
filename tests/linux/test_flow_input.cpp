// The flow input of mwd-probe-linux (firmware/linux/flow_input.hpp): the --flow-line argument and
// the per-frame read of a hal::DigitalIn into fw::Flow, against a scripted line (runs everywhere;
// the same reading on a real gpio-sim line is in test_gpiod.cpp, GpioSim.FlowInputFollowsTheLine).
#include <gtest/gtest.h>

#include <iterator>

#include "fakes.hpp"
#include "flow_input.hpp"

namespace {

using mwd::fw::Flow;
using mwd::hal::Status;
using mwd::probe_linux::flow_name;
using mwd::probe_linux::FlowInput;
using mwd::probe_linux::FlowLineSpec;
using mwd::probe_linux::parse_flow_line;
using mwd::test::ScriptedIn;

TEST(FlowLine, ParsesChipOffsetAndActiveLow) {
  FlowLineSpec f;
  ASSERT_TRUE(parse_flow_line("gpiochip0:21", f));
  EXPECT_EQ(f.chip, "gpiochip0");
  EXPECT_EQ(f.offset, 21u);
  EXPECT_FALSE(f.active_low);
  ASSERT_TRUE(parse_flow_line("mwd-sim:5:active-low", f));
  EXPECT_EQ(f.chip, "mwd-sim");
  EXPECT_EQ(f.offset, 5u);
  EXPECT_TRUE(f.active_low);
  ASSERT_TRUE(parse_flow_line("/dev/gpiochip1:0", f));
  EXPECT_EQ(f.chip, "/dev/gpiochip1");
  EXPECT_EQ(f.offset, 0u);
  EXPECT_FALSE(f.active_low) << "a fresh parse resets active-low";
  ASSERT_TRUE(parse_flow_line("0:7", f)) << "a chip number, as --gpiochip takes it";
  EXPECT_EQ(f.chip, "0");
  ASSERT_TRUE(parse_flow_line("odd:label:3", f)) << "the offset is the last field";
  EXPECT_EQ(f.chip, "odd:label");
  EXPECT_EQ(f.offset, 3u);
}

TEST(FlowLine, RefusesWhatIsNotChipOffset) {
  for (const char* bad : {"", "gpiochip0", "gpiochip0:", ":5", "gpiochip0:x", "gpiochip0:-1", "gpiochip0:+1",
                          "gpiochip0:5:active_low", "gpiochip0:5:low", "gpiochip0:5:", "gpiochip0: 5",
                          "gpiochip0:65536", "gpiochip0:123456", ":active-low", "5:active-low", "gpiochip0:1.5"}) {
    FlowLineSpec f;
    f.chip = "untouched";
    EXPECT_FALSE(parse_flow_line(bad, f)) << "'" << bad << "'";
    EXPECT_EQ(f.chip, "untouched") << "'" << bad << "': nothing written on refusal";
  }
}

TEST(FlowInput, NoLineIsNoInputAndCountsNothing) {
  FlowInput in;
  EXPECT_FALSE(in.present());
  EXPECT_EQ(in.last(), Flow::kNoInput);
  EXPECT_EQ(in.read(), Flow::kNoInput);
  EXPECT_EQ(in.reads(), 0u);
  EXPECT_EQ(in.read_errors(), 0u);
  EXPECT_FALSE(in.failing());
}

TEST(FlowInput, LevelIsFlowAndAFailedReadIsNoInputForThatFrameOnly) {
  ScriptedIn line;
  line.script = {{Status::kOk, true},       {Status::kOk, false},  {Status::kIoError, true},
                 {Status::kIoError, false}, {Status::kOk, true},   {Status::kInvalid, false},
                 {Status::kOk, false}};
  FlowInput in(&line);
  ASSERT_TRUE(in.present());
  const Flow want[] = {Flow::kOn, Flow::kOff, Flow::kNoInput, Flow::kNoInput, Flow::kOn, Flow::kNoInput, Flow::kOff};
  const bool failing[] = {false, false, true, true, false, true, false};
  for (std::size_t i = 0; i < std::size(want); ++i) {
    EXPECT_EQ(in.read(), want[i]) << "frame " << i;
    EXPECT_EQ(in.last(), want[i]) << "frame " << i;
    EXPECT_EQ(in.failing(), failing[i]) << "frame " << i;
  }
  EXPECT_EQ(line.calls, 7) << "one read per frame, no retry";
  EXPECT_EQ(in.reads(), 7u);
  EXPECT_EQ(in.read_errors(), 3u);
  EXPECT_EQ(in.on_reads(), 2u);
  EXPECT_EQ(in.off_reads(), 2u);
}

TEST(FlowInput, ALineThatKeepsFailingKeepsCounting) {
  ScriptedIn line;
  line.script = {{Status::kOk, true}, {Status::kIoError, false}};  // then the error again and again
  FlowInput in(&line);
  EXPECT_EQ(in.read(), Flow::kOn);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(in.read(), Flow::kNoInput) << i;
  EXPECT_EQ(in.read_errors(), 100u);
  EXPECT_TRUE(in.failing());
}

TEST(FlowInput, NamesAreTheDbcValueTable) {
  EXPECT_STREQ(flow_name(Flow::kOff), "OFF");
  EXPECT_STREQ(flow_name(Flow::kOn), "ON");
  EXPECT_STREQ(flow_name(Flow::kNoInput), "NO_INPUT");
  EXPECT_EQ(static_cast<int>(Flow::kOff), 0);
  EXPECT_EQ(static_cast<int>(Flow::kOn), 1);
  EXPECT_EQ(static_cast<int>(Flow::kNoInput), 3);
}

}  // namespace
