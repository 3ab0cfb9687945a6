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
  // The dimensions from the host's registers (h.nx..nz, which both producers of a setup set
  // to view.permuted_dims), like every other field here, not from the copy v_ just made: with
  // -flto GCC 12.2 inlines this into Chip::Chip (h = setup_, in the same Chip) and its
  // post-reload scheduler moved the vector load of v_.permuted_dims[0..1] above the rep movsq
  // that fills v_, so nx() and ny() were the allocation's stale bytes (0) and every section
  // footprint collapsed. A read of the copy's source is correct in any order against the copy.
  n_[0] = h.nx;
  n_[1] = h.ny;
  n_[2] = h.nz;
  ox_ = h.ox, oy_ = h.oy, oz_ = h.oz;
  dxx_ = h.dxx, dxy_ = h.dxy, dxz_ = h.dxz;
  dyx_ = h.dyx, dyy_ = h.dyy, dyz_ = h.dyz;
  dzz_ = h.dzz;
  zmax_ = h.zmax;
  xlo_ = h.xlo, xhi_ = h.xhi, ylo_ = h.ylo, yhi_ = h.yhi;
  crop_ = h.crop;
  crop_function_ = h.crop_function;
  for (int a = 0; a < 3; ++a) {
    crop_lo_[a] = h.crop_lo[a];
    crop_hi_[a] = h.crop_hi[a];
  }
}

bool SampleGeometry::z_in_slab(int zs) const {
  const std::int64_t z = zv(zs);
  const std::int64_t u = v_.flip[2] ? zmax_ - z : z;
  const int a = v_.axis[2];
  return u >= crop_lo_[a] && u <= crop_hi_[a];
}

bool SampleGeometry::slice_inside(int zs) const {
  if (!crop_) return true;
  // The entries of the truth table with this slice's z-slab result: any of them inside?
  const int z = z_in_slab(zs) ? 4 : 0;
  for (int e = 0; e < 4; ++e)
    if ((crop_function_ >> (z + e)) & 1) return true;
  return false;
}

RowSpans SampleGeometry::row_spans(int zs, int ys, int x0, int x1) const {
  RowSpans out;
  if (!slice_inside(zs)) return out;
  std::int64_t first = x0, last = x1;
  const std::int64_t xr = ox_ + std::int64_t(zs) * dxz_ + std::int64_t(ys) * dxy_;
  const std::int64_t yr = oy_ + std::int64_t(zs) * dyz_ + std::int64_t(ys) * dyy_;
  clip(xr, dxx_, xlo_, xhi_, first, last);
  clip(yr, dyx_, ylo_, yhi_, first, last);
  if (first > last) return out;
  if (!crop_) {
    out.span[out.n++] = {static_cast<int>(first), static_cast<int>(last)};
    return out;
  }
  // The x-slab and y-slab intervals of the row (x_v runs along unpermuted axis[0], y_v along
  // axis[1]); the z-slab test is constant over the slice.
  std::int64_t f[2] = {first, first}, l[2] = {last, last};
  clip(xr, dxx_, crop_lo_[v_.axis[0]], crop_hi_[v_.axis[0]], f[0], l[0]);
  clip(yr, dyx_, crop_lo_[v_.axis[1]], crop_hi_[v_.axis[1]], f[1], l[1]);
  const int zbit = z_in_slab(zs) ? 1 << v_.axis[2] : 0;
  // Breakpoints: where a slab interval begins or ends; the tests are constant in between.
  std::int64_t bp[6] = {first, f[0], l[0] + 1, f[1], l[1] + 1, last + 1};
  std::sort(bp, bp + 6);
  for (int i = 0; i + 1 < 6; ++i) {
    const std::int64_t a = std::max(bp[i], first), b = std::min(bp[i + 1], last + 1) - 1;
    if (a > b) continue;
    int bits = zbit;
    for (int k = 0; k < 2; ++k)
      if (f[k] <= l[k] && a >= f[k] && a <= l[k]) bits |= 1 << v_.axis[k];
    if (!((crop_function_ >> bits) & 1)) continue;
    if (out.n > 0 && out.span[out.n - 1].last + 1 == a)
      out.span[out.n - 1].last = static_cast<int>(b);
    else
      out.span[out.n++] = {static_cast<int>(a), static_cast<int>(b)};
  }
  return out;
}

RowSpan SampleGeometry::cells_within(int zs, int ys, int x0, int x1, const int (&lo)[2],
                                     const int (&hi)[2]) const {
  const std::int64_t row[2] = {xv(0, ys, zs), yv(0, ys, zs)}, step[2] = {dxx_, dyx_};
  std::int64_t first = x0, last = x1;
  for (int a = 0; a < 2; ++a) {
    // pipelines::cell_weight splits the position rounded to wb fraction bits, q, into
    // i0·2^wb + w: i0 >= lo exactly when q >= lo·2^wb, and i1 (i0, or i0 + 1 when w > 0)
    // <= hi exactly when q <= hi·2^wb. q does not decrease with the position, and with
    // rounding (pf > wb, half to even) the ties half an LSB below lo·2^wb and above hi·2^wb
    // round to those even numbers: the positions are [plo, phi].
    const std::int64_t qlo = std::int64_t(lo[a]) << wb_, qhi = std::int64_t(hi[a]) << wb_;
    const int s = pf_ - wb_;
    const std::int64_t half = s > 0 ? std::int64_t{1} << (s - 1) : 0;
    const std::int64_t plo = (qlo << s) - half, phi = (qhi << s) + half;
    if (plo > phi) return {};
    clip(row[a], step[a], plo, phi, first, last);
  }
  if (first > last) return {};
  return {static_cast<int>(first), static_cast<int>(last)};
}

}  // namespace vpsim::sequencer
