// ChipConfig — the hardware configuration of the cycle model (-c HW.yaml), read through
// sim/params: pipelines, core clock, section size, on-chip buffer sizes, request queues,
// stage latencies and the board memory (scope "memory"). docs/cycle-model.md lists the keys.
#pragma once

#include <string>

#include "memory/memory_config.h"

namespace vpsim {
class Params;
}

namespace vpsim::sequencer {

struct StageLatency {
  int gradient = 4;        // gradient estimation and correction (shaded scenes only)
  int interpolation = 3;   // bilinear x,y interpolation
  int classification = 2;  // lookup tables, opacity correction
  int shading = 6;         // reflectance-map lookup and Phong combination (shaded only)
  int compositing = 3;     // blend into the ray accumulator
  // Cycles from issue until the compositor has written the ray accumulator. The gradient
  // stage exists when gradients are needed (shading, gradient-magnitude modulation or
  // filter), the shading stage only when shading.
  int total(bool gradients, bool shaded) const {
    return interpolation + classification + compositing + (gradients ? gradient : 0) +
           (shaded ? shading : 0);
  }
};

struct ChipConfig {
  int pipelines = 4;
  double core_mhz = 250.0;
  int section_width = 32;   // rays per section along x_s
  int section_height = 32;  // rays per section along y_s
  // On-chip buffers.
  int voxel_slice_bytes = 160 * 1024;  // voxel slice buffer (k+1 slabs of a footprint)
  int slabs_ahead = 3;                 // k
  int zslice_entries = 20480;          // z-interpolated slice buffer, both halves, voxels
  int accumulator_rays = 4096;         // one ray-accumulator set (there are two)
  // Sequencer rates and queues.
  int request_queue = 64;         // outstanding voxel read bursts
  int voxel_issue_per_cycle = 2;  // read bursts sent per core cycle
  int zinterp_voxels_per_cycle = 16;
  int pixel_issue_per_cycle = 1;  // stamp writes sent per core cycle
  StageLatency latency;
  std::uint64_t deadlock_limit = 200000;
  bool timed_load = true;  // simulate the host's volume load through the DDR model
  // Refuse plans whose slices need more slabs than the buffer holds (tests switch this off
  // to provoke the deadlock report).
  bool check_slab_slots = true;
  memory::MemoryConfig memory;

  // Reads every key from `p` (the whole configuration; memory.* from its "memory" scope).
  static ChipConfig from_params(const Params& p);
  // Reads a YAML file (empty path = all defaults) plus key=value overrides, refusing unknown
  // keys.
  static ChipConfig load(const std::string& path, const std::vector<std::string>& overrides = {});
  std::string describe() const;
};

}  // namespace vpsim::sequencer
