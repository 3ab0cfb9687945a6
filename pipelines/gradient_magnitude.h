// GradientMagnitudeUnit — gradient magnitude, the gradient-magnitude modulation table and the
// gradient-magnitude filter compare.
//
// Port in: the block-normalised corrected gradient n (16-bit components, pipelines/
// gradient_correction.h) and its block shift b, so that G'·D = n · 2^b.
// Datapath: S = n_x² + n_y² + n_z² (exact, < 3·2^30); |n| = S · rsqrt(S) by an
// rtl::RecipSqrt unit (8-bit seed, two Newton steps, 40 internal fraction bits), rounded
// half up to 8 fraction bits (M); the magnitude relative to the modulation's full scale,
// u = m / full_scale with 16 fraction bits, is M · K · 2^b rounded half up (saturated at
// 2^30), K a host constant (24-bit mantissa and exponent) holding the scale of G' and D
// (2^(e - gcorr_frac - interp_extra_frac) · ½ · value scale) divided by full_scale.
// Modulation table: gm_table_size (default 256) entries of U1.12 sampled by the host from the
// scene's piecewise-linear table at u = i/(gm_table_size - 1); index = round(u·(N-1)),
// saturated at N - 1 (u ≥ 1 reads the last entry, like the golden's clamp).
// Filter: lo and hi quantised by the host to the same 16-bit u code, compared inclusively.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipelines/datapath.h"
#include "rtl_models/fixed.h"
#include "rtl_models/recip.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

class GradientMagnitudeUnit {
 public:
  static constexpr int kUFrac = 16;  // fraction bits of u = m / full_scale
  static constexpr int kFactorFrac = 12;
  using SumSq = rtl::Fixed<32, false, 0, rtl::Rounding::Truncate, rtl::Overflow::Wrap>;
  using Rsqrt = rtl::RecipSqrt<SumSq, 8, 2, 40>;

  GradientMagnitudeUnit() = default;
  // `scale`: world magnitude per unit of G'·D (host); table: the scene's modulation.
  GradientMagnitudeUnit(double scale, const GradientModulation& gm, int table_size);
  // The chip's unit, from the K registers (mantissa U1.24, exponent) and the table size; its
  // table is the chip's SRAM (table() empty).
  GradientMagnitudeUnit(int64_t k_mant, int k_exp, int table_size)
      : k_mant_(k_mant), k_exp_(k_exp), last_(table_size - 1) {}
  int64_t k_mant() const { return k_mant_; }
  int k_exp() const { return k_exp_; }

  // u code (16 fraction bits) of a block-normalised gradient; 0 for the zero gradient.
  int64_t relative_magnitude(const std::array<int32_t, 3>& n, int shift);
  // Modulation factor (U1.12) of u.
  int64_t factor(int64_t u) const { return table_[index(u)]; }
  // The modulation-table index of u (the address the chip reads its table SRAM at).
  std::size_t index(int64_t u) const {
    const int64_t i = (u * last_ + (int64_t{1} << (kUFrac - 1))) >> kUFrac;
    return static_cast<std::size_t>(i > last_ ? last_ : i);
  }
  // Host quantisation of a magnitude (world units) to a u code, for the filter bounds.
  int64_t to_u(double magnitude) const;

  double scale() const { return scale_; }
  double full_scale() const { return full_scale_; }
  const std::vector<int64_t>& table() const { return table_; }

 private:
  double scale_ = 1.0, full_scale_ = 1.0;
  int64_t k_mant_ = 0;
  int k_exp_ = 0;
  int64_t last_ = 1;
  std::vector<int64_t> table_;
  Rsqrt rsqrt_;
};

}  // namespace vpsim::pipelines
