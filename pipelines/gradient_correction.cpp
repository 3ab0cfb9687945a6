#include "pipelines/gradient_correction.h"

#include <algorithm>
#include <cmath>

namespace vpsim::pipelines {

GradientCorrector::GradientCorrector(const dmat3& g, bool diagonal, int frac)
    : diagonal_(diagonal) {
  double m = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c) m = std::max(m, std::abs(g[c][r]));  // GLM: g[col][row]
  int e = 0;
  if (m > 0.0) std::frexp(m, &e);  // m = f · 2^e, f in [1/2, 1)
  exponent_ = e;
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c)
      c_[r][c] = static_cast<int64_t>(std::nearbyint(std::ldexp(g[c][r], frac - e)));
  if (diagonal_) c_[0][1] = c_[0][2] = c_[1][2] = 0;
}

}  // namespace vpsim::pipelines
