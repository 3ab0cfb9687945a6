// Compositor — per-ray accumulation in every blend mode, early ray termination, depth.
//
// Accumulators: colour C_r, C_g, C_b and alpha A in U1.F (F = color_frac, 1.0 = 2^F), every
// product rounded half even to F bits, every sum saturated at 1.0.
//   FrontToBack  t = 1 - A (exact); w = round(t·a) (opacity-weighted) or t; C += round(w·c);
//                A += round(t·a).
//   BackToFront  C = round(a·c) (or c) + round((1 - a)·C); A = a + round((1 - a)·A).
//   MIP / MinIP  keep the sample whose extremum channel is strictly larger / smaller than the
//                kept one (full U1.F compare; equal values keep the first).
//   SumAndCount  S += round(a · 4095 / 2^F) (12-bit alpha codes; sum_bits, saturating),
//                N += 1 (count_bits, saturating).
//   None         the accumulator is not changed (only the depth rule below runs).
//   Replace      C = round(a·c) (opacity-weighted) or c, A = a: the last composited sample of
//                the ray (front to back: the farthest) wins; a sample of alpha 0 replaces too.
// Early ray termination (FrontToBack): the ray stops once A ≥ θ, θ a threshold_bits code
// (round(θ·(2^b - 1))), compared exactly: A·(2^b - 1) ≥ θ_code·2^F.
// Depth: the depth DDA value (depth_frac bits) rounded half up to a depth_bits code of the
// viewport range [0, 1], saturated; recorded by the golden's rules (first alpha > 0, or the
// last processed sample for DepthOutput::Termination).
#pragma once

#include <cstdint>

#include "pipelines/classifier.h"
#include "pipelines/datapath.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

struct RayAccumulator {
  int64_t c[4] = {0, 0, 0, 0};  // U1.F (sum-and-count: c[0] = sum, c[1] = count)
  int64_t depth = 0;            // depth code
  bool done = false;
  bool have_depth = false;
  bool have_sample = false;
};

struct CompositorConfig {
  BlendMode mode = BlendMode::FrontToBack;
  bool weighted = true;
  int ext = 3;
  bool ert = false;
  int64_t ert_code = 0;  // threshold code
  int ert_bits = 12;
  DepthOutput depth_mode = DepthOutput::FirstNonZero;
  int f = 16;
  int depth_frac = 40;
  int depth_bits = 24;
  int64_t sum_max = (int64_t{1} << 24) - 1;
  int64_t count_max = (int64_t{1} << 24) - 1;

  static CompositorConfig make(const Scene& s, const DatapathConfig& c);
};

inline int64_t mul_round(int64_t a, int64_t b, int f) {
  return round_shift_half_even(a * b, f);
}

// Depth DDA value -> depth_bits code of [0, 1].
inline int64_t depth_code(int64_t d, const CompositorConfig& k) {
  const __int128 num = static_cast<__int128>(d) * ((int64_t{1} << k.depth_bits) - 1);
  const int64_t hi = (int64_t{1} << k.depth_bits) - 1;
  if (num <= 0) return 0;
  const __int128 q = (num + (static_cast<__int128>(1) << (k.depth_frac - 1))) >> k.depth_frac;
  return q > hi ? hi : static_cast<int64_t>(q);
}

// The colour and alpha stages of the blend modes on U1.F accumulator channels acc (R, G, B, A)
// with a sample s (R, G, B, A); `weighted`: the blend weights the sample colour by its alpha.
// Shared by composite() and the last blend (last_blend below).
[[gnu::always_inline]] inline void blend_front_to_back(int64_t* acc, const int64_t* s,
                                                       bool weighted, int f) {
  const int64_t one = int64_t{1} << f;
  const int64_t t = one - acc[3];
  const int64_t ta = mul_round(t, s[3], f);
  const int64_t w = weighted ? ta : t;
  for (int i = 0; i < 3; ++i) acc[i] = saturate(acc[i] + mul_round(w, s[i], f), 0, one);
  acc[3] = saturate(acc[3] + ta, 0, one);
}
[[gnu::always_inline]] inline void blend_back_to_front(int64_t* acc, const int64_t* s,
                                                       bool weighted, int f) {
  const int64_t one = int64_t{1} << f;
  const int64_t a = s[3];
  const int64_t t = one - a;
  for (int i = 0; i < 3; ++i)
    acc[i] = saturate((weighted ? mul_round(a, s[i], f) : s[i]) + mul_round(t, acc[i], f), 0, one);
  acc[3] = saturate(a + mul_round(t, acc[3], f), 0, one);
}
[[gnu::always_inline]] inline void blend_replace(int64_t* acc, const int64_t* s, bool weighted,
                                                 int f) {
  for (int i = 0; i < 3; ++i) acc[i] = weighted ? mul_round(s[3], s[i], f) : s[i];
  acc[3] = s[3];
}

