#include "memory/traffic/stream.h"

#include <vector>

#include "sim/error.h"

namespace vpsim::memory {

StreamResult run_stream(MemorySystem& mem, Pattern& pattern, Cycle start,
                        const WriteData& write_data) {
  StreamResult r;
  r.start = start;
  std::uint64_t addr = 0;
  bool write = false;
  std::vector<std::uint8_t> buf(write_data ? mem.burst_bytes() : 0);
  const std::uint8_t* data = write_data ? buf.data() : nullptr;
  auto next = [&] {
    const bool h = pattern.next(addr, write);
    if (h && write && data) write_data(addr, buf.data());
    return h;
  };
  bool have = next();
  DeadlockDetector dd(1000000);
  dd.watch(&mem);
  Cycle t = start;
  while (have || mem.busy()) {
    bool sent = false;
    while (have && mem.send(addr, write, t, data)) {
      ++r.requests;
      sent = true;
      have = next();
    }
    // Progress is a request accepted or served; refresh commands alone are not.
    mem.tick(t);
    const bool progress = mem.served_last_tick() || sent;
    dd.observe(progress, mem.clock().time_of(t));
    // A slot freed this cycle lets the waiting head in at the next one.
    Cycle nt = have && mem.can_accept(addr) ? t + 1 : mem.next_event(t + 1);
    if (nt == kNever) {
      if (have || mem.busy())
        fail("Deadlock", "memory stream stalled at cycle {}\n{}", t, dd.report(0));
      break;
    }
    t = nt;
  }
  mem.sync(0);
  r.end = std::max<Cycle>(start, (mem.totals().last_data_half + 1) / 2);
  mem.sync(r.end);
  return r;
}

}  // namespace vpsim::memory
