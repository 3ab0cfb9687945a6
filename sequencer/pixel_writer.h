// PixelWriter — takes a finished section's ray-accumulator set once its last sample has left
// the compositor and writes it to the image buffers in board memory as 2x2 stamps: per stamp
// it reads the four ray accumulators, turns them into output codes (pipelines::output_code;
// the depth code, or the far plane's for rays that recorded none), packs them
// (PixelFormat) and sends one write burst per 16 bytes of the colour stamp and of the depth
// stamp (BlockLayouts of the two buffers), up to issue_per_cycle bursts per core cycle,
// waiting on channel back-pressure. The accumulator set is free again when its last stamp is
// sent; its words are released. With a back colour layer (colour_back) each ray's
// accumulator is first combined with its entry of the depth stamp buffer (the last blend in
// the mode LAST_BLEND_MODE holds, pipelines::last_blend, in the compositor's stages).
#pragma once

#include <deque>
#include <ostream>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "sequencer/chip_config.h"
#include "sequencer/depth_stamps.h"
#include "sequencer/frame_state.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/pixel_format.h"
#include "sequencer/sample_stepper.h"
#include "sequencer/unit_cycles.h"

namespace vpsim::sequencer {

class PixelWriter {
 public:
  PixelWriter(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
              const memory::BlockLayout& image, const memory::BlockLayout& depth,
              const PixelFormat& format, const DatapathSetup& host,
              rtl::DataSram<pipelines::RayAccumulator>& accumulators, DepthStamps* stamps);
  void enqueue(const SectionDone& d) { queue_.push_back(d); }
  bool tick(Cycle c, Tick now_ps);
  bool done() const { return queue_.empty(); }
  void describe(std::ostream& os) const;
  Cause last() const { return last_; }

  UnitCycles cycles;
  std::uint64_t stamps = 0, pixels = 0, bytes_written = 0;

 private:
  void pack_stamp(const SectionDone& d, const Section& s);
  const ChipConfig& cfg_;
  FrameState& f_;
  memory::MemorySystem& mem_;
  const memory::BlockLayout& image_;
  const memory::BlockLayout& depth_;
  PixelFormat format_;
  const DatapathSetup& host_;
  rtl::DataSram<pipelines::RayAccumulator>& acc_;
  DepthStamps* stamps_;  // colour_back, when the programming reads it
  std::deque<SectionDone> queue_;
  bool open_ = false, packed_ = false;
  int sx_ = 0, sy_ = 0, burst_ = 0;  // burst_ counts colour bursts, then depth bursts
  std::vector<std::uint8_t> colour_, depth_bytes_;  // the stamp being written
  Cause last_ = Cause::Idle;                        // next stamp of the section at the head
};

}  // namespace vpsim::sequencer
