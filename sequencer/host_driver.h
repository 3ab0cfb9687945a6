// HostDriver — the controlling software's side of a frame: places the volume in board memory
// as fetch units (2x2x2 mini-blocks, or x-pairs of 8-bit mini-blocks so that a unit is one
// burst) through a BlockLayout over the memory's AddressMap, places the image's 2x2 pixel
// stamps after it, and loads the volume. The load is a stream of write bursts through the
// DDR model (or, with host.timed_load off, only counted); it ends before the frame starts and
// is reported apart from it.
#pragma once

#include <memory>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "sequencer/section_plan.h"

namespace vpsim::sequencer {

struct LoadReport {
  std::uint64_t bursts = 0;
  std::uint64_t bytes = 0;
  Cycle memory_cycles = 0;        // memory clock cycles the load took (0 when not timed)
  Tick end_ps = 0;                // time at which the frame may start
  std::uint64_t table_words = 0;  // words of the per-view tables written into their SRAMs
};

class HostDriver {
 public:
  HostDriver(memory::MemorySystem& mem, const FetchGrid& grid, int width, int height);

  const memory::BlockLayout& volume_layout() const { return *volume_; }
  const memory::BlockLayout& image_layout() const { return *image_; }
  // Writes every fetch unit of the volume into board memory.
  LoadReport load_volume(bool timed);

 private:
  memory::MemorySystem& mem_;
  std::unique_ptr<memory::BlockLayout> volume_, image_;
};

}  // namespace vpsim::sequencer
