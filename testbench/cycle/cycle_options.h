// The options of `vpsim render --mode cycle` (part of the CLI's RenderArgs) and their
// registration on a CLI11 command.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace vpsim {

struct CycleOptions {
  std::string hw_config;                  // -c HW.yaml ("" = defaults)
  std::vector<std::string> hw_overrides;  // --hw key=value
  std::string stats_json;                 // --stats
  std::string vcd;                        // --vcd
  std::string vcd_window;                 // --vcd-window START:END (core cycles)
  std::string mem_trace;                  // --mem-trace (DRAMsim3 request trace of the frame)
  std::string mem_trace_map = "physical";     // --mem-trace-map physical | linear
  std::string mem_trace_format = "dramsim3";  // --mem-trace-format dramsim3 | ramulator2
  std::string record;                     // --record (the frame's command stream)
  std::string replay;                     // vpsim replay STREAM: run this recorded stream
  bool quiet = false;
  bool progress = true;  // progress by section, only when stdout is a terminal
};

// Registers --stats, --vcd, --vcd-window, --mem-trace (-map, -format) and --hw on `cmd`, stored in `o`
// (-c and -q are the render command's own options).
void add_cycle_options(CLI::App& cmd, CycleOptions& o);

}  // namespace vpsim
