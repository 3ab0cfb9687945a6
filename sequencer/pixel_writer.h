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
//
// Depth-buffer write-back (set_depth_write; docs/cycle-model.md "Depth stamps"): for each
// written buffer D_k the stamp's four codes (pipelines::depth_written of the ray's depth
// record and the buffer's old entry, which the depth stamp buffer holds) follow the colour and
// depth bursts of the same stamp as write bursts to D_k's own place in board memory.
#pragma once

#include <array>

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
  // Writes the buffers the programming writes back (DatapathSetup::depth) to `layouts` (D0,
  // D1), from the rays' records and the old entries of `stamps`.
  void set_depth_write(rtl::DataSram<pipelines::DepthRecord>* records, DepthStamps* stamps,
                       const std::array<const memory::BlockLayout*, 4>& layouts);
  bool tick(Cycle c, Tick now_ps) {
    if (queue_.empty()) {  // the common case: nothing to write (inline: no call per cycle)
      cycles.add(Cause::Idle);
      last_ = Cause::Idle;
      return false;
    }
    return write(c, now_ps);
  }
  bool done() const { return queue_.empty(); }
  void describe(std::ostream& os) const;
  Cause last() const { return last_; }

  UnitCycles cycles;
  std::uint64_t stamps = 0, pixels = 0, bytes_written = 0;
  // Depth-buffer write-back: stamps (one per written buffer), bursts and bytes sent.
  std::uint64_t depth_stamps = 0, depth_bursts = 0, depth_bytes = 0;

 private:
  // tick() with a section queued.
  bool write(Cycle c, Tick now_ps);
  void pack_stamp(const SectionDone& d, const Section& s);
  void pack_written(const SectionDone& d, const Section& s);
  // Write-back burst j of the stamp (after the colour and depth bursts): its buffer and burst.
  void written_burst(int j, int& k, int& burst) const;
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
  // Depth-buffer write-back.
  rtl::DataSram<pipelines::DepthRecord>* records_ = nullptr;
  DepthStamps* old_ = nullptr;                  // the buffers' old entries
  const memory::BlockLayout* written_[2] = {};  // D_k's stamps (nullptr: not written)
  int written_bursts_ = 0;                      // write-back bursts per stamp
  std::vector<std::uint8_t> written_bytes_[2];  // the stamp being written back
  bool changed_[2] = {false, false};            // it differs from the old entries
  bool dropped_ = false;                        // fault depth_write_drop has acted
};

}  // namespace vpsim::sequencer
