// ChipConfig — the hardware configuration of the cycle model (-c HW.yaml), read through
// sim/params: pipelines, core clock, section size, on-chip buffer sizes, request queues,
// stage latencies and the board memory (scope "memory"). docs/cycle-model.md lists the keys.
#pragma once

#include <string>

#include "memory/memory_config.h"
#include "pipelines/timed/timed_pipelines.h"
#include "rtl_models/sram.h"
#include "sim/scene.h"

namespace vpsim {
class Params;
}

namespace vpsim::sequencer {

// The units a scene needs (docs/cycle-model.md, "Only what the scene needs"). A unit it
// leaves off is not built: no pipeline stage, no registers, no SRAM, no counters.
struct DatapathSetup;

struct SceneUnits {
  bool gradients = false;           // central differences + gradient correction: shading,
                                    // gradient-magnitude modulation or filter
  bool magnitude = false;           // gradient magnitude: modulation or filter
  bool shading = false;             // reflectance maps and Phong combination
  bool opacity_correction = false;  // composite modes with opacity correction on
  bool filters = false;             // sample filters (gradient magnitude, alpha ranges)
  int tables = 1;                   // classification lookup tables (fields classified)
  // all = true: every unit is built whatever the scene uses (units: all, for measuring what
  // building only the needed ones saves).
  static SceneUnits of(const Scene& scene, bool all);
  // The same from a datapath programming (the chip built from the command stream).
  static SceneUnits of(const DatapathSetup& setup, bool all);
};

struct StageLatency {
  int gradient = 4;            // gradient estimation, correction and magnitude
  int interpolation = 3;       // bilinear x,y interpolation
  int classification = 1;      // lookup tables and combining units
  int opacity_correction = 1;  // opacity-correction table
  int shading = 6;             // reflectance-map lookup and Phong combination
  int filters = 1;             // sample filters
  int compositing = 3;         // read, blend and write the ray accumulator
};

// Faults a test can inject into the chip model to prove that the cycle = functional identity
// catches them (set from C++ only: no configuration key reaches them). Each breaks one data
// movement; docs/cycle-model.md lists what each does and how it shows.
struct ChipFaults {
  bool release_slab_early = false;   // the z-interpolator releases one slab more than it may
  int fetch_address_bit = -1;        // the VoxelStepper's read addresses have this bit flipped
  bool consume_burst_early = false;  // slabs count as resident one cycle before their last
                                     // burst is written
  int zslice_swap_late = -1;         // the z-slice double buffer swaps one slice late, once: at
                                     // the slice the z-interpolator makes with this number
  bool accumulator_read_before_write = false;  // no ray-accumulator interlock
  // Space leaping: the host's bitmap with every bit set (nothing left out), or with the bit of
  // its leap_clear_block-th set block (in bitmap order) cleared: a block marked empty that is
  // not.
  bool leap_all_ones = false;
  std::int64_t leap_clear_block = -1;
  // Space leaping with the depth unit: the programmings leap_depth_conflict names (where a
  // left-out sample can change the image or a written depth code) accepted and leaped.
  bool leap_depth_unchecked = false;
  // Depth-buffer write-back: each written code lands in the other pixel of its stamp row (one
  // pixel off in x), or the first write-back burst that changes an entry is not sent.
  bool depth_write_shift = false;
  bool depth_write_drop = false;
  // Cut-plane leaping: off (every sample of weight 0 stepped and dropped),
  // or leaving out one sample more at the start of each row it shortens (a sample of weight
  // above 0).
  bool cut_leap_off = false;
  bool cut_leap_one_more = false;
  // Near-bound skipping: one slice (with an inside sample) more left out after the slices in
  // front of a section's near bound, or near-bound skipping off (every sample tested);
  // one row (with an inside sample) more left out after the first row that a slice leaves
  // out for the bound (the next row the rule keeps).
  bool depth_near_one_more = false;
  bool depth_near_row_one_more = false;
  // Near-bound skipping of the leading slices alone (no row of a later slice left out).
  bool depth_near_rows_off = false;
  bool depth_near_off = false;
  // The active sub-volume's base one voxel further along x than SUBVOL_BASE_X says (the fetch
  // and the decode read the box shifted by a voxel).
  bool subvolume_base_x = false;
  // Count model errors and finish the frame (so the faulty image can be compared) instead of
  // stopping at the first.
  bool keep_going = false;
  bool any() const {
    return release_slab_early || fetch_address_bit >= 0 || consume_burst_early ||
           zslice_swap_late >= 0 || accumulator_read_before_write || leap_all_ones ||
           leap_clear_block >= 0 || leap_depth_unchecked || depth_write_shift || depth_write_drop ||
           cut_leap_off || cut_leap_one_more || depth_near_one_more || depth_near_off ||
           depth_near_row_one_more || depth_near_rows_off || subvolume_base_x;
  }
};

struct ChipConfig {
  int pipelines = 4;
  double core_mhz = 250.0;
  // Section size in rays (even); 0 = auto: the largest section whose footprint fits the
  // buffers for the view (sequencer/section_plan: choose_section).
  int section_width = 0;   // rays per section along x_s
  int section_height = 0;  // rays per section along y_s
  // On-chip buffers.
  int voxel_slice_bytes = 160 * 1024;  // voxel slice buffer (k+1 slabs of a footprint)
  int slabs_ahead = 3;                 // k
  int zslice_entries = 20480;          // z-interpolated slice buffer, both halves, voxels
  int accumulator_rays = 4096;         // one ray-accumulator set (there are two)
  int accumulator_banks = 0;           // banks per ray-accumulator set (0 = 2 x pipelines)
  int voxel_slice_write_ports = 2;     // voxel slice buffer: bursts written per cycle
  // Table SRAMs (entries; replicated per pipeline).
  int lut_large_entries = 4096;  // the one classification table that may have 4096 entries
  int lut_small_entries = 256;   // the other classification tables
  int lut_small_count = 3;
  int opacity_entries = 4096;      // opacity-correction table
  int gm_entries = 256;            // gradient-magnitude modulation table
  int rmap_entries = 6144;         // each reflectance cube map (6 faces x 32 x 32)
  int voxel_slice_read_ports = 8;  // voxel slice buffer: words read per cycle (z-interp)
  // Sequencer rates and queues.
  int request_queue = 64;         // outstanding voxel read bursts
  int voxel_issue_per_cycle = 2;  // read bursts sent per core cycle
  int zinterp_voxels_per_cycle = 16;
  int pixel_issue_per_cycle = 1;  // stamp writes sent per core cycle
  // Sample positions the SampleStepper examines per cycle (live ones issue, terminated ones
  // are skipped); 0 = 2 x pipelines.
  int stepper_positions_per_cycle = 0;
  StageLatency latency;
  bool all_units = false;  // units: all (build every unit, for measurement)
  std::uint64_t deadlock_limit = 200000;
  std::uint64_t epoch_cycles = 10000;  // epoch counters in stats.json every this many cycles
  bool timed_load = true;              // simulate the host's volume load through the DDR model
  // Simulation speed only: skip the arithmetic of samples that cannot change their ray
  // (sequencer/sample_datapath.h, "Inert samples"); results and counters are identical.
  bool skip_inert = true;
  // Refuse plans whose slices need more slabs than the buffer holds (tests switch this off
  // to provoke the deadlock report).
  bool check_slab_slots = true;
  // Content-based space leaping (docs/cycle-model.md, "Space leaping"): block edge in cells of
  // the host's bitmap of non-transparent blocks; 0 = off (the VP1000 has no such unit).
  int space_leaping_block = 0;
  memory::MemoryConfig memory;
  ChipFaults faults;  // tests only

