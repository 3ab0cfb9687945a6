// GradientCorrector — the upper-triangular gradient-correction matrix of Eq. 10 and the
// block-floating-point normaliser that feeds the reflectance-map lookup.
//
// Host side: G = (LS⁻¹)ᵀ (sequencer/host ViewSetup) is scaled by a common power of two 2^-e so
// that its largest |entry| lies in [1/2, 1), and each entry is rounded half-even to gcorr_frac
// fraction bits (signed, gcorr_frac + 2 bits). Any anisotropy or shear fits: the exponent
// absorbs the scale and only the ratio of entries must be resolved (1:10 keeps 12+ bits in
// the smallest entry at the default 16). The scale factor of the gradient (1/2 of the central
// difference, 1/65535 of the value) is not applied: only the direction is used downstream.
// Datapath: n_i = Σ_{j >= i} G'_ij · D_j, exact (6 multiplies, 3 when G is diagonal),
// D_j with interp_extra_frac fraction bits; then the block-float normaliser shifts all three
// by the same amount (round half even, saturated to ±32767) so that the largest |n_i| lies
// in [2^14, 2^15): a 16-bit signed direction vector. An all-zero result is a zero gradient
// (no direction: only the emissive term lights the sample).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

#include "pipelines/datapath.h"
#include "sim/math.h"

namespace vpsim::pipelines {

class GradientCorrector {
 public:
  GradientCorrector() = default;
  GradientCorrector(const dmat3& g, bool diagonal, int frac);
  // From the coefficient registers (upper triangle, c[row][col]; the lower one is ignored).
  GradientCorrector(const std::array<std::array<int64_t, 3>, 3>& c, bool diagonal, int exponent)
      : c_(c), diagonal_(diagonal), exponent_(exponent) {
    c_[1][0] = c_[2][0] = c_[2][1] = 0;
    if (diagonal_) c_[0][1] = c_[0][2] = c_[1][2] = 0;
  }
  bool diagonal() const { return diagonal_; }

  // Exact corrected gradient (scaled by 2^-e · 2^frac · 2^interp_extra_frac).
  std::array<int64_t, 3> apply(const int32_t d[3]) const {
    if (diagonal_) return {c_[0][0] * d[0], c_[1][1] * d[1], c_[2][2] * d[2]};
    return {c_[0][0] * d[0] + c_[0][1] * d[1] + c_[0][2] * d[2], c_[1][1] * d[1] + c_[1][2] * d[2],
            c_[2][2] * d[2]};
  }
  int multiplies() const { return diagonal_ ? 3 : 6; }
  int exponent() const { return exponent_; }
  int64_t coefficient(int row, int col) const { return c_[row][col]; }

 private:
  std::array<std::array<int64_t, 3>, 3> c_{};  // c_[row][col], upper-triangular
  bool diagonal_ = true;
  int exponent_ = 0;
};

// Block-float normaliser: false for a zero vector; otherwise n scaled to 16-bit signed
// components with the largest magnitude in [2^14, 2^15).
inline bool block_normalise(const std::array<int64_t, 3>& g, std::array<int32_t, 3>& n,
                            int* shift = nullptr) {
  const uint64_t m = static_cast<uint64_t>(
      std::max({g[0] < 0 ? -g[0] : g[0], g[1] < 0 ? -g[1] : g[1], g[2] < 0 ? -g[2] : g[2]}));
  if (m == 0) return false;
  const int s = rtl::detail::msb_index(m) - 14;
  if (shift) *shift = s;
  for (int i = 0; i < 3; ++i)
    n[i] = static_cast<int32_t>(
        saturate(round_shift<rtl::Rounding::RoundHalfEven>(g[i], s), -32767, 32767));
  return true;
}

}  // namespace vpsim::pipelines
