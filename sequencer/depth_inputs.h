// DepthInputs — the depth unit's input buffers as the host holds them before the frame: the
// depth buffers D0, D1 (24-bit codes) and the colour layers colour_in (the rays' start) and
// colour_back (blended behind at the end) as U1.F accumulator codes (pipelines::layer_code),
// one entry (four for a colour layer) per pixel, row-major from the top-left pixel. An empty
// buffer is one the programming does not read. The host places them in board memory as 2x2
// stamps (HostDriver::place_depth_inputs); the chip reads them through the DDR model
// (DepthStamps). docs/cycle-model.md "Depth stamps".
#pragma once

#include <cstdint>
#include <vector>

namespace vpsim::sequencer {

struct DepthInputs {
  std::vector<std::uint32_t> depth[2];               // D0, D1: 24-bit codes
  std::vector<std::int64_t> colour_in, colour_back;  // 4 U1.F codes (R, G, B, A) per pixel
  // Buffer b (0 D0, 1 D1, 2 colour_in, 3 colour_back) is read by the programming.
  bool used(int b) const {
    return b < 2 ? !depth[b].empty() : b == 2 ? !colour_in.empty() : !colour_back.empty();
  }
  bool any() const { return used(0) || used(1) || used(2) || used(3); }
};

// Bytes per pixel of buffer b in board memory: a depth code in a 32-bit word (the pixel
// writer's depth format, pack_depth); a colour layer's four codes as 32-bit words (U1.F, at
// most 32 bits: the output pixel format would round them to output_bits).
inline constexpr int kDepthInputPixelBytes[4] = {4, 4, 16, 16};

}  // namespace vpsim::sequencer
