#include "pipelines/opacity_correction.h"

#include <cmath>

namespace vpsim::pipelines {

double corrected_opacity(double a, double e) {
  if (a <= 0.0) return 0.0;
  if (a >= 1.0) return 1.0;
  if (a < 0.0625) return -std::expm1(e * std::log1p(-a));
  return 1.0 - std::exp(e * std::log(1.0 - a));
}

OpacityCorrector::OpacityCorrector(bool enabled, double exponent, int index_bits, int color_frac)
    : enabled_(enabled),
      exponent_(exponent),
      frac_(color_frac),
      max_index_((int64_t{1} << index_bits) - 1),
      half_(int64_t{1} << (color_frac - 1)) {
  table_.resize(static_cast<std::size_t>(max_index_) + 1);
  const double one = std::ldexp(1.0, color_frac);
  for (int64_t i = 0; i <= max_index_; ++i)
    table_[i] = static_cast<int64_t>(
        std::nearbyint(one * corrected_opacity(static_cast<double>(i) / max_index_, exponent)));
}

int64_t OpacityCorrector::exact(int64_t a) const {
  if (!enabled_) return a;
  const double one = std::ldexp(1.0, frac_);
  return static_cast<int64_t>(std::nearbyint(one * corrected_opacity(a / one, exponent_)));
}

}  // namespace vpsim::pipelines
