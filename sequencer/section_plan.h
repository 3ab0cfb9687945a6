// Section planner — cuts the image into sections of rays and lists, per section, the sample
// slices it steps and the mini-block slabs the VoxelStepper must fetch for them.
//
// A section is a tile of section.width x section.height rays. For each sample slice the
// planner finds the permuted-voxel box of the section's inside samples (from the DDA of
// SampleGeometry), widened by the interpolation neighbour and, when gradients are needed, by
// the central-difference neighbours. The box's voxel slices fall into slabs: one fetch unit
// thick along the unpermuted axis of z_v (a fetch unit is one burst: a 2x2x2 mini-block, or
// two x-adjacent mini-blocks of 8-bit voxels). A slab's footprint is the union of the boxes
// of the slices that need it. Slices without an inside sample are skipped (space leaping).
// The plan is checked against the on-chip SRAMs; a section that does not fit is
// Error("BufferTooSmall") naming the buffer and the shortfall.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sequencer/chip_config.h"
#include "sequencer/host/datapath_setup.h"
#include "sequencer/sample_geometry.h"
#include "sequencer/space_leaping.h"

namespace vpsim::sequencer {

// Fetch units along the unpermuted axes: voxels per unit and units per axis.
struct FetchGrid {
  int unit_voxels[3] = {2, 2, 2};
  int units[3] = {1, 1, 1};
  int unit_bytes = 16;
  int mini_blocks_per_unit = 1;
  int mini_block_bytes = 16;
  int voxel_bytes = 2;
  // Byte of voxel (vx, vy, vz) of a fetch unit (vx < unit_voxels[0], vy, vz < 2): mini-block
  // vx / 2 of the unit, voxel (vx & 1) + 2 vy + 4 vz of the mini-block, little-endian words.
  int byte_of(int vx, int vy, int vz) const {
    return (vx >> 1) * mini_block_bytes + ((vx & 1) + 2 * vy + 4 * vz) * voxel_bytes;
  }
};
FetchGrid make_fetch_grid(const std::array<int, 3>& dims, int voxel_bits, int burst_bytes);

struct SlabWork {
  int lo[3] = {0, 0, 0}, hi[3] = {-1, -1, -1};  // fetch-unit box, unpermuted axes (inclusive)
  int last_use = 0;                             // index of the last slice that needs it
  std::uint64_t units() const {
    std::uint64_t n = 1;
    for (int a = 0; a < 3; ++a) n *= std::uint64_t(hi[a] - lo[a] + 1);
    return n;
  }
};

struct SliceWork {
  int zs = 0;
  int slab_first = 0, slab_last = 0;  // slabs (indices into Section::slabs) it reads
  std::uint32_t voxels = 0;           // footprint voxels the z-interpolator produces
  // The footprint: the permuted voxel cells (x_v, y_v inclusive) the slice's samples
  // interpolate from, i.e. the records the z-interpolator makes (voxels = their count).
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  std::uint64_t inside = 0;  // inside sample positions of the section in this slice
};

struct Section {
  int index = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;      // rays, inclusive
  std::vector<SliceWork> slices;           // non-empty slices in processing order
  std::vector<SlabWork> slabs;             // in fetch order
  std::uint64_t leaped_slice_samples = 0;  // sample positions of skipped slices
  // Per ray (row-major in the section): whether any slice has an inside sample of it. Rays
  // that have none start the section with their termination bit set, so that the bitmap is
  // full exactly when every ray that meets the volume has terminated.
  std::vector<std::uint8_t> lit;
  int lit_rays = 0;
  // Leaping (a LeapBitmap, or cut planes, given to the planner): per slice of `slices` and
  // row of the section (slice-major), the part of the row's inside span that is stepped, in
  // rays from x0: the samples before `first` and after `last` lie in clear blocks or have a
  // cut-plane weight of 0 and are left out (not stepped; their cells not in the footprint);
  // first > last: the whole row is left out. [cut_first, cut_last] is the part the cut planes
  // alone keep (the whole span without cut-plane leaping): a left-out sample outside it is
  // counted as left out by the cut planes, the others as left out by the bitmap. Empty
  // without leaping. Slices whose every row is left out are not in `slices` (nothing fetched
  // or z-interpolated) but in `leaped`, each with the index in `slices` of the slice it
  // precedes, their rows in `leaped_keep` (slice-major, as row_keep). Near-bound skipping
  // leaves out rows the same way (`near`: the whole row is left out because its every inside
  // sample fails the depth tests against the section's bounds; first > last); without leaping
  // row_keep is then filled for every slice (rows not left out keep their whole span).
  struct RowKeep {
    std::int16_t first = 0, last = -1;
    std::int16_t cut_first = 0, cut_last = -1;
    bool near = false;
  };
  struct LeapedSlice {
    int zs = 0;
    int before = 0;
    std::uint64_t inside = 0;
  };
  std::vector<RowKeep> row_keep;
  std::vector<LeapedSlice> leaped;
  std::vector<RowKeep> leaped_keep;
  // Near-bound skipping (docs/cycle-model.md "Near-bound skipping"): the leading slices (in
  // processing order) whose every inside sample fails the depth tests against the section's
  // depth bounds, left out of `slices` (nothing fetched, z-interpolated or stepped); `before`
  // is 0. Their positions are counted at the section's start. `depth_lo`, `depth_hi`: the
  // section's bounds register (the least and greatest entry of D0, D1 over its rays). Rows of
  // the later slices whose every inside sample fails by the same rule are left out through
  // row_keep (RowKeep::near).
  std::vector<LeapedSlice> near;
  std::uint64_t near_inside = 0;
  std::uint32_t depth_lo[2] = {0, 0}, depth_hi[2] = {0, 0};
  const RowKeep* keep(std::size_t slice, int ys) const {
    return row_keep.empty() ? nullptr
                            : &row_keep[slice * std::size_t(y1 - y0 + 1) + std::size_t(ys - y0)];
  }
  const RowKeep* leaped_row(std::size_t leaped_slice, int ys) const {
    return &leaped_keep[leaped_slice * std::size_t(y1 - y0 + 1) + std::size_t(ys - y0)];
  }
  int rays() const { return (x1 - x0 + 1) * (y1 - y0 + 1); }
};

struct SectionPlan {
  std::vector<Section> sections;
  FetchGrid grid;
  bool gradients = false;
  bool back_to_front = false;
  int sections_x = 0, sections_y = 0;
  int section_width = 0, section_height = 0;  // rays
  bool auto_size = false;                     // chosen by choose_section
  std::uint64_t max_slab_units = 0;           // largest slab footprint, fetch units
  std::uint64_t max_slice_voxels = 0;         // largest z-interpolated slice
  int max_slabs_per_slice = 0;
  int max_rays = 0;
  std::uint64_t slabs = 0, units = 0;  // totals over the frame
  std::uint64_t voxels = 0;            // z-interpolated voxels over the frame
  // Space leaping: bitmap bits read by the row tests (one per block a row's scan enters), rows
  // left out whole, rows shortened, slices left out, and the same plan's fetch units and
  // z-interpolated voxels without leaping (same section size).
  bool leaping = false;
  std::uint64_t leap_lookups = 0, leap_rows = 0, leap_trims = 0, leap_slices = 0;
  std::uint64_t units_without_leap = 0, voxels_without_leap = 0;
  // Cut-plane leaping (docs/cycle-model.md, "Cut-plane leaping"): whether the plan leaves out
  // samples of cut-plane weight 0, the inside positions it leaves out for that, and the rows
  // whose every inside sample has weight 0.
  bool cut_leaping = false;
  std::uint64_t cut_positions = 0, cut_rows = 0;
  // Near-bound skipping: whether the plan uses the sections' depth bounds, the leading slices
  // and inside positions it leaves out for them, the rows of later slices it leaves out and
  // their inside positions, and the same plan's slabs, fetch units and z-interpolated voxels
  // without it.
  bool near_skipping = false;
  std::uint64_t near_slices = 0, near_positions = 0;
  std::uint64_t near_rows = 0, near_row_positions = 0;
  std::uint64_t slabs_without_near = 0, units_without_near = 0, voxels_without_near = 0;
  // The slices of the plan without near skipping (their footprints and slab ranges, for the
  // z-interpolator cycles they would have taken: the slices left out, and the larger
  // footprints of those whose rows near skipping leaves out).
  std::vector<SliceWork> near_work;
};

// Near-bound skipping's inputs: the depth unit's registers and the depth buffers the host
// sends (row-major, one 24-bit code per pixel, `width` pixels a row; an empty buffer is not
// read), from which the host computes each section's bounds register (the least and greatest
// entry over the section's rays, as the stamp reader will read them: masked to `depth_bits`).
// `one_more`: ChipFaults::depth_near_one_more (one more slice left out); `row_one_more`:
// ChipFaults::depth_near_row_one_more (one more row left out in each slice that leaves out
// rows); `rows` false: only the leading slices are left out.
struct NearSkip {
  const DatapathSetup* host = nullptr;
  const std::vector<std::uint32_t>* depth[2] = {nullptr, nullptr};
  int width = 0, height = 0, depth_bits = 24;
  bool one_more = false;
  bool row_one_more = false;
  bool rows = true;  // rows of the later slices too (ChipFaults::depth_near_rows_off: not)
};

// Whether near-bound skipping applies to this programming: some depth test decides something
// and every buffer it reads has one entry per pixel.
bool near_skip_applies(const NearSkip& n);

// The part of row span `sp` of row y_s of slice z_s whose samples' cut-plane product weight
// (DatapathSetup::cut_weight at their DDA positions) may be non-zero: every sample of `sp`
// outside it has a plane of weight exactly 0. Exact (docs/cycle-model.md, "Cut-plane
// leaping"): the weight-0 sets are found from the same fixed-point functions by bisection.
RowSpan cut_plane_keep(const SampleGeometry& geo, const DatapathSetup& host, int zs, int ys,
                       RowSpan sp);

// The plan with sections of cfg.section_width x cfg.section_height rays; a size of 0 (auto)
// is chosen by choose_section. A plan that does not fit the buffers is
// Error("BufferTooSmall") naming the buffer, the shortfall and the largest section that fits.
// With `leap` (space leaping) or `cuts` (the cut planes' registers: cut-plane leaping), the
// section size is the one chosen without them (leaping only shrinks footprints, so the plan
// still fits) and the ends of rows whose samples lie in clear blocks or have cut-plane weight
// 0 are left out, whole rows and slices too (Section::row_keep, Section::leaped).
SectionPlan plan_sections(const SampleGeometry& geo, const ChipConfig& cfg, const FetchGrid& grid,
                          bool gradients, bool back_to_front, const LeapBitmap* leap = nullptr,
                          const DatapathSetup* cuts = nullptr, const NearSkip* near = nullptr);

// The largest section (even sizes; the auto dimensions of cfg, both equal when both are auto)
// whose plan fits the buffers for this view, voxel size and k; {0, 0} when none does.
std::pair<int, int> choose_section(const SampleGeometry& geo, const ChipConfig& cfg,
                                   const FetchGrid& grid, bool gradients, bool back_to_front);

// What the plan needs beyond the buffer sizes of `cfg` ("" when it fits).
std::string plan_shortfall(const SectionPlan& plan, const ChipConfig& cfg);

}  // namespace vpsim::sequencer
