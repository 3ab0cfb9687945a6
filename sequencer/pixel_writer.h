// PixelWriter — takes a finished section's ray-accumulator set once its last sample has left
// the compositor and writes it to the image in board memory as 2x2 pixel stamps (one write
// burst each, BlockLayout of the image), up to issue_per_cycle per core cycle, waiting on
// channel back-pressure. The accumulator set is free again when its last stamp is sent.
#pragma once

#include <deque>
#include <ostream>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"
#include "sequencer/sample_stepper.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

class PixelWriter {
 public:
  PixelWriter(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
              const memory::BlockLayout& image)
      : cfg_(cfg), f_(f), mem_(mem), image_(image) {}
  void enqueue(const SectionDone& d) { queue_.push_back(d); }
  bool tick(Cycle c, Tick now_ps);
  bool done() const { return queue_.empty(); }
  void describe(std::ostream& os) const;
  Cause last() const { return last_; }

  UnitCycles cycles;
  std::uint64_t stamps = 0, pixels = 0, bytes_written = 0;

 private:
  const ChipConfig& cfg_;
  FrameState& f_;
  memory::MemorySystem& mem_;
  const memory::BlockLayout& image_;
  std::deque<SectionDone> queue_;
  bool open_ = false;
  int sx_ = 0, sy_ = 0, burst_ = 0;
  Cause last_ = Cause::Idle;  // next stamp of the section at the head
};

}  // namespace vpsim::sequencer
