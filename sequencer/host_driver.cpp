#include "sequencer/host_driver.h"

#include <fmt/format.h>

#include <algorithm>

#include "memory/traffic/stream.h"
#include "sim/error.h"

namespace vpsim::sequencer {
namespace {

// Every burst of every block of a layout, x fastest; remembers the unit of the last one.
class LayoutWrites final : public memory::Pattern {
 public:
  explicit LayoutWrites(const memory::BlockLayout& l) : l_(l) {}
  const char* name() const override { return "volume-load"; }
  bool next(std::uint64_t& addr, bool& write) override {
    const auto& g = l_.grid();
    if (z_ >= g.nz) return false;
    addr = l_.burst_address(x_, y_, z_, k_);
    write = true;
    last_[0] = x_, last_[1] = y_, last_[2] = z_, last_[3] = k_;
    if (++k_ == l_.bursts_per_block()) {
      k_ = 0;
      if (++x_ == g.nx) {
        x_ = 0;
        if (++y_ == g.ny) {
          y_ = 0;
          ++z_;
        }
      }
    }
    return true;
  }
  const int* last() const { return last_; }

 private:
  const memory::BlockLayout& l_;
  int x_ = 0, y_ = 0, z_ = 0, k_ = 0;
  int last_[4] = {0, 0, 0, 0};
};

std::string mib(std::uint64_t bytes) {
  return fmt::format("{:.1f} MiB", double(bytes) / double(1 << 20));
}

}  // namespace

HostDriver::HostDriver(memory::MemorySystem& mem, const FetchGrid& grid, const VolumeFormat& format,
                       const Volume* volume, int width, int height, const PixelFormat& pixel)
    : mem_(mem), grid_(grid), vol_(volume), width_(width), height_(height), pixel_(pixel) {
  const memory::BlockGrid vg{grid.units[0], grid.units[1], grid.units[2], grid.unit_bytes};
  const memory::BlockGrid ig = memory::image_grid(width, height, 8 * pixel.bytes);
  const memory::BlockGrid dg = memory::image_grid(width, height, 32);
  try {
    volume_ = memory::make_block_layout("skewed", mem.map(), vg, 0);
    image_ = memory::make_block_layout("skewed", mem.map(), ig, volume_->local_span());
    depth_ = memory::make_block_layout("skewed", mem.map(), dg,
                                       volume_->local_span() + image_->local_span());
  } catch (const Error& e) {
    if (e.code() != "BadLayout") throw;
    auto bytes = [](const memory::BlockGrid& g) {
      return std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.nz) *
             std::uint64_t(g.block_bytes);
    };
    const auto& geo = mem.map().geometry();
    fail("TooLarge",
         "the volume ({}x{}x{} voxels of {} bits: {} as mini-blocks) and the {}x{} colour and "
         "depth buffers ({}) do not fit the board memory of {} ({} channels of {}); enlarge "
         "memory.geometry.rows or memory.geometry.columns, or add channels",
         format.dims[0], format.dims[1], format.dims[2], format.word_bits, mib(bytes(vg)), width,
         height, mib(bytes(ig) + bytes(dg)), mib(geo.total_bytes()), geo.channels,
         mib(geo.channel_bytes()));
  }
}

void fetch_unit_bytes(const FetchGrid& grid, const Volume& vol, int ux, int uy, int uz,
                      std::uint8_t* out) {
  std::fill_n(out, grid.unit_bytes, std::uint8_t{0});
  const int uvx = grid.unit_voxels[0];
  const int x0 = ux * uvx, y0 = uy * 2, z0 = uz * 2;
  const auto& d = vol.dims;
  // Voxels beyond the volume (odd sizes) pad their mini-block with zeros.
  const int nx = std::min(uvx, d[0] - x0), ny = std::min(2, d[1] - y0), nz = std::min(2, d[2] - z0);
  const bool wide = grid.voxel_bytes == 2;
  for (int vz = 0; vz < nz; ++vz)
    for (int vy = 0; vy < ny; ++vy) {
      const std::uint16_t* row = &vol.words[vol.index(x0, y0 + vy, z0 + vz)];
      for (int vx = 0; vx < nx; ++vx) {
        const int b = grid.byte_of(vx, vy, vz);
        const std::uint16_t w = row[vx];
        out[b] = static_cast<std::uint8_t>(w);
        if (wide) out[b + 1] = static_cast<std::uint8_t>(w >> 8);
      }
    }
}

