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

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// The bilinear interpolation of one channel, as the sample stepper makes it: lerp_code with no
// extra bits in x between the cell's records c00 -> c01 and c10 -> c11 by wx, then in y by wy.
// Wb: int or Width<N> (the default width as a constant: shifts by immediates). The definition
// of bilinear4 (its scalar twin).
template <class Wb>
[[gnu::always_inline]] inline int32_t bilinear_code(int64_t c00, int64_t c01, int64_t c10,
                                                    int64_t c11, int64_t wx, int64_t wy, Wb wb) {
  const int64_t half = (int64_t{1} << (wb - 1)) - 1;
  auto lerp = [&](int64_t a, int64_t b, int64_t w) {
    const int64_t num = (a << wb) + w * (b - a);
    return (num + half + ((num >> wb) & 1)) >> wb;  // = round_shift_half_even(num, wb)
  };
  return static_cast<int32_t>(lerp(lerp(c00, c01, wx), lerp(c10, c11, wx), wy));
}

// bilinear_code of four consecutive channels, out[k] of c00[k], c01[k], c10[k], c11[k]
// (k = 0..3), for any int32 codes, weights in [0, 2^wb) and wb in [1, 24]: with SSE2 (the
// x86-64 baseline) two channels per operation, else channel by channel. The same numbers
// (Interpolator.Bilinear4IsBilinearCodeInEveryChannel): with u = c + 2^31 (c's bits with the
// sign flipped, in [0, 2^32)) a lerp's numerator u_a (2^wb - w) + u_b w is the scalar's
// a·2^wb + w (b - a) plus 2^31·2^wb, non-negative and below 2^56, exact in a 64-bit lane (the
// products are pmuludq's, 32 × 32 -> 64 bits of the lanes' low halves). Floor and half-even
// rounding of it by 2^wb (the scalar's formula, with logical shifts) give the scalar's result
// plus 2^31, an even number, which keeps the parity the rounding tests; that result, a number
// between the lerp's operands, is again in [0, 2^32), the y lerp's u, and flipping its sign
// bit back gives the code.
template <class Wb>
[[gnu::always_inline]] inline void bilinear4(const int32_t* c00, const int32_t* c01,
                                             const int32_t* c10, const int32_t* c11, int32_t wx,
                                             int32_t wy, Wb wb, int32_t* out) {
#if defined(__SSE2__)
  const __m128i flip = _mm_set1_epi32(INT32_MIN);
  const __m128i count = _mm_cvtsi32_si128(wb);
  const __m128i half = _mm_set1_epi64x((int64_t{1} << (wb - 1)) - 1);
  const __m128i lsb = _mm_set1_epi64x(1);
  const int64_t one = int64_t{1} << wb;
  const __m128i x0 = _mm_set1_epi64x(one - wx), x1 = _mm_set1_epi64x(wx);
  const __m128i y0 = _mm_set1_epi64x(one - wy), y1 = _mm_set1_epi64x(wy);
  // The lerps of the channels in the low halves of a's and b's two 64-bit lanes.
  auto lerp = [&](__m128i a, __m128i b, __m128i w0, __m128i w1) {
    const __m128i num = _mm_add_epi64(_mm_mul_epu32(a, w0), _mm_mul_epu32(b, w1));
    const __m128i q0 = _mm_and_si128(_mm_srl_epi64(num, count), lsb);
    return _mm_srl_epi64(_mm_add_epi64(_mm_add_epi64(num, half), q0), count);
  };
  auto load = [&](const int32_t* p) {
    return _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)), flip);
  };
  auto high = [](__m128i v) { return _mm_srli_epi64(v, 32); };  // the odd channels, moved down
  const __m128i u00 = load(c00), u01 = load(c01), u10 = load(c10), u11 = load(c11);
  const __m128i even = lerp(lerp(u00, u01, x0, x1), lerp(u10, u11, x0, x1), y0, y1);
  const __m128i odd =
      lerp(lerp(high(u00), high(u01), x0, x1), lerp(high(u10), high(u11), x0, x1), y0, y1);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   _mm_xor_si128(_mm_or_si128(even, _mm_slli_epi64(odd, 32)), flip));
#else
  for (int k = 0; k < 4; ++k) out[k] = bilinear_code(c00[k], c01[k], c10[k], c11[k], wx, wy, wb);
#endif
}

}  // namespace vpsim::pipelines
