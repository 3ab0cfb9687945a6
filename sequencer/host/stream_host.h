// The host driver's side of the command stream (docs/command-stream.md): for one frame it
// emits the register writes of its datapath programming and of the volume and image format,
// DMAs the per-view tables and the volume's fetch units,
// starts the frame, polls the status and reads back the colour and depth buffers and the
// frame's counters, over any link::HostLink (in-process, file recording, USB).
#pragma once

#include <cstdint>
#include <string>

#include "sequencer/chip_config.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/host_driver.h"
#include "sequencer/link/link.h"
#include "sequencer/pixel_format.h"

namespace vpsim::sequencer {

struct StreamFrame {
  ChipImage image;  // read back by DMA_READ
  // The depth buffers D0, D1 the programming writes, read back by DMA_READ of spaces 13, 14
  // (24-bit codes per pixel; empty: not written).
  std::vector<std::uint32_t> depth_written[2];
  std::string counters_json;       // COUNTER_READ: the frame's counters
  std::uint64_t volume_bytes = 0;  // DMA_WRITE payload of the volume
  std::uint64_t table_bytes = 0;   // DMA_WRITE payload of the tables (and leaping bitmap)
};

// Runs one frame of `scene` with programming `setup` on the chip at the other end of `link`.
StreamFrame stream_frame(link::HostLink& link, const Scene& scene, const DatapathSetup& setup,
                         const ChipConfig& cfg);

// DMA_WRITE packets carry at most this many volume bytes (whole fetch units).
inline constexpr std::uint32_t kDmaChunk = 1u << 16;

}  // namespace vpsim::sequencer
