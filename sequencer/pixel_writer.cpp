#include "sequencer/pixel_writer.h"

#include <algorithm>

#include "pipelines/depth_test.h"

namespace vpsim::sequencer {

PixelWriter::PixelWriter(const ChipConfig& cfg, FrameState& f, memory::MemorySystem& mem,
                         const memory::BlockLayout& image, const memory::BlockLayout& depth,
                         const PixelFormat& format, const DatapathSetup& host,
                         rtl::DataSram<pipelines::RayAccumulator>& accumulators,
                         DepthStamps* stamps)
    : cfg_(cfg),
      f_(f),
      mem_(mem),
      image_(image),
      depth_(depth),
      format_(format),
      host_(host),
      acc_(accumulators),
      stamps_(stamps && stamps->used(3) ? stamps : nullptr) {
  colour_.resize(std::size_t(image.bursts_per_block()) * mem.burst_bytes());
  depth_bytes_.resize(std::size_t(depth.bursts_per_block()) * mem.burst_bytes());
}

void PixelWriter::set_depth_write(rtl::DataSram<pipelines::DepthRecord>* records,
                                  DepthStamps* stamps,
                                  const std::array<const memory::BlockLayout*, 4>& layouts) {
  records_ = records;
  old_ = stamps;
  written_bursts_ = 0;
  for (int k = 0; k < 2; ++k) {
    written_[k] = host_.depth.writes(k) ? layouts[static_cast<std::size_t>(k)] : nullptr;
    if (!written_[k]) continue;
    written_bursts_ += written_[k]->bursts_per_block();
    written_bytes_[k].assign(std::size_t(written_[k]->bursts_per_block()) * mem_.burst_bytes(), 0);
  }
}

// The written buffers' stamp: per pixel the code its filter recorded, else the old entry.
void PixelWriter::pack_written(const SectionDone& d, const Section& s) {
  const int w = s.x1 - s.x0 + 1;
  const std::uint32_t tag = std::uint32_t(s.index) + 1;
  pipelines::DepthRecord rec[4];
  bool in[4] = {false, false, false, false};
  for (int i = 0; i < 4; ++i) {
    const int x = 2 * sx_ + (i & 1), y = 2 * sy_ + (i >> 1);
    if (x > s.x1 || y > s.y1) continue;  // beyond the image: zero, as the host placed it
    in[i] = true;
    rec[i] = records_->read(std::uint64_t(d.set) * std::uint64_t(cfg_.accumulator_rays) +
                                std::uint64_t((y - s.y0) * w + (x - s.x0)),
                            tag);
  }
  for (int k = 0; k < 2; ++k) {
    if (!written_[k]) continue;
    std::vector<std::uint8_t>& out = written_bytes_[k];
    std::fill(out.begin(), out.end(), std::uint8_t{0});
    changed_[k] = false;
    for (int i = 0; i < 4; ++i) {
      if (!in[i]) continue;
      const int x = 2 * sx_ + (i & 1), y = 2 * sy_ + (i >> 1);
      const std::uint32_t was = old_->depth(d.set, s, x, y, k);
      const std::uint32_t code = pipelines::depth_written(host_.depth.write[k], rec[i], was);
      changed_[k] = changed_[k] || code != was;
      // Fault depth_write_shift: the code lands in the stamp's other pixel of its row.
      const int at = cfg_.faults.depth_write_shift ? (i ^ 1) : i;
      pack_depth(code, out.data() + std::size_t(at) * 4);
    }
  }
}

void PixelWriter::written_burst(int j, int& k, int& burst) const {
  k = written_[0] ? 0 : 1;
  if (written_[0] && j >= written_[0]->bursts_per_block()) {
    j -= written_[0]->bursts_per_block();
    k = 1;
  }
  burst = j;
}

// Reads the stamp's four accumulators and packs the colour and depth stamps.
void PixelWriter::pack_stamp(const SectionDone& d, const Section& s) {
  std::fill(colour_.begin(), colour_.end(), std::uint8_t{0});
  std::fill(depth_bytes_.begin(), depth_bytes_.end(), std::uint8_t{0});
  const int w = s.x1 - s.x0 + 1;
  const bool sum = host_.comp.mode == BlendMode::SumAndCount;
  const int cf = host_.cf, ob = host_.cfg.output_bits;
  for (int i = 0; i < 4; ++i) {
    const int x = 2 * sx_ + (i & 1), y = 2 * sy_ + (i >> 1);
    if (x > s.x1 || y > s.y1) continue;  // beyond the image: zero
    const std::uint64_t addr = std::uint64_t(d.set) * std::uint64_t(cfg_.accumulator_rays) +
                               std::uint64_t((y - s.y0) * w + (x - s.x0));
    pipelines::RayAccumulator a = acc_.read(addr, std::uint32_t(s.index) + 1);
    if (stamps_) {  // the last blend: the back layer combined with the ray (LAST_BLEND_MODE)
      std::int64_t back[4];
      stamps_->colour(d.set, s, x, y, 3, back);
      pipelines::last_blend(a.c, back, host_.last_blend, cf);
    }
    std::uint64_t code[4];
    for (int k = 0; k < 4; ++k)
      code[k] = sum ? (k < 2 ? std::uint64_t(a.c[k]) : 0)
                    : std::uint64_t(pipelines::output_code(
                          pipelines::output_value(a, k, host_.comp), cf, ob));
    format_.pack(code, colour_.data() + std::size_t(i) * std::size_t(format_.bytes));
    pack_depth(std::uint32_t(a.have_depth ? a.depth : host_.far_code),
               depth_bytes_.data() + std::size_t(i) * 4);
    ++pixels;
  }
}

bool PixelWriter::write(Cycle c, Tick now_ps) {
  Cause cause = Cause::Idle;
  int sent = 0;
  const Cycle mcycle = mem_.clock().cycle_at_or_after(now_ps);
  const std::size_t bb = mem_.burst_bytes();
  const int colour_bursts = image_.bursts_per_block();
  const int image_bursts = colour_bursts + depth_.bursts_per_block();
  const int bursts = image_bursts + written_bursts_;
  while (sent < cfg_.pixel_issue_per_cycle && !queue_.empty()) {
    const SectionDone& d = queue_.front();
    if (d.ready > c) {
      cause = Cause::Upstream;
      break;
    }
    const Section& s = f_.plan->sections[static_cast<std::size_t>(d.section)];
    if (!open_) {
      open_ = true;
      sx_ = s.x0 / 2;
      sy_ = s.y0 / 2;
      burst_ = 0;
    }
    if (!packed_) {
      pack_stamp(d, s);
      if (written_bursts_) pack_written(d, s);
      packed_ = true;
    }
    if (burst_ >= image_bursts) {  // a written depth buffer's burst
      int k = 0, j = 0;
      written_burst(burst_ - image_bursts, k, j);
      if (cfg_.faults.depth_write_drop && !dropped_ && changed_[k]) {
        dropped_ = true;  // fault: this write-back burst is never sent
      } else {
        const std::uint64_t addr = written_[k]->burst_address(sx_, sy_, 0, j);
        if (!mem_.send(addr, true, mcycle, written_bytes_[k].data() + std::size_t(j) * bb)) {
          cause = Cause::Memory;
          break;
        }
        f_.burst_owner.push_back({});
        ++sent;
        ++depth_bursts;
        depth_bytes += bb;
      }
      if (j + 1 == written_[k]->bursts_per_block()) ++depth_stamps;
    } else {
      const bool colour = burst_ < colour_bursts;
      const int k = colour ? burst_ : burst_ - colour_bursts;
      const std::uint64_t addr =
          colour ? image_.burst_address(sx_, sy_, 0, k) : depth_.burst_address(sx_, sy_, 0, k);
      const std::uint8_t* data =
          (colour ? colour_.data() : depth_bytes_.data()) + std::size_t(k) * bb;
      if (!mem_.send(addr, true, mcycle, data)) {
        cause = Cause::Memory;
        break;
      }
      f_.burst_owner.push_back({});
      ++sent;
      bytes_written += bb;
    }
    if (++burst_ < bursts) continue;
    burst_ = 0;
    packed_ = false;
    ++stamps;
    if (++sx_ > s.x1 / 2) {
      sx_ = s.x0 / 2;
      if (++sy_ > s.y1 / 2) {
        open_ = false;
        const std::uint64_t base = std::uint64_t(d.set) * std::uint64_t(cfg_.accumulator_rays);
        acc_.release(base, std::uint64_t(s.rays()));
        if (records_) records_->release(base, std::uint64_t(s.rays()));
        queue_.pop_front();
        --f_.accumulator_sets_busy;
        ++f_.sections_written;
      }
    }
  }
  if (sent > 0) cause = Cause::Busy;
  cycles.add(cause);
  last_ = cause;
  return sent > 0;
}

void PixelWriter::describe(std::ostream& os) const {
  os << "    pixel writer: " << queue_.size() << " sections waiting"
     << (queue_.empty() ? "" : ", head section " + std::to_string(queue_.front().section)) << "\n";
}

}  // namespace vpsim::sequencer
