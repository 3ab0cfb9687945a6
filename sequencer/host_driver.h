// HostDriver — the controlling software's side of a frame: places the volume in board memory
// as fetch units (2x2x2 mini-blocks, or x-pairs of 8-bit mini-blocks so that a unit is one
// burst) through a BlockLayout over the memory's AddressMap, places the colour and depth
// image buffers (2x2 stamps) after it, loads the volume, and reads the image back after the
// frame.
//
// The load writes the voxel bytes: each fetch unit as its mini-blocks (FetchGrid::byte_of),
// through the DDR model as a stream of write bursts (or, with host.timed_load off, placed
// directly into the board store); it ends before the frame starts and is reported apart from
// it. A volume and image buffers that do not fit the board are Error("TooLarge") naming the
// board's size. The read-back takes the pixel writer's stamps from the board store
// (untimed, after the frame) and returns the output codes per pixel; the depth buffers the
// chip writes back are read from their own places the same way.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "memory/layout/block_layout.h"
#include "memory/memory_system.h"
#include "sequencer/depth_inputs.h"
#include "sequencer/pixel_format.h"
#include "sequencer/register_map.h"
#include "sequencer/section_plan.h"
#include "sim/volume.h"

namespace vpsim::sequencer {

struct LoadReport {
  std::uint64_t bursts = 0;
  std::uint64_t bytes = 0;
  Cycle memory_cycles = 0;        // memory clock cycles the load took (0 when not timed)
  Tick end_ps = 0;                // time at which the frame may start
  std::uint64_t table_words = 0;  // words of the per-view tables written into their SRAMs
  // Space leaping: words of the host's bitmap written into its SRAM, and the host CPU time of
  // building it (min-max of the volume and the tables; not simulated time).
  std::uint64_t leap_words = 0;
  double leap_host_seconds = 0.0;
  std::uint64_t depth_bytes = 0;  // depth-unit input stamps written (DepthInputs)
};

// The image as the host reads it back: per pixel R, G, B, A (sum-and-count: sum, count, 0, 0)
// and the depth code, row-major from the top-left pixel.
struct ChipImage {
  int width = 0, height = 0;
  std::vector<std::uint64_t> codes;  // 5 per pixel
};

// The image from its colour and depth buffers as stamp-ordered bytes (2x2 stamps row-major,
// the block_bytes of `colour_grid` and `depth_grid` each: what DMA_READ returns).
ChipImage unpack_stamps(const std::vector<std::uint8_t>& colour,
                        const memory::BlockGrid& colour_grid,
                        const std::vector<std::uint8_t>& depth, const memory::BlockGrid& depth_grid,
                        int width, int height, const PixelFormat& pixel, int depth_bits);

// A depth buffer's codes per pixel (row-major from the top-left pixel) from its stamp-ordered
// bytes (2x2 stamps row-major, 4 bytes per pixel: what DMA_READ of space 13 or 14 returns).
std::vector<std::uint32_t> unpack_depth_stamps(const std::vector<std::uint8_t>& bytes,
                                               const memory::BlockGrid& grid, int width, int height,
                                               int depth_bits);

// The grid.unit_bytes bytes of fetch unit (ux, uy, uz) of `volume`: its mini-blocks
// (FetchGrid::byte_of), voxels beyond the volume (odd sizes) zero. What the host's DMA sends.
void fetch_unit_bytes(const FetchGrid& grid, const Volume& volume, int ux, int uy, int uz,
                      std::uint8_t* out);

// Where the load takes fetch unit (ux, uy, uz)'s unit_bytes bytes from.
using UnitSource = std::function<const std::uint8_t*(int ux, int uy, int uz)>;

class HostDriver {
 public:
  // `volume`: the default source of load_volume (nullptr: a chip built from the command
  // stream, whose volume comes only by DMA).
  HostDriver(memory::MemorySystem& mem, const FetchGrid& grid, const VolumeFormat& format,
             const Volume* volume, int width, int height, const PixelFormat& pixel);

  const memory::BlockLayout& volume_layout() const { return *volume_; }
  const memory::BlockLayout& image_layout() const { return *image_; }
  const memory::BlockLayout& depth_layout() const { return *depth_; }
  const PixelFormat& pixel_format() const { return pixel_; }
  const FetchGrid& grid() const { return grid_; }
  // Writes every fetch unit of the volume into board memory (x fastest, then y, z; each unit
  // as its bursts, the last one zero-padded), the bytes from `units` (default: the scene's
  // volume).
  LoadReport load_volume(bool timed, const UnitSource& units = {});
  // Bytes [offset, offset + n) of a stamp-ordered buffer (the colour or depth layout) from
  // board memory (untimed, after the frame).
  std::vector<std::uint8_t> read_stamps(const memory::BlockLayout& l, std::uint64_t offset,
                                        std::uint64_t n) const;
  // Reads the colour and depth buffers back (after the frame).
  ChipImage read_image(int depth_bits) const;
  // The depth unit's input buffers (DepthInputs): those `in` uses, each as 2x2 stamps of
  // kDepthInputPixelBytes per pixel, placed after the depth buffer in the order D0, D1,
  // colour_in, colour_back (Error "TooLarge" when they do not fit the board).
  void place_depth_inputs(const DepthInputs& in);
  std::array<const memory::BlockLayout*, 4> depth_input_layouts() const;
  // Writes the placed buffers into board memory (untimed, before the frame: the host's DMA);
  // returns the bytes written.
  std::uint64_t write_depth_inputs(const DepthInputs& in);
  // Reads depth buffer D_k (0, 1) back from its place in board memory after the frame (the
  // chip has written it back): one 24-bit code per pixel. Error "BadDepthInput" when D_k was
  // not placed.
  std::vector<std::uint32_t> read_depth_buffer(int k, int depth_bits) const;

 private:
  memory::MemorySystem& mem_;
  FetchGrid grid_;
  const Volume* vol_;
  int width_, height_;
  PixelFormat pixel_;
  std::unique_ptr<memory::BlockLayout> volume_, image_, depth_;
  std::unique_ptr<memory::BlockLayout> input_[4];  // depth-unit inputs (nullptr: not used)
};

}  // namespace vpsim::sequencer
