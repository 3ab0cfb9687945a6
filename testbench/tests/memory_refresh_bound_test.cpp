// Refresh-starved memory: the refresh bound of docs/memory.md (refused below it, every
// request served at it), refresh and row commands not counted as progress, and a starved
// memory that slips past the bound reported as a deadlock within seconds instead of a hang.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "memory/memory_system.h"
#include "memory/traffic/pattern.h"
#include "memory/traffic/stream.h"
#include "sim/clocked.h"
#include "sim/error.h"

namespace vpsim::memory {
namespace {

std::string error_of(const std::function<void()>& f, std::string* code = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (code) *code = e.code();
    return e.what();
  }
  return "";
}

TEST(RefreshBound, PresetsMatchTheDerivation) {
  // max(tRFC, tRC) + tRCD + max(tRAS, WL + BL/2 + tWR) + tRP, BL8.
  EXPECT_EQ(min_refresh_interval(find_ddr_part("DDR-266-75E"), 8), 10 + 2 + 7 + 2);
  EXPECT_EQ(min_refresh_interval(find_ddr_part("DDR-266-75Z"), 8), 10 + 3 + 7 + 3);
  EXPECT_EQ(min_refresh_interval(find_ddr_part("DDR-333-6T"), 8), 12 + 3 + 8 + 3);
  // tRAS binds when it exceeds the write-to-precharge time; tRC when it exceeds tRFC.
  DdrPart p = find_ddr_part("DDR-266-75E");
  p.tras = 20, p.trc = 30;
  EXPECT_EQ(min_refresh_interval(p, 2), 30 + 2 + 20 + 2);
}

// Every preset, scheduler and row policy at exactly the bound serves a mixed random stream
// to the end (the bound is sufficient); one clock below it the memory is refused, naming
// tREFI and the bound.
TEST(RefreshBound, RefusedBelowServedAt) {
  for (const char* part : {"DDR-266-75E", "DDR-266-75Z", "DDR-333-6T"})
    for (const char* sched : {"fr-fcfs", "fcfs"})
      for (const char* policy : {"open", "closed"}) {
        MemoryConfig c;
        c.channels = 2;
        c.part = find_ddr_part(part);
        c.controller.scheduler = sched;
        c.controller.row_policy = policy;
        const int bound = min_refresh_interval(c.part, c.burst_length);
        c.part.trefi = bound - 1;
        std::string code;
        const std::string msg = error_of([&] { MemorySystem m(c); }, &code);
        EXPECT_EQ(code, "BadTiming") << part;
        EXPECT_NE(msg.find(fmt::format("tREFI = {} clocks", bound - 1)), std::string::npos) << msg;
        EXPECT_NE(msg.find(fmt::format("= {} clocks", bound)), std::string::npos) << msg;

        c.part.trefi = bound;
        MemorySystem m(c);
        RandomPattern pat(1 << 20, m.burst_bytes(), 3000, 0.3, 7);
        const StreamResult r = run_stream(m, pat, 0);
        EXPECT_EQ(r.requests, 3000u) << part << " " << sched << " " << policy;
        EXPECT_EQ(m.totals().reads + m.totals().writes, 3000u) << part;
        EXPECT_GT(m.totals().refreshes, 0u);
        // With refresh off any interval is accepted.
        c.part.trefi = 0;
        c.controller.refresh = false;
        EXPECT_NO_THROW(MemorySystem{c});
      }
}

// tick() answers for any command; progress (served_last_tick) only for a column command.
TEST(RefreshBound, OnlyServedRequestsAreProgress) {
  MemoryConfig c;
  c.channels = 1;
  MemorySystem m(c);
  ASSERT_TRUE(m.send(0, false, 0));
  int ticked = 0, served = 0;
  for (Cycle t = 0; m.busy() && t < 100; ++t) {
    const bool issued = m.tick(t);
    ticked += issued;
    served += m.served_last_tick();
    EXPECT_EQ(m.advanced(issued), m.served_last_tick());
  }
  EXPECT_EQ(ticked, 2);  // ACT, RD
  EXPECT_EQ(served, 1);  // RD
  // An idle memory refreshing: commands issue, nothing is served.
  int refresh_ticks = 0;
  for (Cycle t = 100; t < Cycle(3 * c.part.trefi); ++t) {
    refresh_ticks += m.tick(t);
    EXPECT_FALSE(m.served_last_tick()) << t;
  }
  EXPECT_GE(refresh_ticks, 2);
}

// Past the bound (the check turned off, as for a case the bound cannot see), tREFI 1 and
// tRFC 100000 end in Deadlock quickly instead of running forever.
TEST(RefreshBound, StarvedMemoryIsADeadlockNotAHang) {
  for (const auto& [trefi, trfc] : {std::pair{1, 10}, std::pair{0, 10}, std::pair{1040, 100000}}) {
    MemoryConfig c;
    c.channels = 2;
    c.part.trefi = trefi;
    c.part.trfc = trfc;
    c.refuse_starved_refresh = false;
    MemorySystem m(c);
    SequentialPattern pat(0, m.burst_bytes(), 100000, true);
    const auto t0 = std::chrono::steady_clock::now();
    std::string code;
    const std::string msg = error_of([&] { run_stream(m, pat, 0); }, &code);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(code, "Deadlock") << "tREFI " << trefi << " tRFC " << trfc << ": " << msg;
    EXPECT_NE(msg.find("no progress"), std::string::npos) << msg.substr(0, 200);
    EXPECT_LT(secs, 20.0);
  }
}

}  // namespace
}  // namespace vpsim::memory

namespace vpsim::memory {
namespace {

// The multi-domain driver (the chip's frame) asks the memory whether it advanced, not
// whether it ticked: a starved memory under ClockedDriver is a Deadlock, not a hang.
TEST(RefreshBound, StarvedMemoryUnderTheDriverIsADeadlock) {
  MemoryConfig c;
  c.channels = 1;
  c.part.trefi = 1;
  c.refuse_starved_refresh = false;
  MemorySystem m(c);
  for (std::uint64_t i = 0; i < 4; ++i) ASSERT_TRUE(m.send(i * m.burst_bytes(), false, 0));
  ClockedDriver d(/*deadlock_limit=*/5000);
  d.add(&m, &m.clock());
  std::string code;
  // Bounded: were refreshes progress, run() would return at 10 ms instead of failing.
  const std::string msg = error_of([&] { d.run(Tick(10000000000)); }, &code);
  EXPECT_EQ(code, "Deadlock") << msg.substr(0, 200);
  EXPECT_TRUE(m.busy());
  EXPECT_GE(m.channel_counters(0).refreshes, 1000u);  // it refreshed all along, serving nothing
  EXPECT_EQ(m.channel_counters(0).reads, 0u);
}

}  // namespace
}  // namespace vpsim::memory
