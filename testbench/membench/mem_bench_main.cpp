// vpsim-mem-bench — standalone front end of mem-bench (the same as `vpsim mem-bench`).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "sim/error.h"
#include "testbench/membench/mem_bench.h"

int main(int argc, char** argv) {
  CLI::App app{"vpsim-mem-bench: the board memory on its own (see docs/memory.md)"};
  std::string pattern = "seq", hw;
  vpsim::MemBenchOptions opt;
  app.add_option("--pattern", pattern, "Traffic: seq | random | slices")
      ->check(CLI::IsMember({"seq", "random", "slices"}))
      ->default_val("seq");
  app.add_option("-c,--config", hw, "Hardware configuration YAML (memory: section)");
  app.add_option("-p,--param", opt.overrides, "Override memory.key=value");
  app.add_option("--repeats", opt.repeats, "Runs for the host-speed median")->default_val(5);
  app.add_option("--requests", opt.requests, "Requests per run (0 = pattern default)");
  app.add_option("--stats", opt.stats_json, "Write counters of the first run as JSON");
  app.add_option("--mem-trace", opt.request_trace, "DRAMsim3-format request trace");
  app.add_option("--cmd-trace", opt.command_trace, "DDR command trace");
  app.add_option("--vcd", opt.vcd, "Waveforms (per-channel queue, command, bank, row)");
  app.add_flag("--store", opt.store, "Hold data (board store); check every read's data");
  CLI11_PARSE(app, argc, argv);
  try {
    return vpsim::run_mem_bench(pattern, hw, opt);
  } catch (const vpsim::Error& e) {
    fmt::print(stderr, "vpsim-mem-bench: error [{}]: {}\n", e.code(), e.what());
    return 2;
  }
}
