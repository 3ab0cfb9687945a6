// mem-bench — the memory system on its own: a fixed traffic pattern through the configured
// board memory, reporting bandwidth (bytes over elapsed time, idle included), efficiency
// against peak, row-hit rate, latency, refreshes and host speed (requests per host second,
// median of repeated runs).
//
// Patterns:
//   seq     every 2x2x2 mini-block of a 256^3 16-bit volume in storage order (x fastest),
//           one BL8 burst each: 2 Mi requests
//   random  16-byte reads at uniformly random burst addresses over all of memory: 1 Mi
//   slices  32 slabs of mini-blocks along x, then y, then z of the same volume: 1.5 Mi
//
// With `store`, the memory holds data (a BoardStore): before each run the bursts the pattern
// reads are placed (untimed, outside the host time), and every read's data is checked as it
// completes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vpsim {

struct MemBenchOptions {
  std::vector<std::string> overrides;  // -p memory.key=value
  int repeats = 5;                     // host-speed runs; the figures come from the first
  std::uint64_t requests = 0;          // 0: the pattern's default size
  std::string stats_json;              // write the first run's counters here
  std::string request_trace;           // DRAMsim3-format request trace of the first run
  std::string command_trace;           // command trace of the first run
  std::string vcd;                     // waveforms of the first run (per-channel queue, cmd)
  bool store = false;                  // attach a board store and check the data read
};

struct MemBenchResult {
  std::string pattern;
  std::uint64_t requests = 0, cycles = 0, bytes = 0, refreshes_per_channel = 0;
  double gbs = 0, peak_gbs = 0, row_hit_rate = 0, mean_latency_cycles = 0;
  double min_channel_gbs = 0, max_channel_gbs = 0;
  std::vector<double> requests_per_host_second;  // one per repeat
  double median_requests_per_host_second = 0;
  std::vector<std::string> part_lines;  // slices: one line per axis
  std::string config_summary;
};

// Runs the benchmark; hw_config_path may be empty (defaults). Throws vpsim::Error.
MemBenchResult measure_mem_bench(const std::string& pattern, const std::string& hw_config_path,
                                 const MemBenchOptions& options = {});
// Runs it and prints the report; returns the process exit code.
int run_mem_bench(const std::string& pattern, const std::string& hw_config_path,
                  const MemBenchOptions& options = {});

}  // namespace vpsim
