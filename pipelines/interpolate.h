// Interpolator — the linear-interpolation units of the two interpolation steps.
//
// z in the voxelStepper (one lerp per channel per voxel of a z-interpolated slice) and x, y
// in the sampleStepper (three lerps per channel per sample: two in x, one in y; four
// multiplies per sample per channel pair counted as "four multiplies per sample" of the
// bilinear stage when written a(1-w) + b w, three when written a + w(b - a) as here).
//
// Weights: the fixed-point sample position (position_frac fraction bits) rounded half-even to
// weight_bits fraction bits, then split into the cell index and the weight w in
// [0, 2^weight_bits). A position that rounds to the next integer takes the next cell with
// w = 0; the last voxel of an axis always has w = 0 (no neighbour is read).
// Lerp: r = round((a·2^wb + w·(b - a)) · 2^-(wb - up)), round half even, exact before the one
// rounding (rtl::lerp's form); `up` extra fraction bits may be kept (z step: the 16-bit voxel
// values gain interp_extra_frac bits).
#pragma once

#include <algorithm>
#include <cstdint>

#include "pipelines/datapath.h"

namespace vpsim::pipelines {

struct CellWeight {
  int i0 = 0;
  int i1 = 0;
  int32_t w = 0;
};

// Cell and weight of position `pos` (pf fraction bits; the caller's inside test, which takes
// the one-voxel border along x_v and y_v: -2^pf < pos < n·2^pf) on an axis of n voxels, with
// wb-bit weights. i0 = -1 or i1 = n is a border cell (DatapathSetup::border_record).
// Pf, Wb: int or Width<N> (pipelines/datapath.h).
template <class Pf, class Wb>
[[gnu::always_inline]] inline CellWeight cell_weight_at(int64_t pos, Pf pf, Wb wb) {
  const int64_t q = pf > wb ? round_shift_half_even(pos, pf - wb) : pos;
  CellWeight r;
  r.i0 = static_cast<int>(q >> wb);  // arithmetic shift: floor, -1 in the lower border
  r.w = static_cast<int32_t>(q & ((int64_t{1} << wb) - 1));
  r.i1 = r.w ? r.i0 + 1 : r.i0;
  return r;
}
[[gnu::always_inline]] inline CellWeight cell_weight(int64_t pos, int pf, int wb, [[maybe_unused]] int n) {
  // n only names the axis: the inside test bounds pos (a one-voxel axis has a border cell on
  // either side, like any other). The default widths as constants (the sample stepper splits
  // two positions per sample).
  return at_widths<kDefaultWidths.position_frac, kDefaultWidths.weight_bits>(
      [pos](auto pf_, auto wb_) { return cell_weight_at(pos, pf_, wb_); }, pf, wb);
}

// Whether a cell reaches outside an axis of n voxels (a border sample).
inline bool outside(const CellWeight& c, int n) {
  return c.i0 < 0 || c.i1 >= n;
}

// Border mode edge: the cell's indices clamped to the edge voxel.
inline void clamp_to_edge(CellWeight& c, int n) {
  c.i0 = c.i0 < 0 ? 0 : (c.i0 >= n ? n - 1 : c.i0);
  c.i1 = c.i1 < 0 ? 0 : (c.i1 >= n ? n - 1 : c.i1);
}

// a + w (b - a) with wb-bit weight, `up` extra fraction bits in the result, round half even.
inline int64_t lerp_code(int64_t a, int64_t b, int64_t w, int wb, int up = 0) {
  const int64_t num = (a << wb) + w * (b - a);
  const int d = wb - up;
  return d > 0 ? round_shift_half_even(num, d) : num << (-d);
}

}  // namespace vpsim::pipelines
