// VoxelStepper — reads the voxel slabs of every section, in the plan's fetch order, through
// the board memory into the voxel slice buffer, up to k+1 slabs resident or in flight.
// Each core cycle it sends up to issue_per_cycle read bursts, bounded by its request queue
// (outstanding bursts) and the channel queues (back-pressure). A burst's data is usable from
// the time its last beat leaves the DDR data bus.
//
// ZInterpolator — the VoxelStepper's compute half: for each slice in processing order, once
// its slabs are resident and a z-slice buffer half is free, spends
// ceil(footprint voxels / voxels_per_cycle) cycles producing the z-interpolated slice, then
// releases the slabs no later slice needs.
#pragma once

#include <functional>
#include <ostream>
#include <queue>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

class VoxelStepper {
 public:
  VoxelStepper(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
               const memory::BlockLayout& layout);
  // One core cycle at time now_ps; true if a burst was sent or data arrived.
  bool tick(Cycle c, Tick now_ps);
  // A read burst of slab `slab` completes at `ready_ps` (from the memory callback).
  void on_read(int slab, Tick ready_ps) { arrivals_.push({ready_ps, slab}); }
  bool done() const { return next_slab_ >= f_.slabs.size() && outstanding_ == 0; }
  std::uint64_t outstanding() const { return outstanding_; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;
  std::uint64_t bursts_read = 0, units_fetched = 0, mini_blocks_fetched = 0, bytes_read = 0;
  std::uint64_t queue_high_water = 0;
  rtl::Sram buffer;

 private:
  void retire(Tick now_ps, bool& progress);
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
    bool operator>(const Arrival& o) const { return ready > o.ready; }
  };
  std::priority_queue<Arrival, std::vector<Arrival>, std::greater<Arrival>> arrivals_;
  Cause last_ = Cause::Idle;
};

class ZInterpolator {
 public:
  ZInterpolator(const ChipConfig& cfg, FrameState& f) : cfg_(cfg), f_(f) {
    buffer = rtl::Sram("z-slice buffer", std::uint64_t(cfg.zslice_entries), 8, 2);
  }
  bool tick(Cycle c, Tick now_ps);
  bool done() const { return next_ >= f_.slices.size() && remaining_ == 0; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;

  UnitCycles cycles;
  std::uint64_t slices_made = 0, voxels_made = 0;
  rtl::Sram buffer;

 private:
  void finish(Cycle c);
  const ChipConfig& cfg_;
  FrameState& f_;
  std::size_t next_ = 0;  // next slice to start
  std::uint64_t remaining_ = 0;
  std::uint32_t cur_voxels_ = 0;
  Cause last_ = Cause::Idle;
};

}  // namespace vpsim::sequencer
