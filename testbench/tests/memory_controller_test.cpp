// Exact DDR command sequences produced by the channel controller for small scripted
// request streams: schedulers, row policies, read/write turnaround, bank overlap, refresh,
// and event-driven idling.
#include <gtest/gtest.h>

#include <sstream>

#include "memory/controller/ddr_controller.h"

namespace vpsim::memory {
namespace {

struct Req {
  bool write;
  int bank, row, col;
  Cycle at = 0;
};

// Runs one channel on -75E BL8 and returns its command trace (without the channel field).
std::string run(const std::vector<Req>& reqs, ControllerConfig cfg, Cycle until = 200,
                const std::string& part = "DDR-266-75E", int* ticks = nullptr) {
  DdrController c(0, find_ddr_part(part), 8, cfg);
  std::ostringstream os;
  c.set_command_trace(&os);
  std::size_t next = 0;
  int n = 0;
  for (Cycle t = 0; t <= until;) {
    while (next < reqs.size() && reqs[next].at <= t) {
      MemRequest r;
      r.id = next;
      r.write = reqs[next].write;
      r.arrive = t;
      r.loc = {0, reqs[next].bank, reqs[next].row, reqs[next].col};
      EXPECT_TRUE(c.enqueue(r, t));
      ++next;
    }
    if (t >= c.next_event()) {
      c.tick(t);
      ++n;
    }
    Cycle nt = c.next_event();
    if (next < reqs.size()) nt = std::min(nt, reqs[next].at);
    t = std::max(t + 1, nt);
  }
  if (ticks) *ticks = n;
  // Drop the channel column ("cycle cmd ch bank row col" -> "cycle cmd bank row col").
  std::istringstream in(os.str());
  std::string line, out;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string cyc, cmd, ch, bank, row, col;
    l >> cyc >> cmd >> ch >> bank >> row >> col;
    out += cyc + " " + cmd + " " + bank + " " + row + " " + col + "\n";
  }
  return out;
}

ControllerConfig cfg(const char* sched, const char* policy, bool refresh = false) {
  ControllerConfig c;
  c.scheduler = sched;
  c.row_policy = policy;
  c.refresh = refresh;
  return c;
}

TEST(Controller, RowHitsBackToBackThenConflict) {
  std::vector<Req> r = {{false, 0, 1, 0}, {false, 0, 1, 8}, {false, 0, 1, 16}, {false, 0, 2, 0}};
  EXPECT_EQ(run(r, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 RD 0 1 8\n10 RD 0 1 16\n"
            "14 PRE 0 1 0\n16 ACT 0 2 0\n18 RD 0 2 0\n");
  // Closed page: the last access to row 1 auto-precharges; ACT waits BL/2 + tRP after it.
  EXPECT_EQ(run(r, cfg("fr-fcfs", "closed")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 RD 0 1 8\n10 RDA 0 1 16\n16 ACT 0 2 0\n18 RDA 0 2 0\n");
}

TEST(Controller, FrFcfsServesHitsFirstFcfsKeepsOrder) {
  std::vector<Req> r = {{false, 0, 1, 0}, {false, 0, 2, 0}, {false, 0, 1, 8}};
  EXPECT_EQ(run(r, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 RD 0 1 8\n10 PRE 0 1 0\n12 ACT 0 2 0\n14 RD 0 2 0\n");
  EXPECT_EQ(run(r, cfg("fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 PRE 0 1 0\n8 ACT 0 2 0\n10 RD 0 2 0\n"
            "14 PRE 0 2 0\n16 ACT 0 1 0\n18 RD 0 1 8\n");
}

TEST(Controller, ReadWriteTurnaround) {
  // Write -> read: WL + BL/2 + tWTR = 6; read -> write: CL + BL/2 = 6 at CL2, 7 at CL2.5.
  EXPECT_EQ(run({{true, 0, 1, 0}, {false, 0, 1, 8}}, cfg("fcfs", "open")),
            "0 ACT 0 1 0\n2 WR 0 1 0\n8 RD 0 1 8\n");
  EXPECT_EQ(run({{false, 0, 1, 0}, {true, 0, 1, 8}}, cfg("fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n8 WR 0 1 8\n");
  EXPECT_EQ(run({{false, 0, 1, 0}, {true, 0, 1, 8}}, cfg("fcfs", "open"), 200, "DDR-333-6T"),
            "0 ACT 0 1 0\n3 RD 0 1 0\n10 WR 0 1 8\n");
  // Write then precharge: WL + BL/2 + tWR = 7 after WR.
  EXPECT_EQ(run({{true, 0, 1, 0}, {true, 0, 2, 0}}, cfg("fcfs", "open")),
            "0 ACT 0 1 0\n2 WR 0 1 0\n9 PRE 0 1 0\n11 ACT 0 2 0\n13 WR 0 2 0\n");
}

TEST(Controller, BanksOverlapUnderFrFcfs) {
  std::vector<Req> r = {{false, 0, 1, 0}, {false, 1, 1, 0}, {false, 2, 5, 0}};
  // ACTs tRRD apart while the data bus streams; reads every BL/2 = 4 clocks.
  EXPECT_EQ(run(r, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n3 ACT 1 1 0\n5 ACT 2 5 0\n6 RD 1 1 0\n10 RD 2 5 0\n");
}

TEST(Controller, RefreshAtTrefiClosesRowsAndIdleCostsNothing) {
  // An open row at refresh time: PRECHARGE ALL, tRP, REFRESH; the next ACT waits tRFC.
  std::string t =
      run({{false, 0, 1, 0}, {false, 0, 1, 8, 1045}}, cfg("fr-fcfs", "open", true), 1100);
  EXPECT_EQ(t,
            "0 ACT 0 1 0\n2 RD 0 1 0\n1040 PREA 0 0 0\n1042 REF 0 0 0\n"
            "1052 ACT 0 1 0\n1054 RD 0 1 8\n");
  int ticks = 0;
  std::string idle = run({}, cfg("fr-fcfs", "open", true), 10 * 1040, "DDR-266-75E", &ticks);
  EXPECT_EQ(std::count(idle.begin(), idle.end(), '\n'), 10);
  EXPECT_LE(ticks, 20);  // two wake-ups per refresh, none in between
}

}  // namespace
}  // namespace vpsim::memory
