// Classifier — one field, one lookup table (256 or 4096 entries: 8-bit R, G, B, 12-bit A).
//
// Ports: in  = an interpolated (interpolate-first) or voxel (classify-first) field value V
//              with `in_frac` fraction bits below the 16-bit internal value;
//        out = R, G, B, A as unsigned U1.F codes (F = color_frac, 1.0 = 2^F).
// Table scaler: unsigned-fraction field — index = round(V · (N-1) / (65535 · 2^in_frac)) by a
// constant multiplier (a 64-bit-fraction constant rounded up, then round half up; bit-identical
// to rounding the exact position), saturated at N-1;
// unsigned-integer field — index = round(V / 2^in_frac) saturated at N-1 (table position
// = value, as in the golden). Table expander (one per channel, a small ROM in hardware):
// c8 -> round(c8 · 2^F / 255), a12 -> round(a12 · 2^F / 4095); 0 and full scale are exact.
// Opacity-weighted colour (classify-first): (a·c) per channel rounded half even to F bits at
// the voxel, and after interpolation c = (a·c) / a by a divider (exact quotient, round half
// up, saturated at 1.0; a = 0 gives c = 0).
// exact(): the table as the piecewise-linear function of the golden (attribution only).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipelines/datapath.h"
#include "sim/scene.h"

namespace vpsim::pipelines {

using Rgba = std::array<int64_t, 4>;

class Classifier {
 public:
  Classifier() = default;
  Classifier(const ClassTable& table, bool fraction_field, int in_frac, int color_frac);
  // The chip's classifier, rebuilt from what the command stream carried: the table's entries
  // as the expander made them (entry_of) and the scaler's field kind and input fraction.
  Classifier(std::vector<Rgba> entries, bool fraction_field, int in_frac);
  // The table expander: 8-bit R, G, B and 12-bit A codes as U1.color_frac.
  static Rgba entry_of(int64_t r, int64_t g, int64_t b, int64_t a, int color_frac);

  int index(int64_t v) const {
    int64_t i;
    if (fraction_) {
      using u128 = unsigned __int128;
      const u128 p = static_cast<u128>(static_cast<uint64_t>(v)) * scale_;
      i = static_cast<int64_t>((p + (static_cast<u128>(1) << (kScaleShift - 1))) >> kScaleShift);
    } else {
      i = round_shift<rtl::Rounding::RoundHalfUp>(v, in_frac_);
    }
    return static_cast<int>(i > last_ ? last_ : i);
  }
  const Rgba& lookup(int64_t v) const { return entries_[index(v)]; }
  // Alpha alone (the same entry's A; a compact copy for the zero-alpha test).
  int32_t alpha(int64_t v) const { return alpha_[index(v)]; }

  // Golden form: the table as a piecewise-linear function of the value (V / 2^in_frac in
  // internal units), RGBA in [0, 1].
  std::array<double, 4> exact(double v_internal) const;

  int size() const { return static_cast<int>(entries_.size()); }
  const Rgba& entry(int i) const { return entries_[i]; }

 private:
  static constexpr int kScaleShift = 64;
  void set_scaler(int n);  // alpha_, last_, scale_ for n entries
  std::vector<Rgba> entries_;
  std::vector<int32_t> alpha_;
  std::vector<std::array<double, 4>> real_;
  bool fraction_ = true;
  int in_frac_ = 0;
  int64_t last_ = 0;
  // ceil((N-1) · 2^64 / (65535 · 2^in_frac)): the product overshoots the exact position by
  // at most 2^-36 of an entry, less than the 2^-21 that separates a non-tie from a half, so
  // the rounding is that of the exact position (ties up).
  uint64_t scale_ = 0;
};

// Opacity weighting at a voxel: (a·c) rounded half even to F bits.
inline int64_t weight_color(int64_t a, int64_t c, int f) {
  return round_shift<rtl::Rounding::RoundHalfEven>(a * c, f);
}

// The divider after interpolation: (a·c) / a rounded half up, saturated at 1.0; 0 when a = 0.
inline int64_t unweight_color(int64_t ac, int64_t a, int f) {
  if (a <= 0) return 0;
  const int64_t one = int64_t{1} << f;
  const int64_t q = ((ac << (f + 1)) / a + 1) >> 1;
  return q > one ? one : q;
}

}  // namespace vpsim::pipelines
