// The memory system as a Clocked unit in its own clock domain, fed through a bounded port
// by a requester in the 250 MHz core domain, driven by sim/'s multi-domain driver.
#include <gtest/gtest.h>

#include "memory/memory_system.h"
#include "sim/clocked.h"
#include "sim/port.h"

namespace vpsim::memory {
namespace {

// Core side: pushes one read address per core cycle while the port has room.
struct Requester final : Clocked {
  Port<std::uint64_t>& out;
  std::uint64_t next = 0, end;
  std::string n = "requester";
  Requester(Port<std::uint64_t>& o, std::uint64_t count) : out(o), end(count * 16) {}
  const std::string& name() const override { return n; }
  bool tick(Cycle) override {
    if (next == end || !out.push(next, 0)) return false;
    next += 16;
    return true;
  }
  Cycle next_event(Cycle now) const override { return next == end ? kNever : now; }
  bool busy() const override { return next != end; }
  void describe(std::ostream& os) const override {
    os << "    next 0x" << std::hex << next << std::dec << "\n";
  }
};

// Memory side: moves at most one request per memory cycle from the port into the memory,
// then ticks the memory.
struct MemoryUnit final : Clocked {
  Port<std::uint64_t>& in;
  MemorySystem& mem;
  std::uint64_t ticks = 0;
  MemoryUnit(Port<std::uint64_t>& i, MemorySystem& m) : in(i), mem(m) {}
  const std::string& name() const override { return mem.name(); }
  bool tick(Cycle c) override {
    ++ticks;
    bool p = false;
    if (!in.empty() && mem.send(in.front(), false, c)) in.pop(), p = true;
    return mem.tick(c) || p;
  }
  Cycle next_event(Cycle now) const override { return in.empty() ? mem.next_event(now) : now; }
  bool busy() const override { return !in.empty() || mem.busy(); }
  void describe(std::ostream& os) const override {
    in.describe(os);
    mem.describe(os);
  }
};

TEST(MemoryClocking, CoreDomainRequesterDrivesMemoryDomain) {
  ClockDomain core = ClockDomain::from_mhz("core", 250);
  MemoryConfig cfg;
  MemorySystem mem(cfg);
  Port<std::uint64_t> port("core_to_memory", 8);
  Requester req(port, 20000);
  MemoryUnit mu(port, mem);
  ClockedDriver d;
  d.add(&req, &core);
  d.add(&mu, &mem.clock());
  Tick end = d.run();
  mem.sync(mem.clock().cycle_at(end));
  EXPECT_EQ(mem.totals().reads, 20000u);
  // One request per memory cycle enters, at most; the bursts take 4 cycles of a channel
  // each, 8 channels: the port, not the DDR, limits this stream to 1 burst per cycle.
  const Cycle cycles = mem.clock().cycle_at(end);
  EXPECT_GE(cycles, 19999u);  // the last request enters at cycle 19999
  EXPECT_LE(cycles, 20000u + 200u);
  EXPECT_GT(port.counters().full_refusals, 0u);  // the 250 MHz side is back-pressured
  EXPECT_LE(mu.ticks, cycles + 1);
}

}  // namespace
}  // namespace vpsim::memory
