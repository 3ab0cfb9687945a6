#include "sequencer/depth_stamps.h"

#include <algorithm>
#include <cstring>

#include "sequencer/depth_inputs.h"
#include "sequencer/pixel_format.h"
#include "sim/error.h"

namespace vpsim::sequencer {

namespace {
// Stamps of a section's rectangle (sections are stamp-aligned: x0, y0 even).
int stamps_x(const Section& s) {
  return s.x1 / 2 - s.x0 / 2 + 1;
}
int stamps_y(const Section& s) {
  return s.y1 / 2 - s.y0 / 2 + 1;
}

// Ray entry bytes of the stamp buffer's word: 4 per depth buffer, 16 per colour layer read.
int word_bytes(const std::array<const memory::BlockLayout*, 4>& l) {
  int n = 0;
  for (int b = 0; b < 4; ++b)
    if (l[static_cast<std::size_t>(b)]) n += kDepthInputPixelBytes[b];
  return std::max(n, 1);
}
}  // namespace

DepthStamps::DepthStamps(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
                         const std::array<const memory::BlockLayout*, 4>& layouts, int depth_bits,
                         Tick core_period_ps)
    : buffer("depth stamp buffer", 2 * std::uint64_t(cfg.accumulator_rays), word_bytes(layouts),
             cfg.pipelines, 1),
      cfg_(cfg),
      f_(f),
      mem_(mem),
      layouts_(layouts),
      depth_bits_(depth_bits),
      period_(core_period_ps) {
  on_ = std::any_of(layouts_.begin(), layouts_.end(), [](auto* l) { return l != nullptr; });
  sections_ = f_.plan->sections.size();
  if (!on_) return;
  int most = 0;  // stamps of the largest section
  for (const Section& s : f_.plan->sections) most = std::max(most, stamps_x(s) * stamps_y(s));
  for (int b = 0; b < 4; ++b) {
    const memory::BlockLayout* l = layouts_[static_cast<std::size_t>(b)];
    if (!l) continue;
    block_bytes_[b] = std::size_t(l->bursts_per_block()) * mem_.burst_bytes();
    half_bytes_[b] = std::size_t(most) * block_bytes_[b];
    bytes_[b].assign(2 * half_bytes_[b], 0);
  }
  left_.assign(sections_, 0);
  ready_ps_.assign(sections_, 0);
  sent_all_.assign(sections_, 0);
}

bool DepthStamps::send(Cycle, Tick now_ps) {
  int sent = 0;
  Cycle mcycle = kNever;
  while (sent < cfg_.pixel_issue_per_cycle && next_ < sections_) {
    // The half of section next_'s set is free once section next_ - 2 has been written out.
    if (std::uint64_t(next_) >= f_.sections_written + 2) break;
    if (outstanding_ >= std::uint64_t(cfg_.request_queue)) break;
    const Section& s = f_.plan->sections[next_];
    if (!open_) {
      open_ = true;
      sx_ = s.x0 / 2;
      sy_ = s.y0 / 2;
      b_ = 0;
      k_ = 0;
      while (!layouts_[static_cast<std::size_t>(b_)]) ++b_;
    }
    const memory::BlockLayout& l = *layouts_[static_cast<std::size_t>(b_)];
    const std::uint64_t addr = l.burst_address(sx_, sy_, 0, k_);
    if (mcycle == kNever) mcycle = mem_.clock().cycle_at_or_after(now_ps);
    if (!mem_.send(addr, false, mcycle)) break;
    // Where the burst's bytes go: buffer b_, half of the section's set, its stamp, burst k_.
    const std::size_t stamp =
        std::size_t(sy_ - s.y0 / 2) * std::size_t(stamps_x(s)) + std::size_t(sx_ - s.x0 / 2);
    const std::size_t at = (s.index % 2) * half_bytes_[b_] + stamp * block_bytes_[b_] +
                           std::size_t(k_) * mem_.burst_bytes();
    f_.burst_owner.push_back({kStampOwner, static_cast<std::uint32_t>(reads_.size())});
    reads_.push_back({static_cast<std::uint32_t>(next_), static_cast<std::uint8_t>(b_), at});
    ++left_[next_];
    ++outstanding_;
    queue_high_water = std::max(queue_high_water, outstanding_);
    ++bursts_read;
    bytes_read += mem_.burst_bytes();
    ++sent;
    // Next burst: the stamp's bursts of this buffer, then the next buffer read, then the next
    // stamp (x fastest).
    if (++k_ < l.bursts_per_block()) continue;
    k_ = 0;
    do ++b_;
    while (b_ < 4 && !layouts_[static_cast<std::size_t>(b_)]);
    if (b_ < 4) continue;
    b_ = 0;
    while (!layouts_[static_cast<std::size_t>(b_)]) ++b_;
    ++stamps_read;
    if (++sx_ <= s.x1 / 2) continue;
    sx_ = s.x0 / 2;
    if (++sy_ <= s.y1 / 2) continue;
    open_ = false;
    sent_all_[next_] = 1;
    ++next_;
  }
  return sent > 0;
}

void DepthStamps::on_read(const BurstOwner& o, Tick ready_ps, const std::uint8_t* data) {
  if (o.word >= reads_.size())
    fail("BadCompletion", "stamp read {} was never sent by the depth stamp reader", o.word);
  const Read& r = reads_[o.word];
  if (data) std::memcpy(bytes_[r.buffer].data() + r.at, data, mem_.burst_bytes());
  buffer.write(1);
  --outstanding_;
  --left_[r.section];
  ready_ps_[r.section] = std::max(ready_ps_[r.section], ready_ps);
}

bool DepthStamps::ready(int section, Cycle c) const {
  const std::size_t k = static_cast<std::size_t>(section);
  // Readable from the cycle after the last burst has left the data bus.
  return sent_all_[k] && left_[k] == 0 && Tick(c) * period_ >= ready_ps_[k] + period_;
}

std::size_t DepthStamps::offset(int set, int b, const Section& s, int x, int y) const {
  const std::size_t stamp =
      std::size_t(y / 2 - s.y0 / 2) * std::size_t(stamps_x(s)) + std::size_t(x / 2 - s.x0 / 2);
  return std::size_t(set) * half_bytes_[b] + stamp * block_bytes_[b] +
         std::size_t((y & 1) * 2 + (x & 1)) * std::size_t(kDepthInputPixelBytes[b]);
}

std::uint32_t DepthStamps::depth(int set, const Section& s, int x, int y, int k) {
  buffer.read(1);
  return unpack_depth(bytes_[k].data() + offset(set, k, s, x, y), depth_bits_);
}

void DepthStamps::colour(int set, const Section& s, int x, int y, int b, std::int64_t out[4]) {
  buffer.read(1);
  const std::uint8_t* p = bytes_[b].data() + offset(set, b, s, x, y);
  for (int c = 0; c < 4; ++c) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(p[4 * c + i]) << (8 * i);
    out[c] = std::int64_t(v);
  }
}

}  // namespace vpsim::sequencer