LoadReport HostDriver::load_volume(bool timed, const UnitSource& source) {
  std::vector<std::uint8_t> own(static_cast<std::size_t>(grid_.unit_bytes));
  if (!source && !vol_)
    fail("NoVolume", "the chip was built from the command stream: its volume comes by DMA only");
  const UnitSource units = source ? source : [&](int ux, int uy, int uz) {
    fetch_unit_bytes(grid_, *vol_, ux, uy, uz, own.data());
    return static_cast<const std::uint8_t*>(own.data());
  };
  // Burst k of a unit: its bytes [k * burst, (k + 1) * burst), zero past the unit's end.
  const int ub = grid_.unit_bytes;
  const auto unit_burst = [&](int ux, int uy, int uz, int k, std::uint8_t* out) {
    const int bb = static_cast<int>(mem_.burst_bytes());
    const std::uint8_t* u = units(ux, uy, uz);
    const int first = k * bb, n = std::clamp(ub - first, 0, bb);
    std::copy_n(u + first, n, out);
    std::fill(out + n, out + bb, std::uint8_t{0});
  };
  LoadReport r;
  const auto& g = volume_->grid();
  const int bpb = volume_->bursts_per_block();
  r.bursts = std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.nz) * std::uint64_t(bpb);
  r.bytes = r.bursts * mem_.burst_bytes();
  if (!timed) {
    // Placed directly into the board store (no DDR traffic).
    std::vector<std::uint8_t> buf(mem_.burst_bytes());
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x)
          for (int k = 0; k < bpb; ++k) {
            unit_burst(x, y, z, k, buf.data());
            mem_.poke(volume_->burst_address(x, y, z, k), buf.data(), buf.size());
          }
    return r;
  }
  LayoutWrites w(*volume_);
  const memory::StreamResult s =
      memory::run_stream(mem_, w, 0, [&](std::uint64_t, std::uint8_t* out) {
        const int* u = w.last();
        unit_burst(u[0], u[1], u[2], u[3], out);
      });
  r.memory_cycles = s.elapsed();
  r.end_ps = mem_.clock().time_of(s.end);
  return r;
}

void HostDriver::place_depth_inputs(const DepthInputs& in) {
  std::uint64_t at = volume_->local_span() + image_->local_span() + depth_->local_span();
  for (int b = 0; b < 4; ++b) {
    if (!in.used(b)) continue;
    // Depth codes in the depth buffer's grid (32-bit pixels); a colour layer's 16-byte
    // pixels: 4 pixels per stamp, as memory::image_grid lays out a stamp.
    const memory::BlockGrid g = b < 2 ? memory::image_grid(width_, height_, 32)
                                      : memory::BlockGrid{(width_ + 1) / 2, (height_ + 1) / 2, 1,
                                                          4 * kDepthInputPixelBytes[b]};
    try {
      input_[b] = memory::make_block_layout("skewed", mem_.map(), g, at);
    } catch (const Error& e) {
      if (e.code() != "BadLayout") throw;
      fail("TooLarge",
           "the depth buffers and colour layers ({}x{} pixels) do not fit the board memory of {} "
           "after the volume and the image buffers; enlarge memory.geometry.rows or "
           "memory.geometry.columns, or add channels",
           width_, height_, mib(mem_.map().geometry().total_bytes()));
    }
    at += input_[b]->local_span();
  }
}

std::array<const memory::BlockLayout*, 4> HostDriver::depth_input_layouts() const {
  return {input_[0].get(), input_[1].get(), input_[2].get(), input_[3].get()};
}

std::uint64_t HostDriver::write_depth_inputs(const DepthInputs& in) {
  std::uint64_t bytes = 0;
  const std::size_t bb = mem_.burst_bytes();
  const std::size_t pixels = std::size_t(width_) * std::size_t(height_);
  for (int b = 0; b < 4; ++b) {
    const memory::BlockLayout* l = input_[b].get();
    if (!l) continue;
    const std::vector<std::uint32_t>* d = b < 2 ? &in.depth[b] : nullptr;
    const std::vector<std::int64_t>* c = b == 2   ? &in.colour_in
                                         : b == 3 ? &in.colour_back
                                                  : nullptr;
    const std::size_t n = d ? d->size() : c->size() / 4;
    if (n != pixels || (c && c->size() != 4 * pixels))
      fail("BadDepthInput", "depth-unit input {}: {} entries for a {}x{} image (one per pixel)", b,
           n, width_, height_);
    const int pb = kDepthInputPixelBytes[b];
    std::vector<std::uint8_t> block(std::size_t(l->bursts_per_block()) * bb);
    for (int sy = 0; sy < l->grid().ny; ++sy)
      for (int sx = 0; sx < l->grid().nx; ++sx) {
        std::fill(block.begin(), block.end(), std::uint8_t{0});
        for (int i = 0; i < 4; ++i) {  // pixels beyond the image: zero
          const int x = 2 * sx + (i & 1), y = 2 * sy + (i >> 1);
          if (x >= width_ || y >= height_) continue;
          const std::size_t p = std::size_t(y) * std::size_t(width_) + std::size_t(x);
          std::uint8_t* out = block.data() + std::size_t(i) * std::size_t(pb);
          if (d) {
            pack_depth((*d)[p], out);
          } else {
            for (int k = 0; k < 4; ++k)
              pack_depth(std::uint32_t((*c)[4 * p + std::size_t(k)]), out + 4 * k);
          }
        }
        for (int k = 0; k < l->bursts_per_block(); ++k)
          mem_.poke(l->burst_address(sx, sy, 0, k), block.data() + std::size_t(k) * bb, bb);
        bytes += block.size();
      }
  }
  return bytes;
}