// The last blend (sim/scene.h LastBlend; docs/datapath.md row 28d): the back layer's entry b
// (U1.F codes, pipelines::layer_code) is the sample, the ray's result c the accumulator, in
// the blend modes' own stages. VLI's pre-weighted modes (front_to_back, back_to_front; the
// layer is premultiplied) are the stages without weighting, the unweighted ones weight C_b by
// A_b; replace takes the entry as it is.
inline void last_blend(int64_t c[4], const int64_t b[4], LastBlend m, int f) {
  switch (m) {
    case LastBlend::FrontToBack:
    case LastBlend::FrontToBackUnweighted:
      blend_front_to_back(c, b, m == LastBlend::FrontToBackUnweighted, f);
      break;
    case LastBlend::BackToFront:
    case LastBlend::BackToFrontUnweighted:
      blend_back_to_front(c, b, m == LastBlend::BackToFrontUnweighted, f);
      break;
    case LastBlend::Replace:
      blend_replace(c, b, false, f);
      break;
    case LastBlend::None:
      break;
  }
}

// composite's arithmetic with the colour fraction f = k.f, an int or a Width<N> (pipelines/
// datapath.h).
template <class F>
[[gnu::always_inline]] inline bool composite_at(RayAccumulator& px, const Rgba& c, int64_t depth,
                                                const CompositorConfig& k, F f) {
  const int64_t a = c[3];
  switch (k.mode) {
    case BlendMode::FrontToBack: {
      blend_front_to_back(px.c, c.data(), k.weighted, f);
      if (k.depth_mode == DepthOutput::Termination || (!px.have_depth && a > 0)) {
        px.depth = depth_code(depth, k);
        px.have_depth = true;
      }
      if (k.ert && static_cast<__int128>(px.c[3]) * ((int64_t{1} << k.ert_bits) - 1) >=
                       static_cast<__int128>(k.ert_code) << f) {
        px.done = true;
        return true;
      }
      return false;
    }
    case BlendMode::BackToFront: {
      blend_back_to_front(px.c, c.data(), k.weighted, f);
      if (k.depth_mode == DepthOutput::Termination) {
        if (!px.have_depth) {
          px.depth = depth_code(depth, k);
          px.have_depth = true;
        }
      } else if (a > 0) {
        px.depth = depth_code(depth, k);
        px.have_depth = true;
      }
      return false;
    }
    case BlendMode::Mip:
    case BlendMode::MinIp: {
      const bool better = !px.have_sample || (k.mode == BlendMode::Mip ? c[k.ext] > px.c[k.ext]
                                                                       : c[k.ext] < px.c[k.ext]);
      if (better) {
        for (int i = 0; i < 4; ++i) px.c[i] = c[i];
        px.have_sample = true;
      }
      break;
    }
    case BlendMode::SumAndCount: {
      const int64_t a12 = (a * 4095 + (int64_t{1} << (f - 1))) >> f;
      px.c[0] = saturate(px.c[0] + a12, 0, k.sum_max);
      px.c[1] = saturate(px.c[1] + 1, 0, k.count_max);
      break;
    }
    case BlendMode::None:
      break;
    case BlendMode::Replace:
      blend_replace(px.c, c.data(), k.weighted, f);
      px.have_sample = true;
      break;
  }
  if (k.depth_mode == DepthOutput::Termination || (!px.have_depth && a > 0)) {
    px.depth = depth_code(depth, k);
    px.have_depth = true;
  }
  return false;
}

// Composites one classified, shaded, corrected sample; returns true when the ray terminates.
// The default colour fraction as a constant.
[[gnu::always_inline]] inline bool composite(RayAccumulator& px, const Rgba& c, int64_t depth,
                                             const CompositorConfig& k) {
  return at_widths<kDefaultWidths.color_frac>(
      [&](auto f) { return composite_at(px, c, depth, k, f); }, k.f);
}

// The value the output takes of channel k of a ray (U1.F): the accumulator, except that MIP
// and MinIP, which keep the selected sample's own colour, give it premultiplied by its alpha
// (RHE) when the blend is opacity-weighted, as the composite modes' colour is (a white table
// then gives a transparent black, not a white, ray where the kept alpha is 0).
inline int64_t output_value(const RayAccumulator& a, int k, const CompositorConfig& c) {
  if (k < 3 && c.weighted && (c.mode == BlendMode::Mip || c.mode == BlendMode::MinIp))
    return mul_round(a.c[k], a.c[3], c.f);
  return a.c[k];
}

// Output channel: U1.F accumulator -> `bits`-bit unsigned-fraction code, round half up,
// saturated.
inline int64_t output_code(int64_t c, int f, int bits) {
  const int64_t full = (int64_t{1} << bits) - 1;
  return saturate((c * full + (int64_t{1} << (f - 1))) >> f, 0, full);
}

}  // namespace vpsim::pipelines
