// Content-based space leaping (docs/cycle-model.md, "Space leaping"): an on-chip bitmap with one
// bit per block of B x B x B cells of the volume (unpermuted axes), set when a sample whose
// cell lies in the block may change its ray under the current classification, clear when it
// provably cannot. The host builds it (build_leap_bitmap: a min-max of the classified field
// over each block's voxels, then each block's value range against the lookup table the host
// loads) and writes it into the chip's bitmap SRAM with the per-view tables; the section
// planner reads it to leave out the rows of sample slices whose every sample lies in clear
// blocks (those rows are not stepped, and their cells are not fetched or z-interpolated), and
// whole slices when every row is left out.
//
// The rule is conservative: a clear block changes no code of the image or depth.
//  - ZeroAlpha (front-to-back or back-to-front, opacity-weighted, depth at the first non-zero
//    alpha, no termination threshold 0; one table): every table entry a value of the block
//    can index has alpha 0, and a sample of alpha 0 leaves such a ray exactly as it was.
//  - MipRepeat (MIP, one table, interpolate-first, unshaded, no gradient magnitude, no
//    filters, depth at the first non-zero alpha): every such entry has alpha 0 and extremum
//    channel 0, and the ray already holds a sample (the planner never leaves out a ray's
//    first inside sample of its section), so the compositor keeps what it has.
// Other datapaths get no rule (every bit set: nothing is left out).
//
// With the depth unit (docs/cycle-model.md, "Leaping and the depth tests") the rules stay
// exact except in the cases leap_depth_conflict names, which the chip refuses.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sequencer/host/datapath_setup.h"
#include "sim/volume.h"

namespace vpsim::sequencer {

struct LeapBitmap {
  enum class Rule { None, ZeroAlpha, MipRepeat };
  Rule rule = Rule::None;
  int block = 0;                   // cells per block edge (0: no bitmap)
  int nblocks[3] = {0, 0, 0};      // unpermuted axes: ceil((N - 1) / B), at least 1
  std::vector<std::uint8_t> bits;  // x fastest; 1: the block may contribute
  double host_seconds = 0.0;       // host CPU time of the build
  std::uint64_t set = 0;           // bits set

  std::uint64_t size() const { return bits.size(); }
  bool on() const { return block > 0; }
  bool get(int bx, int by, int bz) const {
    return bits[(std::size_t(bz) * std::size_t(nblocks[1]) + std::size_t(by)) *
                    std::size_t(nblocks[0]) +
                std::size_t(bx)] != 0;
  }
};

// Blocks per unpermuted axis of a volume of `dims` voxels with `block` cells per edge:
// ceil((N - 1) / B), at least 1.
void leap_blocks(const std::array<int, 3>& dims, int block, int (&nblocks)[3]);

// The bitmap the chip holds for blocks of `block` cells of a `dims` volume, the rule of its
// own programming `setup` and the bits written into its SRAM (one byte per block, 0 or 1,
// x fastest: the bitmap DMA space). Refusals: NoTable (not one byte per block),
// BadTableEntry (a byte other than 0 or 1).
LeapBitmap leap_bitmap_of(const std::array<int, 3>& dims, int block, const DatapathSetup& setup,
                          std::vector<std::uint8_t> bits);

// The rule the datapath admits (Rule::None when leaving samples out could change a code).
LeapBitmap::Rule leap_rule(const DatapathSetup& host);

// The host's bitmap for `vol` and the tables of `host` with blocks of `block` cells per edge
// (a power of two, 2 .. 64). With Rule::None every bit is set.
LeapBitmap build_leap_bitmap(const Volume& vol, const DatapathSetup& host, int block);

const char* leap_rule_name(LeapBitmap::Rule r);

// Why leaving samples out under the rule of `setup` could change a code with its depth unit's
// programming (empty: it cannot; docs/cycle-model.md, "Leaping and the depth tests"), naming
// the keys. `colour_in`: the front layer's U1.F codes the host sends (R, G, B, A per pixel;
// empty: none). The cases:
//  - the MIP rule with depth tests, unless the extremum channel is alpha, the blend is
//    opacity-weighted and there are no colour layers (a ray whose first sample fails holds no
//    sample, and only then is a left-out sample, of alpha 0, taken as its first and output as
//    nothing at all);
//  - a termination write filter (front to back, or MIP with depth tests) where a ray can start
//    at or above the threshold and still take samples (early termination off, threshold 0 or
//    a colour_in alpha at or above it): it records the ray's first composited sample, whatever
//    its alpha, which may be a left-out one.
std::string leap_depth_conflict(const DatapathSetup& setup,
                                const std::vector<std::int64_t>& colour_in);

}  // namespace vpsim::sequencer
