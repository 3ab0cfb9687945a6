#include "sequencer/voxel_stepper.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "sim/error.h"

namespace vpsim::sequencer {

VoxelStepper::VoxelStepper(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
                           const memory::BlockLayout& layout, Tick core_period_ps)
    : buffer(cfg.voxel_slice_sram(), "z-interpolator", "slab"),
      period_ps_(core_period_ps),
      cfg_(cfg),
      f_(f),
      mem_(mem),
      layout_(layout),
      skewed_(dynamic_cast<const memory::SkewedBlockLayout*>(&layout)) {
  const std::uint64_t bb = mem.burst_bytes();
  if (bb % 16 != 0 || bb > 64)
    fail("BadParam",
         "memory bursts of {} bytes: the voxel slice buffer is written in 16-byte words, so a "
         "burst must be 16, 32, 48 or 64 bytes (memory.channel_width x memory.burst_length / 8)",
         bb);
  words_per_burst_ = static_cast<int>(bb / 16);
  words_per_unit_ = f.plan->grid.unit_bytes / 16;
  slot_owner_.assign(static_cast<std::size_t>(f.slots), 0);
}

void VoxelStepper::grow_ring() {
  if (arrivals_ >= std::size_t(cfg_.request_queue))
    fail("Internal", "voxel stepper: more than {} bursts arrived", cfg_.request_queue);
  std::rotate(ring_.begin(), ring_.begin() + std::ptrdiff_t(head_), ring_.end());
  head_ = 0;
  ring_.resize(2 * ring_.size());
  mask_ = ring_.size() - 1;
}

void VoxelStepper::on_read(const BurstOwner& o, Tick ready_ps, const std::uint8_t* data) {
  if (arrivals_ > mask_) [[unlikely]]
    grow_ring();
  // Reads complete in the order the memory issued them (one latency for every read), so
  // this is an append; a completion out of that order is inserted in its place.
  std::size_t i = arrivals_++;
  for (; i > 0 && arrival(i - 1).ready > ready_ps; --i) arrival(i) = arrival(i - 1);
  Arrival& a = arrival(i);
  a.ready = ready_ps;
  a.owner = o;
  a.announced = false;
  for (int j = 0; j < words_per_burst_; ++j) std::memcpy(a.words[j].b, data + 16 * j, 16);
}

void VoxelStepper::retire(Tick now_ps, bool& progress) {
  // Fault: the slab's counters see an arrival one cycle before its words are written.
  if (cfg_.faults.consume_burst_early)
    for (std::size_t i = 0; i < arrivals_; ++i) {
      Arrival& a = arrival(i);
      if (a.ready > now_ps + period_ps_) break;
      if (a.announced) continue;
      a.announced = true;
      SlabState& s = f_.slabs[static_cast<std::size_t>(a.owner.slab)];
      ++s.done;
      s.ready_ps = now_ps;  // "readable" now, one cycle before the write
    }
  int ports = cfg_.voxel_slice_write_ports;
  while (arrivals_ != 0 && arrival(0).ready <= now_ps) {
    const Arrival& a = arrival(0);
    SlabState& s = f_.slabs[static_cast<std::size_t>(a.owner.slab)];
    if (s.dropped) {  // its section ended: discarded at the input, no write port used
      ++bursts_discarded[by_depth(s.section)];
    } else {
      if (ports == 0) {  // arrived, but every write port is taken this cycle
        ++write_port_waits;
        break;
      }
      --ports;
      const std::uint64_t slot = std::uint64_t(a.owner.slab) % f_.slots;
      const std::uint32_t tag = std::uint32_t(a.owner.slab) + 1;
      for (int j = 0; j < words_per_burst_; ++j)
        buffer.write(slot * f_.max_slab_words + a.owner.word + std::uint64_t(j), a.words[j], tag);
    }
    if (!a.announced) {
      ++s.done;
      s.ready_ps = now_ps + period_ps_;  // written this cycle, readable from the next
    }
    head_ = (head_ + 1) & mask_;
    --arrivals_;
    --outstanding_;
    progress = true;
  }
}

// Slabs of sections that ended early: the one being fetched stops, unopened ones are skipped.
bool VoxelStepper::skip_dropped() {
  bool skipped = false;
  while (next_slab_ < f_.slabs.size()) {
    SlabState& s = f_.slabs[next_slab_];
    if (!f_.section_ended[static_cast<std::size_t>(s.section)]) break;
    s.dropped = true;
    bursts_skipped[by_depth(s.section)] += s.bursts - s.sent;
    if (!slab_open_) {
      ++slabs_skipped[by_depth(s.section)];
      ++f_.slabs_started;  // no slot: its release only keeps the order
    }
    s.bursts = s.sent;  // nothing more to fetch; done when what was sent has arrived
    slab_open_ = false;
    ++next_slab_;
    skipped = true;
  }
  return skipped;
}

bool VoxelStepper::step(Tick now_ps) {
  bool progress = false;
  // Arrivals are in ready order: none due this cycle or the next, nothing to retire.
  if (arrivals_ != 0 && arrival(0).ready <= now_ps + period_ps_) retire(now_ps, progress);
  if (next_slab_ < f_.slabs.size() &&
      f_.section_ended[static_cast<std::size_t>(f_.slabs[next_slab_].section)])
    progress |= skip_dropped();
  Cycle mcycle = kNever;  // memory cycle of this edge, computed when first needed
  const int bpb = layout_.bursts_per_block();
  Cause cause = Cause::Idle;
  int issued = 0;
  while (issued < cfg_.voxel_issue_per_cycle && next_slab_ < f_.slabs.size()) {
    SlabState& s = f_.slabs[next_slab_];
    const SlabWork& w = f_.plan->sections[static_cast<std::size_t>(s.section)]
                            .slabs[static_cast<std::size_t>(s.slab)];
    if (!slab_open_) {
      if (f_.slabs_started - f_.slabs_released >= f_.slots) {
        cause = Cause::BufferFull;
        break;
      }
      ++f_.slabs_started;
      slab_open_ = true;
      unit_ = 0;
      for (int a = 0; a < 3; ++a) cur_[a] = w.lo[a];
      slot_owner_[next_slab_ % f_.slots] = std::uint32_t(next_slab_) + 1;
      buffer.occupancy((f_.slabs_started - f_.slabs_released) * f_.max_slab_words);
    }
    if (outstanding_ >= std::uint64_t(cfg_.request_queue)) {
      cause = Cause::Memory;
      break;
    }
    std::uint64_t addr = skewed_ ? skewed_->burst_address(cur_[0], cur_[1], cur_[2], burst_)
                                 : layout_.burst_address(cur_[0], cur_[1], cur_[2], burst_);
    if (cfg_.faults.fetch_address_bit >= 0)
      addr ^= std::uint64_t{1} << cfg_.faults.fetch_address_bit;
    if (mcycle == kNever) mcycle = mem_.clock().cycle_at_or_after(now_ps);
    if (!mem_.send(addr, false, mcycle)) {
      cause = Cause::Memory;
      break;
    }
    f_.burst_owner.push_back(
        {static_cast<std::int32_t>(next_slab_),
         unit_ * std::uint32_t(words_per_unit_) + std::uint32_t(burst_ * words_per_burst_)});
    ++outstanding_;
    queue_high_water = std::max(queue_high_water, outstanding_);
    ++s.sent;
    ++bursts_read;
    bytes_read += mem_.burst_bytes();
    ++issued;
    progress = true;
    if (++burst_ == bpb) {
      burst_ = 0;
      ++unit_;
      ++units_fetched;
      mini_blocks_fetched += std::uint64_t(f_.plan->grid.mini_blocks_per_unit);
      if (++cur_[0] > w.hi[0]) {
        cur_[0] = w.lo[0];
        if (++cur_[1] > w.hi[1]) {
          cur_[1] = w.lo[1];
          if (++cur_[2] > w.hi[2]) {
            // Slab fully sent: move to the next one.
            ++next_slab_;
            slab_open_ = false;
          }
        }
      }
    }
  }
  if (issued > 0) cause = Cause::Busy;
  cycles.add(cause);
  last_ = cause;
  return progress;
}

void VoxelStepper::describe(std::ostream& os) const {
  os << "    voxel stepper: slab " << next_slab_ << "/" << f_.slabs.size() << ", " << outstanding_
     << "/" << cfg_.request_queue << " bursts outstanding, "
     << (f_.slabs_started - f_.slabs_released) << "/" << f_.slots << " slab slots used, last "
     << cause_name(last_) << "\n";
}

}  // namespace vpsim::sequencer
