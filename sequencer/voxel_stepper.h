// VoxelStepper — reads the voxel slabs of every section, in the plan's fetch order, through
// the board memory into the voxel slice buffer, up to k+1 slabs resident or in flight.
// Each core cycle it sends up to issue_per_cycle read bursts, bounded by its request queue
// (outstanding bursts) and the channel queues (back-pressure). Slab i goes into slot
// i mod (k+1) (slabs are released in fetch order, so that slot is free). A burst's bytes are
// those the board memory returns when the DDR model completes the read; once its last beat has
// left the data bus the burst is written into its words of the slot through one of the
// buffer's write ports (voxel_slice_write_ports per cycle, in arrival order; the rest wait)
// and is readable from the next cycle. A slab is resident when its last burst is written.
//
// Sections ended early (every ray terminated, FrameState::section_ended): their slabs not yet
// opened are skipped, and a slab being fetched stops sending; bursts already sent complete on
// the DDR bus and are discarded at the chip's input (not written), and the slot is freed once
// the last of them has arrived.
#pragma once

#include <ostream>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"
#include "sequencer/unit_cycles.h"
#include "sequencer/z_interpolator.h"

namespace vpsim::sequencer {

class VoxelStepper {
 public:
  VoxelStepper(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
               const memory::BlockLayout& layout, Tick core_period_ps);
  // One core cycle at time now_ps; true if a burst was sent or data arrived. Inline: the
  // repeated wait for a free slab slot, the most common cycle, costs no call.
  bool tick(Cycle c, Tick now_ps) {
    (void)c;
    // Still waiting for a free slab slot (the last cycle stopped there before sending anything,
    // so no slab is open), with no burst in flight to write and the slab not dropped: retire()
    // and skip_dropped() would do nothing and step() would stop at the same full slots.
    if (last_ == Cause::BufferFull && arrivals_ == 0 &&
        f_.slabs_started - f_.slabs_released >= f_.slots &&
        !f_.section_ended[static_cast<std::size_t>(f_.slabs[next_slab_].section)]) {
      cycles.add(Cause::BufferFull);
      return false;
    }
    return step(now_ps);
  }
  // A read burst of slab `o.slab` completes at `ready_ps` with `data` (burst_bytes bytes;
  // from the memory callback, which reports the burst when its column command issues).
  void on_read(const BurstOwner& o, Tick ready_ps, const std::uint8_t* data);
  bool done() const { return next_slab_ >= f_.slabs.size() && outstanding_ == 0; }
  std::uint64_t outstanding() const { return outstanding_; }
  Cause last() const { return last_; }
  void describe(std::ostream& os) const;
  const std::vector<std::uint32_t>& slot_owner() const { return slot_owner_; }
  void set_errors(rtl::ModelErrors* e) { buffer.set_errors(e); }
  void set_clock(const Cycle* now) { buffer.set_clock(now); }

  UnitCycles cycles;
  std::uint64_t bursts_read = 0, units_fetched = 0, mini_blocks_fetched = 0, bytes_read = 0;
  std::uint64_t queue_high_water = 0;
  std::uint64_t write_port_waits = 0;  // cycles an arrived burst waited for a write port
  // Early termination: slabs never fetched, bursts never sent, bursts discarded on arrival, of
  // sections ended by ERT ([0]) and by the depth stop rule ([1]) (kEndedByDepth).
  std::uint64_t slabs_skipped[2] = {0, 0}, bursts_skipped[2] = {0, 0}, bursts_discarded[2] = {0, 0};
  rtl::DataSram<VoxelWord> buffer;  // the voxel slice buffer: k+1 slab slots

 private:
  struct Arrival {
    Tick ready;
    BurstOwner owner;
    bool announced;  // its slab's counters already include it (the early-consume fault)
    VoxelWord words[4];  // the burst's bytes, as the buffer's words (copied once, at on_read)
  };
  // Arrivals in ready order, in a ring of a power of two entries that grows while more than
  // it holds are outstanding (at most request_queue): no arrival allocates.
  Arrival& arrival(std::size_t i) { return ring_[(head_ + i) & mask_]; }
  void grow_ring();
  // tick() past the repeated wait: retire arrivals, skip dropped slabs, send bursts.
  bool step(Tick now_ps);
  // Writes the arrivals due (called only when the oldest is due this cycle or the next).
  void retire(Tick now_ps, bool& progress);
  // Drops the slabs of ended sections from next_slab_ on (called only when there is one).
  bool skip_dropped();
  // 1 when section `s` ended by the depth stop rule, else 0 (the index of the counters above).
  int by_depth(int s) const {
    return f_.section_ended[static_cast<std::size_t>(s)] == kEndedByDepth ? 1 : 0;
  }
  Tick period_ps_ = 1;
  const ChipConfig& cfg_;
  FrameState& f_;
  memory::MemorySystem& mem_;
  const memory::BlockLayout& layout_;
  // The default layout, called directly (its class is final: the address is computed inline).
  const memory::SkewedBlockLayout* skewed_;
  std::size_t next_slab_ = 0;
  bool slab_open_ = false;  // the slab at next_slab_ holds a buffer slot
  int cur_[3] = {0, 0, 0};  // next fetch unit of the slab being fetched
  int burst_ = 0;
  std::uint32_t unit_ = 0;  // fetch units of the open slab sent so far
  int words_per_burst_ = 1, words_per_unit_ = 1;
  std::uint64_t outstanding_ = 0;
  std::vector<Arrival> ring_ = std::vector<Arrival>(16);
  std::size_t mask_ = 15, head_ = 0, arrivals_ = 0;  // ring size - 1; oldest entry; arrivals
  std::vector<std::uint32_t> slot_owner_;  // per slot: 1 + the slab fetched into it (0: none)
  Cause last_ = Cause::Idle;
};

}  // namespace vpsim::sequencer
