#include "testbench/membench/mem_bench.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <memory>
#include <ranges>

#include "memory/memory_system.h"
#include "memory/traffic/stream.h"
#include "sim/error.h"
#include "sim/params.h"
#include "sim/stats.h"
#include "sim/vcd.h"

namespace vpsim {

namespace {

using namespace vpsim::memory;

// The pattern of one run, over a fresh memory system.
struct Run {
  std::unique_ptr<MemorySystem> mem;
  std::unique_ptr<BlockLayout> layout;
  std::vector<std::unique_ptr<Pattern>> parts;  // run back to back
};

Run make_run(const MemoryConfig& cfg, const std::string& pattern, std::uint64_t requests) {
  Run r;
  r.mem = std::make_unique<MemorySystem>(cfg);
  const std::uint64_t burst = r.mem->burst_bytes();
  if (pattern == "seq" || pattern == "slices") {
    r.layout = make_block_layout("skewed", r.mem->map(), volume_grid(256, 256, 256, 16), 0);
    if (pattern == "seq") {
      const int slab_blocks = 128 * 128;
      int slabs = requests ? static_cast<int>((requests + slab_blocks - 1) / slab_blocks) : 128;
      r.parts.push_back(std::make_unique<SlicePattern>(*r.layout, 2, 0, slabs));
    } else {
      int slabs =
          requests ? static_cast<int>(std::max<std::uint64_t>(1, requests / (3 * 16384))) : 32;
      for (int axis = 0; axis < 3; ++axis)
        r.parts.push_back(std::make_unique<SlicePattern>(*r.layout, axis, 48, slabs));
    }
  } else if (pattern == "random") {
    r.parts.push_back(std::make_unique<RandomPattern>(r.mem->map().geometry().total_bytes(), burst,
                                                      requests ? requests : (1u << 20)));
  } else {
    fail("BadParam", "unknown mem-bench pattern '{}' (seq, random, slices)", pattern);
  }
  return r;
}

MemoryConfig load_config(const std::string& path, const MemBenchOptions& opt) {
  Params p = path.empty() ? Params() : Params::from_yaml_file(path);
  for (const auto& o : opt.overrides) p.set_override(o);
  MemoryConfig cfg = MemoryConfig::from_params(p.scope("memory"));
  // Only the memory section belongs to mem-bench; any other section is someone else's.
  std::vector<std::string> bad;
  for (const auto& k : p.unused_keys())
    if (k.rfind("memory.", 0) == 0) bad.push_back(k);
  if (!bad.empty()) fail("UnknownKey", "unknown or unread key(s): {}", fmt::join(bad, ", "));
  return cfg;
}

// The data of the burst at `addr` (`n` bytes) in a run with a store.
void burst_data(std::uint64_t addr, std::uint8_t* out, std::size_t n) {
  for (std::size_t i = 0; i < n; i += 8) {
    const std::uint64_t w = addr ^ (std::uint64_t(i + 1) * 0x9E3779B97F4A7C15ull);
    std::memcpy(out + i, &w, std::min<std::size_t>(8, n - i));
  }
}

// Places the data of every burst the run's patterns read (a second copy of the patterns),
// and checks each completed read against it.
void attach_checked_store(Run& run, const MemoryConfig& cfg, const std::string& pattern,
                          std::uint64_t requests) {
  MemorySystem& mem = *run.mem;
  mem.attach_store();
  const std::size_t burst = mem.burst_bytes();
  std::vector<std::uint8_t> buf(burst);
  Run place = make_run(cfg, pattern, requests);
  for (auto& p : place.parts) {
    std::uint64_t addr = 0;
    bool write = false;
    while (p->next(addr, write))
      if (!write) {
        burst_data(addr, buf.data(), burst);
        mem.poke(addr, buf.data(), burst);
      }
  }
  mem.set_completion_callback([burst, buf](const Completion& c) mutable {
    if (c.write) return;
    burst_data(c.addr, buf.data(), burst);
    if (std::memcmp(buf.data(), c.data, burst) != 0)
      fail("DataMismatch", "read 0x{:x} (id {}) did not return the data placed there", c.addr,
           c.id);
  });
}

}  // namespace

MemBenchResult measure_mem_bench(const std::string& pattern, const std::string& hw_config_path,
                                 const MemBenchOptions& opt) {
  const MemoryConfig cfg = load_config(hw_config_path, opt);
  MemBenchResult res;
  res.pattern = pattern;
  res.peak_gbs = cfg.peak_gbs();
  res.config_summary =
      fmt::format("{} x {} (x{}), BL{}, {} / {} page, map {}, queue {}, refresh {}", cfg.channels,
                  cfg.part.name, cfg.part.width_bits, cfg.burst_length, cfg.controller.scheduler,
                  cfg.controller.row_policy, cfg.address_map, cfg.controller.queue_depth,
                  cfg.controller.refresh ? "on" : "off");
  if (opt.store) res.config_summary += ", store on (data checked)";
  for (int rep = 0; rep < std::max(1, opt.repeats); ++rep) {
    Run run = make_run(cfg, pattern, opt.requests);
    if (opt.store) attach_checked_store(run, cfg, pattern, opt.requests);
    std::ofstream req_os, cmd_os;
    if (rep == 0 && !opt.request_trace.empty()) {
      req_os.open(opt.request_trace);
      if (!req_os) fail("CantWrite", "cannot write '{}'", opt.request_trace);
      run.mem->set_request_trace(&req_os);
    }
    if (rep == 0 && !opt.command_trace.empty()) {
      cmd_os.open(opt.command_trace);
      if (!cmd_os) fail("CantWrite", "cannot write '{}'", opt.command_trace);
      run.mem->set_command_trace(&cmd_os);
    }
    std::unique_ptr<VcdWriter> vcd;
    if (rep == 0 && !opt.vcd.empty()) {
      vcd = std::make_unique<VcdWriter>(opt.vcd);
      run.mem->attach_vcd(*vcd);
    }
    StatsRegistry reg;
    run.mem->bind_stats(reg);
    auto t0 = std::chrono::steady_clock::now();
    StreamResult total;
    Cycle t = 0;
    static const char* kAxis[3] = {"x", "y", "z"};
    std::vector<std::string> lines;
    for (std::size_t i = 0; i < run.parts.size(); ++i) {
      StatsSnapshot before = rep == 0 ? reg.snapshot() : StatsSnapshot{};
      StreamResult s = opt.store ? run_stream(*run.mem, *run.parts[i], t,
                                              [&](std::uint64_t a, std::uint8_t* out) {
                                                burst_data(a, out, run.mem->burst_bytes());
                                              })
                                 : run_stream(*run.mem, *run.parts[i], t);
      total.requests += s.requests;
      t = s.end;
      if (rep == 0 && run.parts.size() > 1) {
        StatsSnapshot d = reg.snapshot() - before;
        lines.push_back(
            fmt::format("{}-slabs: {:.4f} GB/s = {:.2f}% of peak, row-hit rate {:.4f}",
                        kAxis[i % 3], reg.formula_value(d, "memory.total.bandwidth"),
                        100.0 * reg.formula_value(d, "memory.total.bandwidth") / cfg.peak_gbs(),
                        reg.formula_value(d, "memory.total.row_hit_rate")));
      }
    }
    if (rep == 0) res.part_lines = lines;
    total.end = t;
    double host = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.requests_per_host_second.push_back(double(total.requests) / host);
    if (rep > 0) continue;
    // Figures of the first run.
    StatsSnapshot s = reg.snapshot();
    const auto& tot = run.mem->totals();
    res.requests = total.requests;
    res.cycles = total.elapsed();
    res.bytes = tot.bytes_read + tot.bytes_written;
    res.gbs = reg.formula_value(s, "memory.total.bandwidth");
    res.row_hit_rate = reg.formula_value(s, "memory.total.row_hit_rate");
    res.mean_latency_cycles = reg.formula_value(s, "memory.total.mean_latency");
    res.refreshes_per_channel = run.mem->channel_counters(0).refreshes;
    res.min_channel_gbs = 1e30;
    for (int c = 0; c < cfg.channels; ++c) {
      double g = reg.formula_value(s, fmt::format("memory.ch{}.bandwidth", c));
      res.min_channel_gbs = std::min(res.min_channel_gbs, g);
      res.max_channel_gbs = std::max(res.max_channel_gbs, g);
    }
    if (!opt.stats_json.empty()) reg.write_json(opt.stats_json, s);
  }
  auto v = res.requests_per_host_second;
  std::sort(v.begin(), v.end());
  res.median_requests_per_host_second = v[v.size() / 2];
  return res;
}

int run_mem_bench(const std::string& pattern, const std::string& hw_config_path,
                  const MemBenchOptions& opt) {
  MemBenchResult r = measure_mem_bench(pattern, hw_config_path, opt);
  fmt::print("mem-bench {}: {}\n", r.pattern, r.config_summary);
  fmt::print("  requests      {} bursts, {} bytes in {} memory cycles\n", r.requests, r.bytes,
             r.cycles);
  fmt::print(
      "  bandwidth     {:.4f} GB/s = {:.2f}% of peak {:.4f} GB/s (per channel {:.4f}..{:.4f})\n",
      r.gbs, 100.0 * r.gbs / r.peak_gbs, r.peak_gbs, r.min_channel_gbs, r.max_channel_gbs);
  fmt::print("  row-hit rate  {:.4f}; mean latency {:.2f} cycles; {} refreshes per channel\n",
             r.row_hit_rate, r.mean_latency_cycles, r.refreshes_per_channel);
  for (const auto& l : r.part_lines) fmt::print("  {}\n", l);
  fmt::print("  host speed    {:.2f} M requests/s (median of {}: {:.2f})\n",
             r.median_requests_per_host_second * 1e-6, r.requests_per_host_second.size(),
             fmt::join(r.requests_per_host_second |
                           std::views::transform([](double x) { return x * 1e-6; }),
                       ", "));
  return 0;
}

}  // namespace vpsim
