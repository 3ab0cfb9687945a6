// BlockLayout — where a 3-D grid of equal blocks (voxel mini-blocks, pixel stamps) lives
// in board memory. Swappable by name: "skewed" (default) and "linear".
//
// A block is `block_bytes` of consecutive channel-local bytes in one channel, read as
// block_bytes / burst_bytes bursts (one BL8 burst for a 16-bit 2x2x2 mini-block or a 32-bit
// 2x2 stamp). burst_address(bx, by, bz, k) is the physical address of burst k.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "memory/address_map/address_map.h"

namespace vpsim::memory {

struct BlockGrid {
  int nx = 1, ny = 1, nz = 1;  // blocks along x, y, z
  int block_bytes = 16;
};

class BlockLayout {
 public:
  BlockLayout(const AddressMap& map, const BlockGrid& grid, std::uint64_t base_local);
  virtual ~BlockLayout() = default;
  virtual const char* name() const = 0;

  const BlockGrid& grid() const { return grid_; }
  int bursts_per_block() const { return bursts_; }
  virtual int channel_of(int bx, int by, int bz) const = 0;
  virtual std::uint64_t burst_address(int bx, int by, int bz, int k) const = 0;
  // Channel-local bytes the region spans from base_local in every channel (place the next
  // region at base_local + local_span()).
  virtual std::uint64_t local_span() const = 0;

 protected:
  const AddressMap& map_;
  BlockGrid grid_;
  std::uint64_t base_;
  int bursts_;
  int channels_;
  int channel_shift_;  // log2(channels_) for a power of two, else -1 (modulo and division)
};

// SkewedBlockLayout "skewed": block (bx, by, bz) goes to channel (bx + s * by + bz) mod N; in
// that channel it is group g = bx / N + ceil(nx / N) * (by + ny * bz), at channel-local byte
// base + g * block_bytes. The y step s is 1 when N is a power of two (the modulo and the
// division are then a mask and a shift); for any other N it is the number coprime to N
// nearest 0.382 N (the golden-ratio step: 5 for 12), so consecutive rows of a footprint
// start far apart in the channel cycle. Every line of blocks along x, y or z visits all N
// channels in turn, so slices along any axis spread evenly, and x-runs stay in one DRAM row.
class SkewedBlockLayout final : public BlockLayout {
 public:
  static constexpr const char* kName = "skewed";
  SkewedBlockLayout(const AddressMap& map, const BlockGrid& grid, std::uint64_t base_local);
  const char* name() const override { return kName; }
  int channel_of(int bx, int by, int bz) const override {
    return channel_shift_ >= 0 ? (bx + by + bz) & (channels_ - 1)
                               : (bx + skew_y_ * by + bz) % channels_;
  }
  std::uint64_t burst_address(int bx, int by, int bz, int k) const override {
    const std::uint64_t gx = channel_shift_ >= 0 ? std::uint64_t(bx) >> channel_shift_
                                                 : std::uint64_t(bx) / std::uint64_t(channels_);
    std::uint64_t g =
        gx + groups_x_ * (std::uint64_t(by) + std::uint64_t(grid_.ny) * std::uint64_t(bz));
    std::uint64_t local = base_ + g * std::uint64_t(grid_.block_bytes) +
                          std::uint64_t(k) * map_.geometry().burst_bytes();
    return map_.compose(channel_of(bx, by, bz), local);
  }
  std::uint64_t local_span() const override;

 private:
  std::uint64_t groups_x_;
  int skew_y_;
};

// LinearBlockLayout "linear": blocks in x-fastest order at consecutive physical addresses
// (the address map's channel interleave alone spreads them). Kept as the unskewed baseline:
// a slice with x fixed then falls in one channel when nx is a multiple of N.
class LinearBlockLayout final : public BlockLayout {
 public:
  static constexpr const char* kName = "linear";
  using BlockLayout::BlockLayout;
  const char* name() const override { return kName; }
  int channel_of(int bx, int by, int bz) const override {
    return map_.decode(burst_address(bx, by, bz, 0)).channel;
  }
  std::uint64_t burst_address(int bx, int by, int bz, int k) const override {
    std::uint64_t i =
        std::uint64_t(bx) +
        std::uint64_t(grid_.nx) * (std::uint64_t(by) + std::uint64_t(grid_.ny) * std::uint64_t(bz));
    const std::uint64_t burst = map_.geometry().burst_bytes();
    return map_.compose(0, base_) + (i * std::uint64_t(bursts_) + std::uint64_t(k)) * burst;
  }
  std::uint64_t local_span() const override;
};

std::unique_ptr<BlockLayout> make_block_layout(const std::string& name, const AddressMap& map,
                                               const BlockGrid& grid, std::uint64_t base_local);

// Grid of 2x2x2 voxel mini-blocks for an X x Y x Z volume of `voxel_bits` (8, 16, 32).
BlockGrid volume_grid(int x, int y, int z, int voxel_bits);
// Grid of 2x2 pixel stamps for a W x H image of `pixel_bits` (32, 64).
BlockGrid image_grid(int w, int h, int pixel_bits);

}  // namespace vpsim::memory
