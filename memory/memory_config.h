// MemoryConfig — the parameters of the board memory, read from the "memory" scope of a
// hardware configuration (see docs/memory.md for the full list).
#pragma once

#include <string>

#include "memory/address_map/address_map.h"
#include "memory/controller/ddr_controller.h"
#include "memory/ddr/ddr_timing.h"
#include "memory/trace/request_trace.h"

namespace vpsim {
class Params;
}

namespace vpsim::memory {

struct MemoryConfig {
  int channels = 8;
  DdrPart part = find_ddr_part("DDR-266-75E");
  int burst_length = 8;
  std::string address_map = default_address_map();
  ControllerConfig controller;
  // Refuse a refresh interval that leaves no time for a request (check_refresh_interval);
  // not a parameter: tests turn it off to reach the deadlock detectors.
  bool refuse_starved_refresh = true;
  // How a request trace is written (not a hardware parameter and no memory.* key: the
  // command line's --mem-trace-map and --mem-trace-format set it).
  RequestTrace request_trace;

  // Reads memory.* from `p` (already scoped to "memory").
  static MemoryConfig from_params(const Params& p);
  MapGeometry geometry() const;
  // Peak data rate: channels x bytes per beat x 2 beats per clock.
  double peak_gbs() const;
};

}  // namespace vpsim::memory
