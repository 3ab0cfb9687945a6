#include "memory/traffic/stream.h"

#include "sim/error.h"

namespace vpsim::memory {

StreamResult run_stream(MemorySystem& mem, Pattern& pattern, Cycle start) {
  StreamResult r;
  r.start = start;
  std::uint64_t addr = 0;
  bool write = false;
  bool have = pattern.next(addr, write);
  DeadlockDetector dd(1000000);
  dd.watch(&mem);
  Cycle t = start;
  while (have || mem.busy()) {
    bool sent = false;
    while (have && mem.send(addr, write, t)) {
      ++r.requests;
      sent = true;
      have = pattern.next(addr, write);
    }
    bool progress = mem.tick(t) || sent;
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
