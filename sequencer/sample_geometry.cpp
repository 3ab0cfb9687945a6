#include "sequencer/sample_geometry.h"

#include <algorithm>
#include <cmath>

namespace vpsim::sequencer {
namespace {

// Register value of x with f fraction bits (round half to even, as the host rounds).
std::int64_t to_code(double x, int f) {
  return static_cast<std::int64_t>(std::nearbyint(std::ldexp(x, f)));
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}
std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  return -floor_div(-a, b);
}

// Narrows [first, last] to the x with lo <= a + b·x <= hi.
void clip(std::int64_t a, std::int64_t b, std::int64_t lo, std::int64_t hi, std::int64_t& first,
          std::int64_t& last) {
  if (b == 0) {
    if (a < lo || a > hi) last = first - 1;
    return;
  }
  std::int64_t f, l;
  if (b > 0) {
    f = ceil_div(lo - a, b);
    l = floor_div(hi - a, b);
  } else {
    f = ceil_div(hi - a, b);
    l = floor_div(lo - a, b);
  }
  first = std::max(first, f);
  last = std::min(last, l);
}

}  // namespace

SampleGeometry::SampleGeometry(const ViewSetup& view, const Scene& scene,
                               const pipelines::DatapathConfig& cfg)
    : v_(view), pf_(cfg.position_frac) {
  for (int a = 0; a < 3; ++a) n_[a] = v_.permuted_dims[a];
  ox_ = to_code(v_.origin_xv, pf_);
  oy_ = to_code(v_.origin_yv, pf_);
  oz_ = to_code(v_.origin_zv, pf_);
  dxx_ = to_code(v_.dxv_xs, pf_);
  dxy_ = to_code(v_.dxv_ys, pf_);
  dxz_ = to_code(v_.dxv_zs, pf_);
  dyx_ = to_code(v_.dyv_xs, pf_);
  dyy_ = to_code(v_.dyv_ys, pf_);
  dyz_ = to_code(v_.dyv_zs, pf_);
  dzz_ = to_code(v_.dzv_zs, pf_);
  xmax_ = std::int64_t(n_[0] - 1) << pf_;
  ymax_ = std::int64_t(n_[1] - 1) << pf_;
  zmax_ = std::int64_t(n_[2] - 1) << pf_;
  crop_ = scene.crop.enabled;
  for (int a = 0; a < 3; ++a) {
    crop_lo_[a] = to_code(scene.crop.lo[a], pf_);
    crop_hi_[a] = to_code(scene.crop.hi[a], pf_);
  }
}

bool SampleGeometry::slice_inside(int zs) const {
  if (!crop_) return true;
  const std::int64_t z = zv(zs);
  const std::int64_t u = v_.flip[2] ? zmax_ - z : z;
  const int a = v_.axis[2];
  return u >= crop_lo_[a] && u <= crop_hi_[a];
}

RowSpan SampleGeometry::row_span(int zs, int ys, int x0, int x1) const {
  std::int64_t first = x0, last = x1;
  if (!slice_inside(zs)) return {};
  const std::int64_t xr = ox_ + std::int64_t(zs) * dxz_ + std::int64_t(ys) * dxy_;
  const std::int64_t yr = oy_ + std::int64_t(zs) * dyz_ + std::int64_t(ys) * dyy_;
  clip(xr, dxx_, 0, xmax_, first, last);
  clip(yr, dyx_, 0, ymax_, first, last);
  if (crop_) {
    clip(xr, dxx_, crop_lo_[v_.axis[0]], crop_hi_[v_.axis[0]], first, last);
    clip(yr, dyx_, crop_lo_[v_.axis[1]], crop_hi_[v_.axis[1]], first, last);
  }
  if (first > last) return {};
  return {static_cast<int>(first), static_cast<int>(last)};
}

}  // namespace vpsim::sequencer