ChipImage unpack_stamps(const std::vector<std::uint8_t>& colour, const memory::BlockGrid& cg,
                        const std::vector<std::uint8_t>& depth, const memory::BlockGrid& dg,
                        int width, int height, const PixelFormat& pixel, int depth_bits) {
  ChipImage img;
  img.width = width;
  img.height = height;
  img.codes.assign(std::size_t(width) * std::size_t(height) * 5, 0);
  for (int sy = 0; sy < cg.ny; ++sy)
    for (int sx = 0; sx < cg.nx; ++sx) {
      const std::size_t s = std::size_t(sy) * std::size_t(cg.nx) + std::size_t(sx);
      const std::uint8_t* c0 = colour.data() + s * std::size_t(cg.block_bytes);
      const std::uint8_t* d0 = depth.data() + s * std::size_t(dg.block_bytes);
      for (int i = 0; i < 4; ++i) {
        const int x = 2 * sx + (i & 1), y = 2 * sy + (i >> 1);
        if (x >= width || y >= height) continue;
        std::uint64_t* c = img.codes.data() + 5 * (std::size_t(y) * std::size_t(width) + x);
        pixel.unpack(c0 + std::size_t(i) * std::size_t(pixel.bytes), c);
        c[4] = unpack_depth(d0 + std::size_t(i) * 4, depth_bits);
      }
    }
  return img;
}

std::vector<std::uint8_t> HostDriver::read_stamps(const memory::BlockLayout& l,
                                                  std::uint64_t offset, std::uint64_t n) const {
  const memory::BlockGrid& g = l.grid();
  const std::uint64_t block = std::uint64_t(g.block_bytes);
  const std::size_t bb = mem_.burst_bytes();
  std::vector<std::uint8_t> stamp(std::size_t(l.bursts_per_block()) * bb), out;
  out.reserve(n);
  for (std::uint64_t s = offset / block; s * block < offset + n; ++s) {
    const int sx = static_cast<int>(s % std::uint64_t(g.nx));
    const int sy = static_cast<int>(s / std::uint64_t(g.nx));
    for (int k = 0; k < l.bursts_per_block(); ++k)
      mem_.peek(l.burst_address(sx, sy, 0, k), stamp.data() + std::size_t(k) * bb, bb);
    const std::uint64_t lo = std::max(offset, s * block) - s * block;
    const std::uint64_t hi = std::min(offset + n, (s + 1) * block) - s * block;
    out.insert(out.end(), stamp.begin() + static_cast<std::ptrdiff_t>(lo),
               stamp.begin() + static_cast<std::ptrdiff_t>(hi));
  }
  return out;
}

std::vector<std::uint32_t> unpack_depth_stamps(const std::vector<std::uint8_t>& bytes,
                                               const memory::BlockGrid& g, int width, int height,
                                               int depth_bits) {
  std::vector<std::uint32_t> out(std::size_t(width) * std::size_t(height), 0);
  for (int sy = 0; sy < g.ny; ++sy)
    for (int sx = 0; sx < g.nx; ++sx) {
      const std::uint8_t* p =
          bytes.data() +
          (std::size_t(sy) * std::size_t(g.nx) + std::size_t(sx)) * std::size_t(g.block_bytes);
      for (int i = 0; i < 4; ++i) {
        const int x = 2 * sx + (i & 1), y = 2 * sy + (i >> 1);
        if (x >= width || y >= height) continue;
        out[std::size_t(y) * std::size_t(width) + std::size_t(x)] =
            unpack_depth(p + std::size_t(i) * 4, depth_bits);
      }
    }
  return out;
}

std::vector<std::uint32_t> HostDriver::read_depth_buffer(int k, int depth_bits) const {
  const memory::BlockLayout* l = k == 0 || k == 1 ? input_[k].get() : nullptr;
  if (!l)
    fail("BadDepthInput",
         "depth buffer D{} was not placed in board memory (neither read nor "
         "written by the programming)",
         k);
  const memory::BlockGrid& g = l->grid();
  return unpack_depth_stamps(
      read_stamps(*l, 0, std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.block_bytes)),
      g, width_, height_, depth_bits);
}

ChipImage HostDriver::read_image(int depth_bits) const {
  const auto all = [](const memory::BlockLayout& l) {
    const memory::BlockGrid& g = l.grid();
    return std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.block_bytes);
  };
  return unpack_stamps(read_stamps(*image_, 0, all(*image_)), image_->grid(),
                       read_stamps(*depth_, 0, all(*depth_)), depth_->grid(), width_, height_,
                       pixel_, depth_bits);
}

}  // namespace vpsim::sequencer
