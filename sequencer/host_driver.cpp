#include "sequencer/host_driver.h"

#include "memory/traffic/stream.h"

namespace vpsim::sequencer {
namespace {

// Every burst of every block of a layout, x fastest.
class LayoutWrites final : public memory::Pattern {
 public:
  explicit LayoutWrites(const memory::BlockLayout& l) : l_(l) {}
  const char* name() const override { return "volume-load"; }
  bool next(std::uint64_t& addr, bool& write) override {
    const auto& g = l_.grid();
    if (z_ >= g.nz) return false;
    addr = l_.burst_address(x_, y_, z_, k_);
    write = true;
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

 private:
  const memory::BlockLayout& l_;
  int x_ = 0, y_ = 0, z_ = 0, k_ = 0;
};

}  // namespace

HostDriver::HostDriver(memory::MemorySystem& mem, const FetchGrid& grid, int width, int height)
    : mem_(mem) {
  memory::BlockGrid vg{grid.units[0], grid.units[1], grid.units[2], grid.unit_bytes};
  volume_ = memory::make_block_layout("skewed", mem.map(), vg, 0);
  image_ = memory::make_block_layout("skewed", mem.map(), memory::image_grid(width, height, 32),
                                     volume_->local_span());
}

LoadReport HostDriver::load_volume(bool timed) {
  LoadReport r;
  const auto& g = volume_->grid();
  r.bursts = std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.nz) *
             std::uint64_t(volume_->bursts_per_block());
  r.bytes = r.bursts * mem_.burst_bytes();
  if (!timed) return r;
  LayoutWrites w(*volume_);
  const memory::StreamResult s = memory::run_stream(mem_, w, 0);
  r.memory_cycles = s.elapsed();
  r.end_ps = mem_.clock().time_of(s.end);
  return r;
}

}  // namespace vpsim::sequencer
