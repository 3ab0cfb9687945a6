#include "memory/layout/block_layout.h"

#include <bit>
#include <cstdlib>
#include <numeric>

#include "sim/error.h"

namespace vpsim::memory {

BlockLayout::BlockLayout(const AddressMap& map, const BlockGrid& grid, std::uint64_t base_local)
    : map_(map),
      grid_(grid),
      base_(base_local),
      channels_(map.geometry().channels),
      channel_shift_(std::has_single_bit(static_cast<unsigned>(map.geometry().channels))
                         ? std::countr_zero(static_cast<unsigned>(map.geometry().channels))
                         : -1) {
  const std::uint64_t burst = map.geometry().burst_bytes();
  if (grid.nx < 1 || grid.ny < 1 || grid.nz < 1 || grid.block_bytes < 1)
    fail("BadParam", "empty block grid {}x{}x{}", grid.nx, grid.ny, grid.nz);
  if (std::uint64_t(grid.block_bytes) % burst != 0)
    fail("BadLayout",
         "a {}-byte block is not a whole number of {}-byte bursts (use BL4 for 8-bit voxels)",
         grid.block_bytes, burst);
  if (base_local % burst != 0)
    fail("BadLayout", "region base 0x{:x} is not burst aligned", base_local);
  bursts_ = static_cast<int>(std::uint64_t(grid.block_bytes) / burst);
}

SkewedBlockLayout::SkewedBlockLayout(const AddressMap& map, const BlockGrid& grid,
                                     std::uint64_t base_local)
    : BlockLayout(map, grid, base_local),
      groups_x_((std::uint64_t(grid.nx) + std::uint64_t(channels_) - 1) / std::uint64_t(channels_)),
      skew_y_(1) {
  if (channel_shift_ < 0) {
    // The y step: coprime to N (so a line along y visits every channel), nearest 0.382 N
    // = N (1 - 1/phi); ties go to the smaller step. 1000 * |s - 0.382 N| in integers.
    long best = -1;
    for (int s = 1; s < channels_; ++s) {
      if (std::gcd(s, channels_) != 1) continue;
      const long d = std::labs(1000L * s - 382L * channels_);
      if (best < 0 || d < best) best = d, skew_y_ = s;
    }
  }
  if (base_ + local_span() > map.geometry().channel_bytes())
    fail("BadLayout", "region of {} bytes per channel at 0x{:x} does not fit in {} bytes",
         local_span(), base_, map.geometry().channel_bytes());
}

std::uint64_t SkewedBlockLayout::local_span() const {
  return groups_x_ * std::uint64_t(grid_.ny) * std::uint64_t(grid_.nz) *
         std::uint64_t(grid_.block_bytes);
}

std::uint64_t LinearBlockLayout::local_span() const {
  // Burst i of the region is in channel i mod N at local base + (i / N) bursts, so every
  // channel spans ceil(bursts / N) bursts (a whole number, so the next region is aligned).
  const std::uint64_t bursts = std::uint64_t(grid_.nx) * std::uint64_t(grid_.ny) *
                               std::uint64_t(grid_.nz) * std::uint64_t(bursts_);
  const std::uint64_t n = std::uint64_t(channels_);
  return (bursts + n - 1) / n * map_.geometry().burst_bytes();
}

std::unique_ptr<BlockLayout> make_block_layout(const std::string& name, const AddressMap& map,
                                               const BlockGrid& grid, std::uint64_t base_local) {
  if (name == SkewedBlockLayout::kName)
    return std::make_unique<SkewedBlockLayout>(map, grid, base_local);
  if (name == LinearBlockLayout::kName)
    return std::make_unique<LinearBlockLayout>(map, grid, base_local);
  fail("UnknownLayout", "unknown block layout '{}' (known: skewed, linear)", name);
}

BlockGrid volume_grid(int x, int y, int z, int voxel_bits) {
  if (voxel_bits != 8 && voxel_bits != 16 && voxel_bits != 32)
    fail("BadParam", "voxel size {} bits is not 8, 16 or 32", voxel_bits);
  return {(x + 1) / 2, (y + 1) / 2, (z + 1) / 2, voxel_bits};  // 8 voxels x bits / 8
}

BlockGrid image_grid(int w, int h, int pixel_bits) {
  if (pixel_bits != 32 && pixel_bits != 64)
    fail("BadParam", "pixel size {} bits is not 32 or 64", pixel_bits);
  return {(w + 1) / 2, (h + 1) / 2, 1, pixel_bits / 2};  // 4 pixels x bits / 8
}

}  // namespace vpsim::memory