  // Reads every key from `p` (the whole configuration; memory.* from its "memory" scope).
  static ChipConfig from_params(const Params& p);
  // The smallest deadlock_limit a healthy frame of this configuration never reaches: the
  // driver steps in the longest legitimate stretch without progress (docs/cycle-model.md,
  // Deadlock limit). from_params() refuses a smaller deadlock_limit.
  std::uint64_t min_deadlock_limit() const;
  // Reads a YAML file (empty path = all defaults) plus key=value overrides, refusing unknown
  // keys.
  static ChipConfig load(const std::string& path, const std::vector<std::string>& overrides = {});
  std::string describe() const;
  // Banks of one ray-accumulator set (the two sets are separate SRAMs: 2 x banks() banks).
  int banks() const { return accumulator_banks > 0 ? accumulator_banks : 2 * pipelines; }
  int positions_per_cycle() const {
    return stepper_positions_per_cycle > 0 ? stepper_positions_per_cycle : 2 * pipelines;
  }
  // The on-chip buffers of this configuration (sizes and ports), one definition for the
  // planner's checks and the units that use them.
  rtl::Sram voxel_slice_sram() const;  // 16-byte words (one burst each)
  rtl::Sram zslice_sram() const;       // one z-interpolated voxel (value + gradient) per word
  rtl::Sram accumulator_sram() const;  // both sets; one ray accumulator (RGBA + depth) per word
  rtl::Sram bitmap_sram() const;       // both sets; one termination bit per ray
  // The space-leaping bitmap of `bits` blocks: 32-bit words, one read port (the planner).
  rtl::Sram leap_sram(std::uint64_t bits) const;
  // The pipeline stages of a scene with units `u`, in datapath order; the last is the
  // compositor.
  std::vector<pipelines::StageSpec> stages(const SceneUnits& u) const;
};

}  // namespace vpsim::sequencer
