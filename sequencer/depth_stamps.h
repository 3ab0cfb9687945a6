// DepthStamps — the depth unit's stamp reader and its on-chip stamp buffer
// (docs/cycle-model.md "Depth stamps").
//
// The depth buffers D0, D1 and the colour layers colour_in, colour_back lie in board memory
// as 2x2 stamps (HostDriver::place_depth_inputs; the pixel writer's BlockLayout arithmetic).
// Before a section's rays start, the reader fetches the stamps of the section's rectangle of
// every buffer the programming reads (a written depth buffer too, tested or not: the pixel
// writer writes a stamp back with the old entries of the pixels whose filter recorded nothing),
// through the DDR model, into the half of the stamp
// buffer that belongs to the section's ray-accumulator set (sections alternate between the
// two sets, as in the SampleStepper). It may start on section k once section k - 2, the last
// user of that half, has been written out by the pixel writer (its colour_back entries are
// read there); it sends up to `issue_per_cycle` read bursts a cycle (pixel_issue_per_cycle, the
// pixel writer's port), bounded by its own request queue (`request_queue` outstanding bursts) and
// the channels' back-pressure, so its reads compete with the voxel stepper's. A section's stamps
// are ready from the cycle after the last of its bursts has left the data bus; the SampleStepper
// does not start the section before (the cycles it waits are chip.depth.stall_cycles).
//
// The stamp buffer is an SRAM of two halves of accumulator_rays words each, one word per ray:
// 4 bytes per depth buffer read and 16 per colour layer read; the burst's bytes are stored as
// memory returned them, and the SampleStepper (tests, colour_in) and the pixel writer
// (colour_back, old entries of written depth buffers) read a ray's entry from it (one counted
// word read each).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "rtl_models/sram.h"
#include "sequencer/chip_config.h"
#include "sequencer/frame_state.h"

namespace vpsim::sequencer {

class DepthStamps {
 public:
  // `layouts[b]`: buffer b's stamps in board memory (nullptr: not read). `depth_bits`: the
  // width of the depth codes (24 with depth tests).
  DepthStamps(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
              const std::array<const memory::BlockLayout*, 4>& layouts, int depth_bits,
              Tick core_period_ps);
  bool on() const { return on_; }
  bool used(int b) const { return layouts_[static_cast<std::size_t>(b)] != nullptr; }
  // One core cycle: sends the next stamp read bursts. Returns whether any was sent. Inline:
  // off, or with every stamp sent, it does nothing and costs no call.
  bool tick(Cycle c, Tick now_ps) { return on_ && next_ < sections_ && send(c, now_ps); }
  // A stamp read burst (BurstOwner::slab == kStampOwner) completed at `ready_ps`.
  void on_read(const BurstOwner& o, Tick ready_ps, const std::uint8_t* data);
  // Section `section`'s stamps are all in the buffer at cycle c.
  bool ready(int section, Cycle c) const;
  // Pixel (x, y) of section `s` held in set `set`'s half: D_k's code, a colour layer's codes
  // (b = 2 colour_in, 3 colour_back).
  std::uint32_t depth(int set, const Section& s, int x, int y, int k);
  void colour(int set, const Section& s, int x, int y, int b, std::int64_t out[4]);
  bool done() const { return !on_ || (next_ >= sections_ && outstanding_ == 0); }

  static constexpr std::int32_t kStampOwner = -2;
  rtl::Sram buffer;  // the stamp buffer (both halves)
  std::uint64_t bursts_read = 0, bytes_read = 0, stamps_read = 0;
  std::uint64_t queue_high_water = 0;

 private:
  // tick() with stamps left to send.
  bool send(Cycle c, Tick now_ps);
  std::size_t offset(int set, int b, const Section& s, int x, int y) const;
  const ChipConfig& cfg_;
  FrameState& f_;
  memory::MemorySystem& mem_;
  std::array<const memory::BlockLayout*, 4> layouts_{};
  int depth_bits_ = 24;
  Tick period_ = 1;
  bool on_ = false;
  std::size_t sections_ = 0;
  std::size_t half_bytes_[4] = {0, 0, 0, 0};   // bytes of one half per buffer
  std::size_t block_bytes_[4] = {0, 0, 0, 0};  // bytes of one stamp per buffer (whole bursts)
  std::vector<std::uint8_t> bytes_[4];         // per buffer: both halves, stamp-ordered
  // Reader position: section next_, stamp (sx_, sy_), buffer b_, burst k_.
  std::size_t next_ = 0;
  bool open_ = false;
  int sx_ = 0, sy_ = 0, b_ = 0, k_ = 0;
  std::uint64_t outstanding_ = 0;
  std::vector<std::uint32_t> left_;  // per section: bursts not yet arrived
  std::vector<Tick> ready_ps_;       // per section: its last burst's arrival (when left_ is 0)
  std::vector<char> sent_all_;       // per section: every burst sent
  struct Read {
    std::uint32_t section = 0;
    std::uint8_t buffer = 0;
    std::size_t at = 0;  // byte offset in bytes_[buffer]
  };
  std::vector<Read> reads_;  // by BurstOwner::word
};

}  // namespace vpsim::sequencer
