#include "pipelines/classifier.h"

#include <algorithm>
#include <cmath>

#include "sim/error.h"

namespace vpsim::pipelines {

Classifier::Classifier(const ClassTable& table, bool fraction_field, int in_frac, int color_frac)
    : fraction_(fraction_field), in_frac_(in_frac) {
  const int n = table.size();
  if (n < 1) fail("EmptyTable", "classifier: the table has no entries");
  entries_.resize(n);
  real_.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& e = table.entries[i];
    entries_[i] = entry_of(e.r, e.g, e.b, std::min<int64_t>(e.a, 4095), color_frac);
    real_[i] = {e.r / 255.0, e.g / 255.0, e.b / 255.0, e.a / 4095.0};
  }
  set_scaler(n);
}

Classifier::Classifier(std::vector<Rgba> entries, bool fraction_field, int in_frac)
    : entries_(std::move(entries)), fraction_(fraction_field), in_frac_(in_frac) {
  const int n = static_cast<int>(entries_.size());
  if (n < 1) fail("EmptyTable", "classifier: the table has no entries");
  set_scaler(n);
}

Rgba Classifier::entry_of(int64_t r, int64_t g, int64_t b, int64_t a, int color_frac) {
  const int64_t one = int64_t{1} << color_frac;
  auto expand = [&](int64_t code, int64_t full) { return (2 * code * one + full) / (2 * full); };
  return {expand(r, 255), expand(g, 255), expand(b, 255), expand(a, 4095)};
}

void Classifier::set_scaler(int n) {
  alpha_.resize(n);
  for (int i = 0; i < n; ++i) alpha_[i] = static_cast<int32_t>(entries_[i][3]);
  last_ = n - 1;
  const unsigned __int128 num = static_cast<unsigned __int128>(n - 1) << kScaleShift;
  const unsigned __int128 den = static_cast<unsigned __int128>(65535) << in_frac_;
  scale_ = static_cast<uint64_t>((num + den - 1) / den);
}

std::array<double, 4> Classifier::exact(double v) const {
  const int n = static_cast<int>(real_.size());
  if (n == 1) return real_[0];
  const double t =
      std::clamp(fraction_ ? v / 65535.0 * (n - 1) : v, 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(t), n - 2);
  const double f = t - i0;
  std::array<double, 4> r;
  for (int k = 0; k < 4; ++k) {
    const double a = real_[i0][k], b = real_[i0 + 1][k];
    r[k] = a == b ? a : a * (1.0 - f) + b * f;
  }
  return r;
}

}  // namespace vpsim::pipelines
