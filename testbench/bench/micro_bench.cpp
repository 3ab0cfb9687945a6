// Microbenchmarks of the cycle tier's hot code, with Google Benchmark: the stage functions
// the SampleStepper calls per sample (cell weights, compositing), the timed pipelines
// (pipelines::TimedPipelines: one advance() and up to one issue() per pipeline per cycle) and
// the DDR controller (memory::MemorySystem serving a stream of read bursts). Run by the
// `bench` target (cmake --build build --target bench), never by the test suite: these are
// host-speed figures, not checks. Each reports items per CPU second (samples, tokens or
// requests); docs/performance.md "Microbenchmarks" has the table.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "memory/memory_config.h"
#include "memory/memory_system.h"
#include "pipelines/compositor.h"
#include "pipelines/interpolate.h"
#include "pipelines/timed/timed_pipelines.h"

namespace {

using namespace vpsim;

// Cell index and weight of a stream of DDA positions (20 fraction bits, 12-bit weights, as
// the default datapath), as issue() computes per sample along x and y.
void BM_CellWeight(benchmark::State& state) {
  int pf = 20, wb = 12, n = 256;
  // Opaque to the optimiser, as the host's registers are to issue().
  benchmark::DoNotOptimize(pf);
  benchmark::DoNotOptimize(wb);
  benchmark::DoNotOptimize(n);
  const std::int64_t step = (std::int64_t{1} << pf) * 9 / 10;  // 0.9 voxel per sample
  std::int64_t pos = 0;
  for (auto _ : state) {
    const pipelines::CellWeight c = pipelines::cell_weight(pos, pf, wb, n);
    benchmark::DoNotOptimize(c);
    pos += step;
    if (pos > (std::int64_t{n - 1} << pf)) pos = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CellWeight);

// Front-to-back opacity-weighted compositing of one sample into a ray accumulator (U1.16),
// the compositor's function at the granted accumulator read.
void BM_Composite(benchmark::State& state) {
  pipelines::CompositorConfig k;  // front to back, weighted, first-non-zero depth, no ERT
  pipelines::RayAccumulator acc;
  pipelines::Rgba c{{30000, 20000, 10000, 3000}};
  benchmark::DoNotOptimize(k);  // the host's registers: not constants to the optimiser
  benchmark::DoNotOptimize(c);
  std::int64_t depth = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pipelines::composite(acc, c, depth, k));
    if (acc.c[3] > 60000) acc = pipelines::RayAccumulator{};  // a fresh ray
    ++depth;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Composite);

// The timed pipelines: `pipelines` pipelines of the shaded scene's stages (latencies of the
// default configuration's stage list: interpolation 2, gradient 3, classification 2,
// opacity_correction 1, shading 4, compositing 2), 2 x 8 accumulator banks; every cycle one
// advance() and an issue() into each pipeline that accepts, tokens on consecutive rays
// (consecutive banks). Items: tokens issued.
void BM_TimedPipelines(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<pipelines::StageSpec> st = {{"interpolation", 2}, {"gradient", 3},
                                          {"classification", 2}, {"opacity_correction", 1},
                                          {"shading", 4}, {"compositing", 2}};
  const int compositor = static_cast<int>(st.size()) - 1;
  pipelines::TimedPipelines pipes(n, st, compositor, 16);
  std::uint64_t seq = 0, granted = 0, retired = 0;
  for (auto _ : state) {
    pipes.advance([&](pipelines::Token&) { ++granted; }, [&](const pipelines::Token&) { ++retired; });
    for (int p = 0; p < n; ++p) {
      if (!pipes.can_accept(p)) continue;
      pipelines::Token t;
      t.seq = seq;
      t.ray = static_cast<std::uint32_t>(seq & 4095);
      t.bank = static_cast<std::uint32_t>(seq & 7);
      pipes.issue(p, t);
      ++seq;
    }
  }
  benchmark::DoNotOptimize(granted);
  benchmark::DoNotOptimize(retired);
  state.SetItemsProcessed(static_cast<std::int64_t>(seq));
  state.counters["cycles"] = static_cast<double>(state.iterations());
}
BENCHMARK(BM_TimedPipelines)->Arg(1)->Arg(4)->Arg(8);

// The DDR controller: read bursts at consecutive burst addresses (the VoxelStepper's pattern
// inside a slab), sent whenever the channel's queue has room, the memory ticked only at its
// next event (idle cycles skipped). Default board: 8 channels of DDR-266-75E, FR-FCFS, open
// rows. Items: read bursts completed.
void BM_DdrSequentialReads(benchmark::State& state) {
  memory::MemoryConfig cfg;
  cfg.channels = static_cast<int>(state.range(0));
  memory::MemorySystem mem(cfg);
  std::uint64_t done = 0;
  mem.set_completion_callback([&](const memory::Completion&) { ++done; });
  const std::uint64_t burst = mem.burst_bytes();
  const std::uint64_t span = std::uint64_t{64} << 20;  // wraps within 64 MiB
  std::uint64_t addr = 0;
  Cycle now = 0;
  for (auto _ : state) {
    // Fill every queue that has room, then run the memory to its next event.
    while (mem.can_accept(addr) && mem.send(addr, false, now)) addr = (addr + burst) % span;
    const Cycle next = mem.next_event(now + 1);
    now = next == kNever ? now + 1 : next;
    mem.tick(now);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(done));
  state.counters["bursts_per_tick"] =
      benchmark::Counter(static_cast<double>(done) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_DdrSequentialReads)->Arg(1)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
