// Procedural volumes made at start-up: the embedded default scene and test scenes need no files.
//
//   shepp-logan     3-D Shepp–Logan head phantom (ten ellipsoids, "modified" contrast),
//                   anti-aliased by 2×2×2 supersampling; values 0..1.
//   marschner-lobb  Marschner & Lobb's test signal (f_M = 6, α = 0.25) on [-1,1]³; values 0..1.
//   sphere          solid ball of radius `radius` (fraction of the half-extent), 2×2×2 AA.
//   gaussians       sum of four fixed Gaussian blobs, values 0..1.
// Values are quantised to codes round(v·(2^bits − 1)) in `bits`-bit words (8 or 16).
#pragma once

#include <cstdint>
#include <array>
#include <string>

#include "sim/volume.h"

namespace vpsim {

struct PhantomSpec {
  std::string kind = "shepp-logan";
  std::array<int, 3> dims{128, 128, 128};
  int bits = 8;  // 8 or 16
  dvec3 spacing{1.0, 1.0, 1.0};
  double radius = 0.8;  // sphere only
};

// The most voxels make_phantom generates (default: every size it accepts). The scene fuzz
// harness lowers it to 64^3: a mutated scene without a size gets the default 128^3, which
// takes longer than the fuzzer's per-input timeout under the sanitizers.
std::int64_t& phantom_voxel_limit();

Volume make_phantom(const PhantomSpec& spec);

}  // namespace vpsim
