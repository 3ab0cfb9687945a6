// Tests of sim/ time, clock domains, clocked units, the deadlock detector and ports.
#include <gtest/gtest.h>

#include <sstream>

#include "sim/clock.h"
#include "sim/clocked.h"
#include "sim/error.h"
#include "sim/port.h"

namespace vpsim {
namespace {

// A refusal that quotes an input's bytes carries them escaped: no caller can print raw binary
// (fuzzed headers did, before).
TEST(Error, MessagesArePrintable) {
  try {
    vpsim::fail("MalformedFile", "x.nrrd: header line 'spacing{}' (line {})", "\xf0\x01\x7f", 4);
    FAIL() << "fail() returned";
  } catch (const vpsim::Error& e) {
    EXPECT_EQ(e.code(), "MalformedFile");
    EXPECT_STREQ(e.what(), "x.nrrd: header line 'spacing\\xf0\\x01\\x7f' (line 4)");
  }
  // Lines, tabs and UTF-8 stay as they are (a deadlock report has lines; file names may be
  // UTF-8); the text is not shortened.
  const std::string report = "caf\xc3\xa9\n\tunit A\n" + std::string(300, 'x');
  EXPECT_EQ(vpsim::Error("Deadlock", report).what(), report);
}

TEST(Clock, PeriodsFromMhzAreExactPicoseconds) {
  EXPECT_EQ(ClockDomain::from_mhz("core", 250).period_ps(), 4000u);
  EXPECT_EQ(ClockDomain::from_mhz("mem", 133.333333).period_ps(), 7500u);
  EXPECT_EQ(ClockDomain::from_mhz("mem", 166.666667).period_ps(), 6000u);
  ClockDomain c("mem", 7500);
  EXPECT_EQ(c.time_of(4), 30000u);
  EXPECT_EQ(c.cycle_at(29999), 3u);
  EXPECT_EQ(c.cycle_at(30000), 4u);
  EXPECT_EQ(c.cycle_at_or_after(22501), 4u);
  EXPECT_EQ(c.cycle_at_or_after(22500), 3u);
  EXPECT_THROW(ClockDomain::from_mhz("x", 0), Error);
}

// A producer that pushes N items into a port, and a consumer that pops them in another
// domain; records the times of pops.
struct Producer : Clocked {
  Port<int>& out;
  int left;
  std::string n = "producer";
  Producer(Port<int>& o, int count) : out(o), left(count) {}
  const std::string& name() const override { return n; }
  bool tick(Cycle c) override {
    if (left == 0) return false;
    (void)c;  // ready at once: the port carries no latency across domains here
    if (!out.push(left, 0)) return false;
    --left;
    return true;
  }
  bool busy() const override { return left > 0; }
  void describe(std::ostream& os) const override { os << "    left " << left << "\n"; }
};

struct Consumer : Clocked {
  Port<int>& in;
  std::vector<Cycle> popped;
  bool stalled = false;
  std::string n = "consumer";
  explicit Consumer(Port<int>& i) : in(i) {}
  const std::string& name() const override { return n; }
  bool tick(Cycle c) override {
    if (stalled || !in.ready(c)) return false;
    in.pop();
    popped.push_back(c);
    return true;
  }
  Cycle next_event(Cycle now) const override {
    if (stalled || in.empty()) return stalled && !in.empty() ? now : kNever;
    return std::max(now, in.next_ready());
  }
  bool busy() const override { return !in.empty(); }
  void describe(std::ostream& os) const override { in.describe(os); }
};

TEST(ClockedDriver, TwoDomainsAndSkippedIdleEdges) {
  ClockDomain fast("fast", 1000), slow("slow", 3000);
  Port<int> p("p", 2, /*latency=*/0);
  Producer prod(p, 6);
  Consumer cons(p);
  ClockedDriver d;
  d.add(&prod, &fast);
  d.add(&cons, &slow);
  d.run();
  EXPECT_EQ(prod.left, 0);
  ASSERT_EQ(cons.popped.size(), 6u);
  // The consumer pops one per slow cycle; the producer is back-pressured meanwhile.
  for (std::size_t i = 1; i < cons.popped.size(); ++i)
    EXPECT_EQ(cons.popped[i], cons.popped[i - 1] + 1);
  EXPECT_GT(p.counters().full_refusals, 0u);
  EXPECT_EQ(p.counters().max_occupancy, 2u);
}

// A unit with work only every 100 cycles: the driver visits just those edges.
struct Periodic : Clocked {
  std::string n = "periodic";
  int left = 10, ticks = 0;
  Cycle last = 0;
  const std::string& name() const override { return n; }
  bool tick(Cycle c) override {
    ++ticks;
    last = c;
    --left;
    return true;
  }
  Cycle next_event(Cycle now) const override {
    if (left == 0) return kNever;
    Cycle want = (10 - left + 1) * 100;
    return std::max(now, want);
  }
  bool busy() const override { return left > 0; }
  void describe(std::ostream&) const override {}
};

TEST(ClockedDriver, IdleEdgesCostNothing) {
  ClockDomain clk("clk", 7500);
  Periodic p;
  ClockedDriver d;
  d.add(&p, &clk);
  Tick end = d.run();
  EXPECT_EQ(p.ticks, 10);
  EXPECT_EQ(p.last, 1000u);
  EXPECT_EQ(end, 1000u * 7500);
}

TEST(ClockedDriver, DeadlockReportNamesEveryQueue) {
  ClockDomain clk("clk", 1000);
  Port<int> p("stuck_fifo", 1);
  Producer prod(p, 3);
  Consumer cons(p);
  cons.stalled = true;
  ClockedDriver d(/*deadlock_limit=*/50);
  d.add(&prod, &clk);
  d.add(&cons, &clk);
  try {
    d.run();
    FAIL() << "expected a deadlock";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), "Deadlock");
    std::string m = e.what();
    EXPECT_NE(m.find("stuck_fifo: 1/1"), std::string::npos) << m;
    EXPECT_NE(m.find("[producer] busy"), std::string::npos) << m;
  }
}

TEST(Port, BackPressureLatencyAndCounters) {
  Port<int> p("q", 2, /*latency=*/3);
  EXPECT_TRUE(p.push(1, 10));
  EXPECT_TRUE(p.push(2, 11));
  EXPECT_FALSE(p.push(3, 11));
  EXPECT_EQ(p.counters().full_refusals, 1u);
  EXPECT_FALSE(p.ready(12));
  EXPECT_TRUE(p.ready(13));
  EXPECT_EQ(p.pop(), 1);
  EXPECT_FALSE(p.ready(13));
  EXPECT_EQ(p.next_ready(), 14u);
  EXPECT_EQ(p.pop(), 2);
  EXPECT_EQ(p.next_ready(), kNever);
  EXPECT_EQ(p.counters().pushes, 2u);
  EXPECT_EQ(p.counters().pops, 2u);
  std::ostringstream os;
  p.describe(os);
  EXPECT_NE(os.str().find("1 full refusals"), std::string::npos);
}

}  // namespace
}  // namespace vpsim
