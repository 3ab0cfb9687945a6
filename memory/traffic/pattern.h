// Pattern — a source of burst requests for driving the memory system on its own
// (mem-bench, tests). Patterns are memory-side traffic models: physical-sequential,
// uniform random, and slice reads of a volume stored as mini-blocks.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "memory/layout/block_layout.h"

namespace vpsim::memory {

class Pattern {
 public:
  virtual ~Pattern() = default;
  virtual const char* name() const = 0;
  // Next request; false when the pattern is exhausted.
  virtual bool next(std::uint64_t& addr, bool& write) = 0;
};

// Bursts at consecutive physical addresses from `start`, `count` of them.
class SequentialPattern final : public Pattern {
 public:
  SequentialPattern(std::uint64_t start, std::uint64_t burst_bytes, std::uint64_t count,
                    bool write = false)
      : addr_(start), step_(burst_bytes), left_(count), write_(write) {}
  const char* name() const override { return "seq"; }
  bool next(std::uint64_t& addr, bool& write) override {
    if (left_ == 0) return false;
    --left_;
    addr = addr_;
    addr_ += step_;
    write = write_;
    return true;
  }

 private:
  std::uint64_t addr_, step_, left_;
  bool write_;
};

// Uniformly random burst-aligned addresses in [0, region_bytes), reads with probability
// 1 - write_fraction; fixed seed, so runs repeat exactly.
class RandomPattern final : public Pattern {
 public:
  RandomPattern(std::uint64_t region_bytes, std::uint64_t burst_bytes, std::uint64_t count,
                double write_fraction = 0.0, std::uint64_t seed = 1)
      : bursts_(region_bytes / burst_bytes),
        burst_(burst_bytes),
        left_(count),
        wf_(write_fraction),
        rng_(seed) {}
  const char* name() const override { return "random"; }
  bool next(std::uint64_t& addr, bool& write) override {
    if (left_ == 0) return false;
    --left_;
    addr = (rng_() % bursts_) * burst_;
    write = wf_ > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < wf_;
    return true;
  }

 private:
  std::uint64_t bursts_, burst_, left_;
  double wf_;
  std::mt19937_64 rng_;
};

// Reads a volume slab by slab along `axis` (0 = x, 1 = y, 2 = z): every mini-block of
// slab 0, then slab 1, ...; within a slab the next axis varies fastest. One slab of
// mini-blocks holds the two voxel slices the hardware needs together.
class SlicePattern final : public Pattern {
 public:
  SlicePattern(const BlockLayout& layout, int axis, int first_slab = 0, int slabs = -1);
  const char* name() const override { return "slices"; }
  bool next(std::uint64_t& addr, bool& write) override;

 private:
  const BlockLayout& layout_;
  int axis_;
  int n_[3];
  int i_[3] = {0, 0, 0};  // slab, middle, fastest
  int slab_end_;
  int k_ = 0;
  bool done_ = false;
};

}  // namespace vpsim::memory
