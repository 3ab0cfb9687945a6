// OpacityCorrector — alpha correction for the actual sample spacing, by table.
//
// The host fills a per-view table of 2^B entries (B = opacity_index_bits, default 4096
// entries): entry i = round(2^F · (1 - (1 - i/(2^B - 1))^e)), e = Δ/Δ₀, computed in double
// and rounded half-even once; entry 0 = 0 and entry 2^B - 1 = 1.0 exactly.
// Port in = alpha in U1.F; index = round(a · (2^B - 1) / 2^F) (round half up; a 12-bit
// table alpha expanded by the classifier maps back to its own code exactly); out = the entry,
// U1.F. Bypassed (out = in) when correction is disabled or under MIP, MinIP and
// sum-and-count. The entries keep F (16) bits rather than 12: at sampling factor 8 the
// corrected alpha of a 1/4095 table alpha is 1/32760, which a 12-bit entry would round to 0.
#pragma once

#include <cstdint>
#include <vector>

#include "pipelines/datapath.h"

namespace vpsim::pipelines {

// 1 - (1 - a)^e in double, accurate for small a.
double corrected_opacity(double a, double e);

class OpacityCorrector {
 public:
  OpacityCorrector() = default;
  OpacityCorrector(bool enabled, double exponent, int index_bits, int color_frac);
  // The chip's index unit alone (enabled, no table: the chip reads its table SRAM at index()).
  OpacityCorrector(int index_bits, int color_frac)
      : enabled_(true),
        frac_(color_frac),
        max_index_((int64_t{1} << index_bits) - 1),
        half_(int64_t{1} << (color_frac - 1)) {}

  int64_t operator()(int64_t a) const {
    if (!enabled_) return a;
    return table_[index(a)];
  }
  // The table index of alpha a (the address the chip reads its opacity-table SRAM at).
  std::size_t index(int64_t a) const {
    const int64_t i = (a * max_index_ + half_) >> frac_;
    return static_cast<std::size_t>(i > max_index_ ? max_index_ : i);
  }
  // Golden form on the same input (attribution only): quantised once to F bits.
  int64_t exact(int64_t a) const;

  bool enabled() const { return enabled_; }
  const std::vector<int64_t>& table() const { return table_; }

 private:
  bool enabled_ = false;
  double exponent_ = 1.0;
  int frac_ = 16;
  int64_t max_index_ = 4095;
  int64_t half_ = 1 << 15;
  std::vector<int64_t> table_;
};

}  // namespace vpsim::pipelines
