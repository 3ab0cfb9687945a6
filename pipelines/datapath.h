// DatapathConfig — the widths of the bit-true datapath (docs/datapath.md, the signal table),
// and the run-time-width quantisers the stage functions use.
//
// Every stage in pipelines/ takes its widths from a DatapathConfig, so a width can change
// between runs (error-versus-run-time sweeps) without recompiling. Rounding and saturation
// stay explicit: each stage names its rounding mode (rtl::Rounding) at the call of
// round_shift<> and its range at the call of saturate_*; nothing relies on C++ integer
// behaviour. Codes are held in int64_t, value = code · 2^-F for the signal's F.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>

#include "rtl_models/rounding.h"

namespace vpsim::pipelines {

struct DatapathConfig {
  // --- Field -> internal value -------------------------------------------------------------
  // A field code of 4..16 bits becomes a 16-bit internal value by the VLI rule (unsigned
  // fraction: bit replication / rounding; unsigned integer: zero-extension / drop left bits).
  static constexpr int value_bits = 16;

  // --- Sample positions ------------------------------------------------------------------
  int position_frac = 20;  // fraction bits of x_v, y_v, z_v and their DDA increments
  int depth_frac = 40;     // fraction bits of the depth DDA (D in viewport units)

  // --- Interpolation ---------------------------------------------------------------------
  int weight_bits = 12;       // x, y, z interpolation weights (position rounded to this)
  int interp_extra_frac = 4;  // fraction bits kept below the value/gradient LSB after lerp

  // --- Colour and alpha ------------------------------------------------------------------
  int color_frac = 16;  // colour, alpha, accumulators: unsigned U1.F, 1.0 = 2^F exactly

  // --- Opacity correction ------------------------------------------------------------------
  int opacity_index_bits = 12;  // table index: alpha rounded to this many bits (4096 entries)

  // --- Gradient correction and illumination -----------------------------------------------
  int gcorr_frac = 16;  // G coefficients: signed, |G'| < 2 after the common exponent
  int rmap_size = 32;   // reflectance cube map: 6 faces of S x S entries
  bool rmap_bilinear = true;
  int rmap_frac = 12;       // reflectance entries U4.F (emissive+diffuse sum, specular sum)
  int rmap_coord_frac = 8;  // bilinear weights of the cube-map lookup
  int gm_table_size = 256;  // gradient-magnitude modulation table entries (U1.12)

  // --- Compositing and output --------------------------------------------------------------
  int sum_bits = 24;    // sum-and-count: sum of 12-bit alphas, saturating
  int count_bits = 24;  // sum-and-count: sample count, saturating
  int ert_threshold_bits = 12;
  int depth_bits = 24;
  int output_bits = 8;  // 8 (32-bit RGBA8 pixel) or 16 (64-bit pixel)

  // --- Exact-stage switches (per-stage error attribution) ---------------------------------
  // Each replaces one stage by its exact (double) form; all false is the bit-true datapath.
  bool exact_classification = false;  // table as piecewise-linear function of the exact value
  bool exact_opacity = false;         // 1 - (1 - a)^e in double instead of the table
  bool exact_shading = false;         // Phong in double at the exact normal of the gradient
  bool exact_output = false;          // output pixels unrounded

  // Checks ranges; throws vpsim::Error("BadDatapath") naming the field.
  void validate() const;
  // One line: every width, for reports and image metadata.
  std::string describe() const;
};

// The default widths (DatapathConfig's initialisers), which the stage code specialises for.
inline constexpr DatapathConfig kDefaultWidths{};

// A width known when compiling. The stage functions that take their widths as a template type
// take an int or a Width<N>: the same expressions, which with Width<N> shift by immediates and
// fold their constants. A caller passes Width<N> only where the run-time width is N (one test,
// the int form otherwise), so the results are the same numbers either way.
template <int N>
using Width = std::integral_constant<int, N>;

// f(Width<N>{}...) when every width w is its N (the defaults: one test), else f(w...): how a
// stage function picks the constant form of its widths.
template <int... N, class F, class... W>
[[gnu::always_inline]] inline decltype(auto) at_widths(F&& f, W... w) {
  static_assert(sizeof...(N) == sizeof...(W), "one width N per width w");
  if (((w == N) && ...)) return f(Width<N>{}...);
  return f(w...);
}

// Sets one field from "name=value" (e.g. "weight_bits=10"); throws BadDatapath on an unknown
// name or a value out of range.
void set_datapath_param(DatapathConfig& c, const std::string& assignment);

// num · 2^-d rounded half even, 1 <= d <= 62, |num| < 2^62, branch-free:
// floor((num + 2^(d-1) - 1 + q0) / 2^d) with q0 the last bit of floor(num / 2^d).
// Bit-identical to rtl::detail::shift_right_round<RoundHalfEven> (pipelines_stages_test).
inline int64_t round_shift_half_even(int64_t num, int d) {
  return (num + (int64_t{1} << (d - 1)) - 1 + ((num >> d) & 1)) >> d;
}

// num · 2^-d rounded to an integer by R (d >= 0). |num| < 2^62. Half-even takes the
// branch-free form above (the same numbers).
template <rtl::Rounding R>
inline int64_t round_shift(int64_t num, int d) {
  if (d <= 0) return num << (-d);
  if constexpr (R == rtl::Rounding::RoundHalfEven)
    if (d <= 62) return round_shift_half_even(num, d);
  return rtl::detail::shift_right_round<R>(num, d);
}

// Saturation to an unsigned range [0, hi] / a signed range [lo, hi].
inline int64_t saturate(int64_t v, int64_t lo, int64_t hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

// Unsigned-fraction code of n bits -> 16-bit internal value (VLI rule): widen by repeating
// the code's bits from the top, narrow by rounding to the nearest 16-bit code.
inline uint32_t ufrac_to_16(uint32_t code, int n) {
  if (n == 16) return code;
  if (n < 16) {
    uint32_t r = 0;
    int shift = 16 - n;
    for (; shift > 0; shift -= n) r |= code << shift;
    r |= code >> (-shift);
    return r & 0xFFFFu;
  }
  const uint64_t den = (uint64_t{1} << n) - 1;
  return static_cast<uint32_t>((2 * uint64_t{code} * 65535u + den) / (2 * den));
}

}  // namespace vpsim::pipelines
