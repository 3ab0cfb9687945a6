// `vpsim render` of a scene with embedded polygons (docs/geometry.md): the geometry's layers,
// then the multi-pass sequence of Fig. 10 in the chosen tier, one line per pass.
#pragma once

#include <cstdint>
#include <optional>

#include "sim/image.h"
#include "sim/scene.h"
#include "testbench/cli/commands.h"

namespace vpsim {

struct GeometryRun {
  Image image;
  uint64_t samples = 0;
  std::optional<uint64_t> cycles;  // --mode cycle: the passes' sum
  double seconds = 0.0;            // host wall seconds of the passes (rasterisation excluded)
  double cpu = 0.0;                // host CPU seconds of the passes
  int threads = 1;
};

// Rasterises the scene's geometry, renders every pass with a.mode, prints each pass (unless
// a.quiet) and, in cycle mode with --stats, writes the passes' counters as JSON. Options that
// trace one frame (--vcd, --mem-trace, --record, --board) and --reference/--attribution are
// refused with BadOption (the image is several frames).
GeometryRun render_with_geometry(const Scene& scene, const RenderArgs& a, int threads);

}  // namespace vpsim
