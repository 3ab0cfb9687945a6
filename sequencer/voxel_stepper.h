// VoxelStepper — reads the voxel slabs of every section, in the plan's fetch order, through
// the board memory into the voxel slice buffer, up to k+1 slabs resident or in flight.
// Each core cycle it sends up to issue_per_cycle read bursts, bounded by its request queue
// (outstanding bursts) and the channel queues (back-pressure). A burst whose last beat has
// left the DDR data bus is written into the voxel slice buffer through one of its write
// ports (voxel_slice_write_ports per cycle, in arrival order; the rest wait) and is readable
// from the next cycle.
//
// ZInterpolator — the VoxelStepper's compute half: for each slice in processing order, once
// its slabs are resident and a z-slice buffer half is free, produces the z-interpolated slice
// in max(ceil(voxels / voxels_per_cycle), ceil(words / voxel_slice_read_ports)) cycles, where
// words are the voxel slice buffer words it reads (the footprint's columns, per slab the
// slice touches), then releases the slabs no later slice needs.
#pragma once

#include <deque>
#include <functional>
#include <iterator>
#include <ostream>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"
#include "sequencer/table_memories.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

class VoxelStepper {
 public:
  VoxelStepper(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
               const memory::BlockLayout& layout, Tick core_period_ps);
  // One core cycle at time now_ps; true if a burst was sent or data arrived.
  bool tick(Cycle c, Tick now_ps);
  // A read burst of slab `slab` completes at `ready_ps` (from the memory callback).
  void on_read(int slab, Tick ready_ps) {
    // Reads complete in the order the memory issued them (one latency for every read), so
    // this is an append; a completion out of that order is inserted in its place.
    if (arrivals_.empty() || arrivals_.back().ready <= ready_ps) {
      arrivals_.push_back({ready_ps, slab});
      return;
    }
    auto it = arrivals_.end();
    while (it != arrivals_.begin() && std::prev(it)->ready > ready_ps) --it;
    arrivals_.insert(it, {ready_ps, slab});
  }
  bool done() const { return next_slab_ >= f_.slabs.size() && outstanding_ == 0; }
  std::uint64_t outstanding() const { return outstanding_; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;
  std::uint64_t bursts_read = 0, units_fetched = 0, mini_blocks_fetched = 0, bytes_read = 0;
  std::uint64_t queue_high_water = 0;
  std::uint64_t write_port_waits = 0;  // cycles an arrived burst waited for a write port
  rtl::Sram buffer;

 private:
  void retire(Tick now_ps, bool& progress);
  Tick period_ps_ = 1;
  const ChipConfig& cfg_;
  FrameState& f_;
  memory::MemorySystem& mem_;
  const memory::BlockLayout& layout_;
  std::size_t next_slab_ = 0;
  std::uint64_t started_ = 0;  // slabs whose fetch has begun
  bool slab_open_ = false;     // the slab at next_slab_ holds a buffer slot
  int cur_[3] = {0, 0, 0};     // next fetch unit of the slab being fetched
  int burst_ = 0;
  std::uint64_t outstanding_ = 0;
  struct Arrival {
    Tick ready;
    int slab;
  };
  std::deque<Arrival> arrivals_;  // by ready time
  Cause last_ = Cause::Idle;
};

class ZInterpolator {
 public:
  // Reads `voxels` (the voxel slice buffer) for its words; classify-first, the voxels it
  // reads are looked up in `tables`.
  ZInterpolator(const ChipConfig& cfg, FrameState& f, rtl::Sram& voxels, TableMemories& tables);
  bool tick(Cycle c, Tick now_ps);
  bool done() const { return next_ >= f_.slices.size() && remaining_ == 0; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;
  std::uint64_t slices_made = 0, voxels_made = 0;
  std::uint64_t port_limited_cycles = 0;  // cycles added by the voxel slice buffer's read ports
  rtl::Sram buffer;

 private:
  void finish(Cycle c);
  const ChipConfig& cfg_;
  FrameState& f_;
  rtl::Sram& voxels_;
  TableMemories& tables_;
  std::uint32_t columns_per_word_ = 4;  // voxel columns (x, y) of one buffer word
  std::size_t next_ = 0;                // next slice to start
  std::uint64_t remaining_ = 0;
  std::uint32_t cur_voxels_ = 0;
  Cause last_ = Cause::Idle;
};

}  // namespace vpsim::sequencer
