#include "memory/traffic/pattern.h"

#include "sim/error.h"

namespace vpsim::memory {

SlicePattern::SlicePattern(const BlockLayout& layout, int axis, int first_slab, int slabs)
    : layout_(layout), axis_(axis) {
  if (axis < 0 || axis > 2) fail("BadParam", "slice axis {} is not 0, 1 or 2", axis);
  const int dims[3] = {layout.grid().nx, layout.grid().ny, layout.grid().nz};
  // Loop order: slab axis, then the axis after the next, then the next one fastest.
  n_[0] = dims[axis];
  n_[1] = dims[(axis + 2) % 3];
  n_[2] = dims[(axis + 1) % 3];
  i_[0] = first_slab;
  slab_end_ = slabs < 0 ? n_[0] : std::min(n_[0], first_slab + slabs);
  done_ = first_slab >= slab_end_;
}

bool SlicePattern::next(std::uint64_t& addr, bool& write) {
  if (done_) return false;
  int c[3];
  c[axis_] = i_[0];
  c[(axis_ + 2) % 3] = i_[1];
  c[(axis_ + 1) % 3] = i_[2];
  addr = layout_.burst_address(c[0], c[1], c[2], k_);
  write = false;
  if (++k_ < layout_.bursts_per_block()) return true;
  k_ = 0;
  if (++i_[2] < n_[2]) return true;
  i_[2] = 0;
  if (++i_[1] < n_[1]) return true;
  i_[1] = 0;
  if (++i_[0] >= slab_end_) done_ = true;
  return true;
}

}  // namespace vpsim::memory
