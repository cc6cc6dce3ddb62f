// Test doubles shared by the Linux HAL tests: a manual clock, a recording DigitalOut, a scripted
// DigitalIn, a scripted EdgeInput.
#pragma once

#include <cstdint>
#include <vector>

#include "mwd/hal/clock.hpp"
#include "mwd/hal/gpio.hpp"

namespace mwd::test {

/// Time moves only when waited on (jumps to the deadline) or advanced by hand; every now_ns()
/// call also advances by `tick_ns` (a transfer or a syscall is never free).
class ManualClock final : public hal::Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 1'000'000, std::int64_t tick_ns = 0) : t_(start_ns), tick_(tick_ns) {}
  std::int64_t now_ns() override {
    const std::int64_t t = t_;
    t_ += tick_;
    return t;
  }
  void wait_until_ns(std::int64_t d) override {
    ++waits;
    if (d > t_) t_ = d;
  }
  void advance(std::int64_t dt) { t_ += dt; }
  std::int64_t peek() const { return t_; }
  int waits = 0;

 private:
  std::int64_t t_;
  std::int64_t tick_;
};

class RecordingOut final : public hal::DigitalOut {
 public:
  hal::Status set(bool level) override {
    levels.push_back(level);
    return fail ? hal::Status::kIoError : hal::Status::kOk;
  }
  std::vector<bool> levels;
  bool fail = false;
};

/// Returns the scripted levels/statuses in order, then the last one again (kInvalid if none).
class ScriptedIn final : public hal::DigitalIn {
 public:
  struct Item {
    hal::Status status;
    bool level;
  };
  hal::Status get(bool& level) override {
    ++calls;
    if (script.empty()) return hal::Status::kInvalid;
    const Item& it = script[next < script.size() ? next++ : script.size() - 1];
    if (it.status == hal::Status::kOk) level = it.level;
    return it.status;
  }
  std::vector<Item> script;
  std::size_t next = 0;
  int calls = 0;
};

/// Returns the scripted results in order, then kNoData.
class ScriptedEdges final : public hal::EdgeInput {
 public:
  struct Item {
    hal::Status status;
    hal::Edge edge;
    std::int64_t t_ns;
  };
  hal::Status wait_edge(std::int64_t /*timeout_ns*/, hal::Edge& e, std::int64_t& t) override {
    ++calls;
    if (next >= script.size()) return hal::Status::kNoData;
    const Item& it = script[next++];
    e = it.edge;
    t = it.t_ns;
    return it.status;
  }
  std::vector<Item> script;
  std::size_t next = 0;
  int calls = 0;
};

}  // namespace mwd::test
