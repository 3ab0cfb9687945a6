#include "sequencer/unit_cycles.h"

#include "sim/stats.h"

namespace vpsim::sequencer {

const char* cause_name(Cause c) {
  switch (c) {
    case Cause::Busy:
      return "busy";
    case Cause::Memory:
      return "stall_memory";
    case Cause::BufferFull:
      return "stall_buffer_full";
    case Cause::Downstream:
      return "stall_downstream";
    case Cause::SectionSwitch:
      return "stall_section_switch";
    case Cause::Upstream:
      return "stall_upstream";
    case Cause::Hazard:
      return "stall_hazard";
    case Cause::Terminated:
      return "stall_terminated";
    case Cause::Idle:
      return "idle";
    case Cause::Count:
      break;
  }
  return "?";
}

void UnitCycles::bind(StatsRegistry& r, const std::string& prefix) const {
  static const char* what[kCauses] = {"cycles doing work",
                                      "cycles stalled waiting on board memory",
                                      "cycles stalled because the buffer it fills is full",
                                      "cycles stalled because the next unit cannot accept",
                                      "cycles stalled at a section switch",
                                      "cycles stalled waiting for the unit before it",
                                      "cycles stalled on the ray-accumulator interlock",
                                      ("cycles whose examined sample positions were all of "
                                       "terminated rays"),
                                      "cycles with nothing to do"};
  for (int i = 0; i < kCauses; ++i)
    r.counter(prefix + "." + cause_name(static_cast<Cause>(i)), cycles[static_cast<std::size_t>(i)],
              "cycles", what[i]);
}

}  // namespace vpsim::sequencer
