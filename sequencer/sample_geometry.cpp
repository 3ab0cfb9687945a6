#include "sequencer/sample_geometry.h"

#include <algorithm>
#include <cmath>

namespace vpsim::sequencer {
namespace {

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

SampleGeometry::SampleGeometry(const DatapathSetup& h) : v_(h.view), pf_(h.pf), wb_(h.wb) {
  for (int a = 0; a < 3; ++a) n_[a] = v_.permuted_dims[a];
  ox_ = h.ox, oy_ = h.oy, oz_ = h.oz;
  dxx_ = h.dxx, dxy_ = h.dxy, dxz_ = h.dxz;
  dyx_ = h.dyx, dyy_ = h.dyy, dyz_ = h.dyz;
  dzz_ = h.dzz;
  zmax_ = h.zmax;
  xlo_ = h.xlo, xhi_ = h.xhi, ylo_ = h.ylo, yhi_ = h.yhi;
  crop_ = h.crop;
  for (int a = 0; a < 3; ++a) {
    crop_lo_[a] = h.crop_lo[a];
    crop_hi_[a] = h.crop_hi[a];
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
  clip(xr, dxx_, xlo_, xhi_, first, last);
  clip(yr, dyx_, ylo_, yhi_, first, last);
  if (crop_) {
    clip(xr, dxx_, crop_lo_[v_.axis[0]], crop_hi_[v_.axis[0]], first, last);
    clip(yr, dyx_, crop_lo_[v_.axis[1]], crop_hi_[v_.axis[1]], first, last);
  }
  if (first > last) return {};
  return {static_cast<int>(first), static_cast<int>(last)};
}

}  // namespace vpsim::sequencer
