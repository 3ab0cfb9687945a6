#include "sequencer/voxel_stepper.h"

#include <algorithm>

namespace vpsim::sequencer {

VoxelStepper::VoxelStepper(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
                           const memory::BlockLayout& layout, Tick core_period_ps)
    : period_ps_(core_period_ps), cfg_(cfg), f_(f), mem_(mem), layout_(layout) {
  buffer = cfg.voxel_slice_sram();
}

void VoxelStepper::retire(Tick now_ps, bool& progress) {
  int ports = cfg_.voxel_slice_write_ports;
  while (!arrivals_.empty() && arrivals_.front().ready <= now_ps) {
    if (ports == 0) {  // arrived, but every write port is taken this cycle
      ++write_port_waits;
      break;
    }
    --ports;
    SlabState& s = f_.slabs[static_cast<std::size_t>(arrivals_.front().slab)];
    ++s.done;
    s.ready_ps = now_ps + period_ps_;  // written this cycle, readable from the next
    arrivals_.pop_front();
    --outstanding_;
    progress = true;
  }
}

bool VoxelStepper::tick(Cycle c, Tick now_ps) {
  (void)c;
  bool progress = false;
  retire(now_ps, progress);
  const std::uint64_t slots = std::uint64_t(cfg_.slabs_ahead) + 1;
  Cycle mcycle = kNever;  // memory cycle of this edge, computed when first needed
  const int bpb = layout_.bursts_per_block();
  const int unit_words = f_.plan->grid.unit_bytes / 16 > 0 ? f_.plan->grid.unit_bytes / 16 : 1;
  Cause cause = Cause::Idle;
  int issued = 0;
  while (issued < cfg_.voxel_issue_per_cycle && next_slab_ < f_.slabs.size()) {
    SlabState& s = f_.slabs[next_slab_];
    const SlabWork& w = f_.plan->sections[static_cast<std::size_t>(s.section)]
                            .slabs[static_cast<std::size_t>(s.slab)];
    if (!slab_open_) {
      if (started_ - f_.slabs_released >= slots) {
        cause = Cause::BufferFull;
        break;
      }
      ++started_;
      slab_open_ = true;
      for (int a = 0; a < 3; ++a) cur_[a] = w.lo[a];
      buffer.occupancy((started_ - f_.slabs_released) * f_.max_slab_words);
    }
    if (outstanding_ >= std::uint64_t(cfg_.request_queue)) {
      cause = Cause::Memory;
      break;
    }
    const std::uint64_t addr = layout_.burst_address(cur_[0], cur_[1], cur_[2], burst_);
    if (mcycle == kNever) mcycle = mem_.clock().cycle_at_or_after(now_ps);
    if (!mem_.send(addr, false, mcycle)) {
      cause = Cause::Memory;
      break;
    }
    f_.burst_owner.push_back(static_cast<std::int32_t>(next_slab_));
    ++outstanding_;
    queue_high_water = std::max(queue_high_water, outstanding_);
    ++s.sent;
    ++bursts_read;
    bytes_read += mem_.burst_bytes();
    ++issued;
    progress = true;
    if (++burst_ == bpb) {
      burst_ = 0;
      ++units_fetched;
      mini_blocks_fetched += std::uint64_t(f_.plan->grid.mini_blocks_per_unit);
      buffer.write(std::uint64_t(unit_words));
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
     << "/" << cfg_.request_queue << " bursts outstanding, " << (started_ - f_.slabs_released)
     << "/" << (cfg_.slabs_ahead + 1) << " slab slots used, last " << cause_name(last_) << "\n";
}

ZInterpolator::ZInterpolator(const ChipConfig& cfg, FrameState& f, rtl::Sram& voxels,
                             TableMemories& tables)
    : cfg_(cfg), f_(f), voxels_(voxels), tables_(tables) {
  buffer = cfg.zslice_sram();
  // A 16-byte word holds 16 / b voxels of b bytes, two along z: 8 / b columns.
  const int voxel_bytes = std::max(1, f.plan->grid.mini_block_bytes / 8);
  columns_per_word_ = std::uint32_t(std::max(1, 8 / voxel_bytes));
}

bool ZInterpolator::tick(Cycle c, Tick now_ps) {
  Cause cause = Cause::Idle;
  bool progress = false;
  if (remaining_ == 0 && next_ < f_.slices.size()) {
    const SliceRef& r = f_.slices[next_];
    bool ready = true;
    for (int s = r.first_slab; s <= r.last_slab && ready; ++s)
      ready = f_.slabs[static_cast<std::size_t>(s)].resident(now_ps);
    if (f_.zslices.size() >= 2) {
      cause = Cause::BufferFull;
    } else if (!ready) {
      cause = r.slice == 0 ? Cause::SectionSwitch : Cause::Memory;
    } else {
      const SliceWork& w = f_.plan->sections[static_cast<std::size_t>(r.section)]
                               .slices[static_cast<std::size_t>(r.slice)];
      cur_voxels_ = w.voxels;
      const std::uint64_t words = (std::uint64_t(w.voxels) + columns_per_word_ - 1) /
                                  columns_per_word_ * std::uint64_t(r.last_slab - r.first_slab + 1);
      voxels_.read(words);
      const std::uint64_t compute = (w.voxels + std::uint64_t(cfg_.zinterp_voxels_per_cycle) - 1) /
                                    std::uint64_t(cfg_.zinterp_voxels_per_cycle);
      const std::uint64_t ports = voxels_.read_cycles(words);
      if (ports > compute) port_limited_cycles += ports - compute;
      remaining_ = std::max<std::uint64_t>({compute, ports, 1});
    }
  }
  if (remaining_ > 0) {
    cause = Cause::Busy;
    progress = true;
    if (--remaining_ == 0) finish(c);
  }
  cycles.add(cause);
  last_ = cause;
  return progress;
}

void ZInterpolator::finish(Cycle c) {
  const SliceRef& r = f_.slices[next_];
  f_.zslices.push_back(c + 1);
  buffer.write(cur_voxels_);
  buffer.occupancy(std::uint64_t(cur_voxels_) * f_.zslices.size());
  ++slices_made;
  voxels_made += cur_voxels_;
  tables_.voxels(2 * std::uint64_t(cur_voxels_));  // two voxel planes per output voxel
  // Release the slabs no later slice of this section reads (fetch order = release order).
  const Section& sec = f_.plan->sections[static_cast<std::size_t>(r.section)];
  while (f_.slabs_released < f_.slabs.size()) {
    const SlabState& s = f_.slabs[f_.slabs_released];
    if (s.section > r.section) break;
    if (s.section == r.section && sec.slabs[static_cast<std::size_t>(s.slab)].last_use > r.slice)
      break;
    ++f_.slabs_released;
  }
  ++next_;
}

void ZInterpolator::describe(std::ostream& os) const {
  os << "    z-interpolator: slice " << next_ << "/" << f_.slices.size() << ", " << remaining_
     << " cycles left, " << f_.zslices.size() << "/2 z-slice halves full, last "
     << cause_name(last_) << "\n";
}

}  // namespace vpsim::sequencer
