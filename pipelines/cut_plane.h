// Cut planes and the crop function — the geometric sample tests of the sampleStepper.
//
// Crop (docs/datapath.md, "Crop and cut planes"): each slab a tests lo_a <= u_a <= hi_a on the
// sample's unpermuted position code u (position_frac fraction bits); the three results index
// an 8-entry truth table (bit x + 2y + 4z), into which the host folds the per-slab inverts,
// the two-level AND/OR logic and the output invert.
//
// Cut plane k (registers CutPlaneRegisters):
//   s  = round_half_even((N_x·u_x + N_y·u_y + N_z·u_z) / 2^kNormalFrac) + D    (pf bits)
//   e  = max(−s, s − T, 0)                         distance outside the slab [0, T]
//   w  = 2^F if e = 0; else 0 when R = 0 (hard edge); else
//        2^F − min(2^F, round_half_even(e·R / 2^(pf + kInvFalloffFrac − F)))
//   keep outside: w = 2^F − w.
// N: S2.20 unit-normal components, D: S44.20 distance, T: U44.20 thickness, R: U9.16 the
// reciprocal of the falloff in voxels (0 = no falloff), F = color_frac. The weights of the
// planes multiply (round half even to F bits); the sample's alpha (and, when blending is not
// opacity-weighted, its colour) is multiplied by the product; a sample of weight 0 is dropped.
#pragma once

#include <algorithm>
#include <cstdint>

#include "pipelines/classifier.h"
#include "pipelines/datapath.h"

namespace vpsim::pipelines {

struct CutPlaneRegisters {
  static constexpr int kNormalFrac = 20;      // N: S2.20
  static constexpr int kInvFalloffFrac = 16;  // R: U9.16
  int64_t n[3] = {0, 0, 0};                   // unpermuted axes
  int64_t d = 0;                              // pf fraction bits
  int64_t t = 0;                              // pf fraction bits
  int64_t r = 0;                              // U9.16, 0 = hard edge
  bool keep_inside = true;
};

// The signed distance code s of unpermuted position u (pf fraction bits). |N_a| <= 2^20 and
// |u_a| < 2^33 (positions within 3 volume sizes of 2048 voxels at pf 20): the dot product is
// below 2^55, exact in 64 bits.
inline int64_t cut_distance(const CutPlaneRegisters& c, const int64_t* u) {
  const int64_t dot = c.n[0] * u[0] + c.n[1] * u[1] + c.n[2] * u[2];
  return round_shift_half_even(dot, CutPlaneRegisters::kNormalFrac) + c.d;
}

// The weight (F fraction bits) of one plane at distance code s.
inline int64_t cut_weight(const CutPlaneRegisters& c, int64_t s, int pf, int f) {
  const int64_t one = int64_t{1} << f;
  const int64_t e = s < 0 ? -s : (s > c.t ? s - c.t : 0);
  int64_t w = one;
  if (e > 0) {
    if (c.r == 0) {
      w = 0;
    } else {
      // The falloff is at most 255 voxels: beyond 256 the weight is 0 whatever R, so e is
      // clamped there (e·R < 2^(pf + 8) · 2^25, below 2^62 for pf <= 28).
      const int sh = pf + CutPlaneRegisters::kInvFalloffFrac - f;
      const int64_t prod = std::min(e, int64_t{256} << pf) * c.r;
      w = one - std::min(one, round_shift<rtl::Rounding::RoundHalfEven>(prod, sh));
    }
  }
  return c.keep_inside ? w : one - w;
}

// The product weight of `n` planes at u.
inline int64_t cut_weight(const CutPlaneRegisters* planes, int n, const int64_t* u, int pf, int f) {
  int64_t w = int64_t{1} << f;
  for (int k = 0; k < n && w > 0; ++k)
    w = round_shift_half_even(w * cut_weight(planes[k], cut_distance(planes[k], u), pf, f), f);
  return w;
}

// Applies weight w (0 < w <= 1.0) to a sample: alpha, and colour when not opacity-weighted.
inline void apply_cut(Rgba& c, int64_t w, bool weighted, int f) {
  if (w == int64_t{1} << f) return;
  c[3] = round_shift_half_even(c[3] * w, f);
  if (!weighted)
    for (int k = 0; k < 3; ++k) c[k] = round_shift_half_even(c[k] * w, f);
}

}  // namespace vpsim::pipelines
