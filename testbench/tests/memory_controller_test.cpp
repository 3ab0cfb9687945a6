// Exact DDR command sequences produced by the channel controller for small scripted
// request streams: schedulers, row policies, read/write turnaround, bank overlap, refresh,
// same-burst order, and event-driven idling.
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "memory/controller/ddr_controller.h"

namespace vpsim::memory {
namespace {

struct Req {
  bool write;
  int bank, row, col;
  Cycle at = 0;
};

// A byte address that is the same for two requests exactly when they address the same
// BL8 burst (16 bytes): bank, row and column / 8 (the controller orders requests to one
// burst by address).
std::uint64_t burst_addr(const Req& r) {
  return ((std::uint64_t(r.row) * 4 + std::uint64_t(r.bank)) * 4096 + std::uint64_t(r.col / 8)) *
         16;
}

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
      r.addr = burst_addr(reqs[next]);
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

// Like run(), but an arrival that finds the queue full waits and retries every cycle.
std::string run_backpressured(const std::vector<Req>& reqs, const ControllerConfig& cfg,
                              Cycle until) {
  DdrController c(0, find_ddr_part("DDR-266-75E"), 8, cfg);
  std::ostringstream os;
  c.set_command_trace(&os);
  std::size_t next = 0;
  for (Cycle t = 0; t <= until; ++t) {
    while (next < reqs.size() && reqs[next].at <= t) {
      MemRequest r;
      r.id = next;
      r.addr = burst_addr(reqs[next]);
      r.write = reqs[next].write;
      r.arrive = t;
      r.loc = {0, reqs[next].bank, reqs[next].row, reqs[next].col};
      if (!c.enqueue(r, t)) break;
      ++next;
    }
    if (t >= c.next_event()) c.tick(t);
  }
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

TEST(Controller, SameBurstKeepsReadWriteOrder) {
  // After RD col 0, a read is ready 4 clocks later (RD-RD) and a write 6 (RD-WR), so FR-FCFS
  // serves a younger read first. Not to the same burst: read after write waits for the
  // write (WR-RD 6 clocks later), and it reads the written data.
  const std::vector<Req> raw = {{false, 0, 1, 0}, {true, 0, 1, 8}, {false, 0, 1, 8}};
  EXPECT_EQ(run(raw, cfg("fr-fcfs", "open")), "0 ACT 0 1 0\n2 RD 0 1 0\n8 WR 0 1 8\n14 RD 0 1 8\n");
  // The same with the read to another burst: the younger read overtakes the write.
  const std::vector<Req> other = {{false, 0, 1, 0}, {true, 0, 1, 8}, {false, 0, 1, 16}};
  EXPECT_EQ(run(other, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 RD 0 1 16\n12 WR 0 1 8\n");
  // Write after read: after WR col 0 a write is ready in 4 clocks, a read in 6; the younger
  // write to the burst the read reads waits for it (the read gets the old data).
  const std::vector<Req> war = {{true, 0, 1, 0}, {false, 0, 1, 8}, {true, 0, 1, 8}};
  EXPECT_EQ(run(war, cfg("fr-fcfs", "open")), "0 ACT 0 1 0\n2 WR 0 1 0\n8 RD 0 1 8\n14 WR 0 1 8\n");
  const std::vector<Req> war_other = {{true, 0, 1, 0}, {false, 0, 1, 8}, {true, 0, 1, 16}};
  EXPECT_EQ(run(war_other, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 WR 0 1 0\n6 WR 0 1 16\n12 RD 0 1 8\n");
  // A chain: W, R, W, R to one burst behind a read of another burst stays in order; a
  // read of a third burst may pass them all.
  const std::vector<Req> chain = {{false, 0, 1, 0}, {true, 0, 1, 8},  {false, 0, 1, 8},
                                  {true, 0, 1, 8},  {false, 0, 1, 8}, {false, 0, 1, 24}};
  EXPECT_EQ(run(chain, cfg("fr-fcfs", "open")),
            "0 ACT 0 1 0\n2 RD 0 1 0\n6 RD 0 1 24\n12 WR 0 1 8\n18 RD 0 1 8\n24 WR 0 1 8\n"
            "30 RD 0 1 8\n");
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

// A reference controller that decides afresh every cycle, written straight from the rules:
// refresh first (PREA, then REF); then, among requests whose next command the device allows
// now, FR-FCFS takes the oldest row hit, else the oldest; FCFS only the oldest. A PRE that
// would close a row queued requests still hit is held back under FR-FCFS; the closed policy
// auto-precharges the last queued access to a row. A request never overtakes an older one
// of the other kind (read vs write) to the same burst. The planning controller must issue
// exactly the same commands.
std::string reference(const std::vector<Req>& reqs, const ControllerConfig& cfg, Cycle until) {
  const DdrPart& part = find_ddr_part("DDR-266-75E");
  DdrDevice dev(part, 8);
  std::vector<Req> q;
  std::size_t next = 0;
  Cycle due = cfg.refresh ? Cycle(part.trefi) : kNever;
  const bool fr = cfg.scheduler == "fr-fcfs";
  std::string out;
  auto hits_of = [&](int bank, int row) {
    int n = 0;
    for (const Req& r : q) n += r.bank == bank && r.row == row;
    return n;
  };
  auto waits = [&](std::size_t i) {
    for (std::size_t j = 0; j < i; ++j)
      if (q[j].write != q[i].write && burst_addr(q[j]) == burst_addr(q[i])) return true;
    return false;
  };
  auto emit = [&](Cycle t, DdrCmd c, int b, int r, int col) {
    out += std::to_string(t) + " " + to_string(c) + " " + std::to_string(b) + " " +
           std::to_string(r) + " " + std::to_string(col) + "\n";
  };
  for (Cycle t = 0; t <= until; ++t) {
    while (next < reqs.size() && reqs[next].at <= t && q.size() < std::size_t(cfg.queue_depth))
      q.push_back(reqs[next++]);
    if (t >= due) {
      if (dev.open_banks() > 0) {
        if (dev.earliest(DdrCmd::PREA, 0) <= t)
          dev.issue(DdrCmd::PREA, 0, 0, t), emit(t, DdrCmd::PREA, 0, 0, 0);
      } else if (dev.earliest(DdrCmd::REF, 0) <= t) {
        dev.issue(DdrCmd::REF, 0, 0, t), emit(t, DdrCmd::REF, 0, 0, 0);
        due += Cycle(part.trefi);
      }
      continue;
    }
    int pick = -1;
    DdrCmd pick_cmd = DdrCmd::ACT;
    const std::size_t n = fr ? q.size() : std::min<std::size_t>(1, q.size());
    for (std::size_t i = 0; i < n; ++i) {
      const Req& r = q[i];
      if (waits(i)) continue;
      const int open = dev.open_row(r.bank);
      DdrCmd c = open == r.row ? (r.write ? DdrCmd::WR : DdrCmd::RD)
                               : (open < 0 ? DdrCmd::ACT : DdrCmd::PRE);
      if (c == DdrCmd::PRE && fr && hits_of(r.bank, open) > 0) continue;
      if (dev.earliest(c, r.bank) > t) continue;
      const bool hit = is_column(c);
      if (hit && fr) {
        pick = int(i), pick_cmd = c;
        break;
      }
      if (pick < 0) pick = int(i), pick_cmd = c;
    }
    if (pick < 0) continue;
    Req r = q[std::size_t(pick)];
    if (pick_cmd == DdrCmd::PRE) {
      emit(t, pick_cmd, r.bank, dev.open_row(r.bank), 0);
      dev.issue(pick_cmd, r.bank, r.row, t);
      continue;
    }
    if (pick_cmd == DdrCmd::ACT) {
      dev.issue(pick_cmd, r.bank, r.row, t), emit(t, pick_cmd, r.bank, r.row, 0);
      continue;
    }
    if (cfg.row_policy == "closed" && hits_of(r.bank, r.row) == 1)
      pick_cmd = r.write ? DdrCmd::WRA : DdrCmd::RDA;
    dev.issue(pick_cmd, r.bank, r.row, t), emit(t, pick_cmd, r.bank, r.row, r.col);
    q.erase(q.begin() + pick);
  }
  return out;
}

TEST(Controller, PlanningMatchesDecidingEveryCycle) {
  std::mt19937 rng(7);
  // Bursty mixed traffic over 4 banks x 6 rows x 64 bursts, then over 4 x 2 x 4 bursts
  // (requests to one burst queued together: the same-burst order matters often); 30%
  // writes, queue of 8, refresh on.
  for (int bursts : {64, 4})
    for (const char* sched : {"fr-fcfs", "fcfs"})
      for (const char* policy : {"open", "closed"}) {
        const int rows = bursts == 64 ? 6 : 2;
        std::vector<Req> reqs;
        Cycle at = 0;
        for (int i = 0; i < 3000; ++i) {
          at += (rng() % 4 == 0) ? rng() % 12 : 0;
          reqs.push_back({rng() % 10 < 3, int(rng() % 4), int(rng() % std::uint32_t(rows)),
                          int(rng() % std::uint32_t(bursts)) * 8, at});
        }
        ControllerConfig c = cfg(sched, policy, true);
        c.queue_depth = 8;
        const Cycle until = 40000;
        std::string ref = reference(reqs, c, until);
        std::string dut = run_backpressured(reqs, c, until);
        // Every request was served well before the end.
        std::istringstream lines(dut);
        std::string cyc, cmd, rest;
        int columns = 0;
        while (lines >> cyc >> cmd && std::getline(lines, rest))
          columns += cmd.rfind("RD", 0) == 0 || cmd.rfind("WR", 0) == 0;
        EXPECT_EQ(columns, 3000) << sched << " " << policy << " " << bursts;
        EXPECT_GT(std::count(ref.begin(), ref.end(), '\n'), 4000) << sched << " " << policy;
        // On a mismatch, report the first differing line rather than both traces.
        const std::size_t first = std::size_t(
            std::mismatch(dut.begin(), dut.end(), ref.begin(), ref.end()).first - dut.begin());
        const std::size_t from = first == 0 ? 0 : dut.rfind('\n', first - 1) + 1;
        auto line_at = [from](const std::string& t) {
          return t.substr(from, t.find('\n', from) - from);
        };
        EXPECT_TRUE(dut == ref) << sched << " " << policy << " " << bursts
                                << ": traces differ from line "
                                << std::count(dut.begin(), dut.begin() + std::ptrdiff_t(from),
                                              '\n') +
                                       1
                                << ": '" << line_at(dut) << "' vs '" << line_at(ref) << "'";
      }
}

}  // namespace
}  // namespace vpsim::memory
