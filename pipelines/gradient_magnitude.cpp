#include "pipelines/gradient_magnitude.h"

#include <algorithm>
#include <cmath>

#include "sim/error.h"

namespace vpsim::pipelines {

GradientMagnitudeUnit::GradientMagnitudeUnit(double scale, const GradientModulation& gm,
                                             int table_size)
    : scale_(scale), full_scale_(gm.full_scale) {
  if (!(gm.full_scale > 0.0) || gm.table.size() < 2)
    fail("BadModulation", "gradient modulation needs full_scale > 0 and 2+ table entries");
  // K = scale / full_scale · 2^(16 - 8): M has 8 fraction bits, u has 16.
  const double k = scale / gm.full_scale * std::ldexp(1.0, kUFrac - 8);
  int e = 0;
  const double m = std::frexp(k, &e);  // k = m · 2^e, m in [1/2, 1)
  k_mant_ = static_cast<int64_t>(std::nearbyint(std::ldexp(m, 24)));
  k_exp_ = e - 24;
  last_ = table_size - 1;
  table_.resize(table_size);
  const int n = static_cast<int>(gm.table.size());
  for (int i = 0; i < table_size; ++i) {
    const double t = static_cast<double>(i) / last_ * (n - 1);
    const int i0 = std::min(static_cast<int>(t), n - 2);
    const double f = t - i0, a = gm.table[i0], b = gm.table[i0 + 1];
    const double v = a == b ? a : a * (1.0 - f) + b * f;
    table_[i] = static_cast<int64_t>(std::nearbyint(std::ldexp(v, kFactorFrac)));
  }
}

int64_t GradientMagnitudeUnit::relative_magnitude(const std::array<int32_t, 3>& n, int shift) {
  uint64_t s = 0;
  for (int32_t c : n) s += static_cast<uint64_t>(int64_t{c} * c);
  if (s == 0) return 0;
  const rtl::ScaledValue r = rsqrt_.scaled(SumSq::from_raw(static_cast<int64_t>(s)));
  // |n| · 2^8 = S · y · 2^-(frac - 8), rounded half up.
  const unsigned __int128 p = static_cast<unsigned __int128>(s) * r.y;
  const int d = r.frac - 8;
  const int64_t mag =
      static_cast<int64_t>((p + (static_cast<unsigned __int128>(1) << (d - 1))) >> d);
  // u = M · K_m · 2^(K_e + shift), rounded half up, saturated at 2^30.
  const __int128 q = static_cast<__int128>(mag) * k_mant_;
  const int sh = k_exp_ + shift;
  __int128 u;
  if (sh >= 0) {
    u = sh > 40 ? (static_cast<__int128>(1) << 62) : q << sh;
  } else if (-sh >= 120) {
    u = 0;
  } else {
    u = (q + (static_cast<__int128>(1) << (-sh - 1))) >> (-sh);
  }
  const __int128 hi = static_cast<__int128>(1) << 30;
  return static_cast<int64_t>(u > hi ? hi : u);
}

int64_t GradientMagnitudeUnit::to_u(double magnitude) const {
  const double v = std::ldexp(magnitude / full_scale_, kUFrac);
  return static_cast<int64_t>(std::nearbyint(std::clamp(v, 0.0, std::ldexp(1.0, 30))));
}

}  // namespace vpsim::pipelines
