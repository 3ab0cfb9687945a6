// run_stream — drives a MemorySystem with a Pattern as fast as back-pressure allows: each
// cycle the requester sends in order until a channel queue refuses (the head waits, as an
// in-order requester does), then the memory ticks; idle cycles are skipped. With a store
// attached, `write_data` fills each write's burst (called once per write, before it is sent).
#pragma once

#include <cstdint>
#include <functional>

#include "memory/memory_system.h"
#include "memory/traffic/pattern.h"

namespace vpsim::memory {

struct StreamResult {
  std::uint64_t requests = 0;
  Cycle start = 0;
  Cycle end = 0;  // cycle by which the last data burst has left the bus
  Cycle elapsed() const { return end - start; }
};

// Fills `out` (burst_bytes()) with the data of a write to `addr`.
using WriteData = std::function<void(std::uint64_t addr, std::uint8_t* out)>;

// Runs until the pattern is exhausted and every request has completed; leaves the memory
// counters synced to the end cycle.
StreamResult run_stream(MemorySystem& mem, Pattern& pattern, Cycle start = 0,
                        const WriteData& write_data = {});

}  // namespace vpsim::memory
