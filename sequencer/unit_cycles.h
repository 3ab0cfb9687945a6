// UnitCycles — every core cycle of a unit falls into exactly one category: busy, stalled by a
// named cause, or idle. The categories of each unit sum to the frame's cycles.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace vpsim {
class StatsRegistry;
}

namespace vpsim::sequencer {

enum class Cause : std::uint8_t {
  Busy,
  Memory,         // waiting on board memory (data not arrived, queue or channel full)
  BufferFull,     // the on-chip buffer it writes into has no free space
  Downstream,     // the next unit cannot accept
  SectionSwitch,  // between sections (first slice not ready, no free accumulator set)
  Upstream,       // the unit before it has not produced yet
  Hazard,         // ray-accumulator read-after-write interlock
  Terminated,     // the positions examined this cycle were of terminated rays
  Idle,
  Count
};
inline constexpr int kCauses = static_cast<int>(Cause::Count);
const char* cause_name(Cause c);  // "busy", "stall_memory", ..., "idle"

struct UnitCycles {
  std::array<std::uint64_t, kCauses> cycles{};
  void add(Cause c, std::uint64_t n = 1) { cycles[static_cast<std::size_t>(c)] += n; }
  std::uint64_t operator[](Cause c) const { return cycles[static_cast<std::size_t>(c)]; }
  std::uint64_t total() const {
    std::uint64_t t = 0;
    for (auto v : cycles) t += v;
    return t;
  }
  void bind(StatsRegistry& r, const std::string& prefix) const;
};

}  // namespace vpsim::sequencer
