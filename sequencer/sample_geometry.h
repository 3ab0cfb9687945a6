// SampleGeometry — the SampleStepper's fixed-point DDA (Fig. 6) and its inside test.
//
// The host rounds the R⁻¹ increments and the origin of the view setup once into DDA
// registers of `position_frac` fraction bits (round half to even; DatapathSetup holds them). Sample
// (x_s, y_s, z_s) is at x_v = ox + z_s·dxz + y_s·dxy + x_s·dxx (and y_v, z_v alike), in permuted
// voxel codes. A sample is inside when −1 < x_v < N_x, −1 < y_v < N_y (the volume and its
// one-voxel border, DatapathSetup::xlo..yhi) and, with a crop, its crop function of the three
// slab tests is true. Along a row every slab test is linear in x_s, so each slab holds one
// interval of the row, solved exactly in integers, and the inside samples form at most four
// spans between the intervals' ends: this is how the SampleStepper leaps over the rest
// (geometry-based space leaping) without visiting it.
#pragma once

#include <cstdint>

#include "sequencer/host/datapath_setup.h"

namespace vpsim::sequencer {

struct RowSpan {
  int first = 0, last = -1;  // inclusive; empty when first > last
  bool empty() const { return first > last; }
  int size() const { return empty() ? 0 : last - first + 1; }
};

// The inside samples of a row as disjoint spans in increasing x_s: the crop function of the
// three slab intervals has at most 6 breakpoints along a row, so at most 4 inside spans.
struct RowSpans {
  static constexpr int kMax = 4;
  RowSpan span[kMax];
  int n = 0;
  bool empty() const { return n == 0; }
  int size() const {
    int t = 0;
    for (int i = 0; i < n; ++i) t += span[i].size();
    return t;
  }
  RowSpan hull() const { return n == 0 ? RowSpan{} : RowSpan{span[0].first, span[n - 1].last}; }
};

class SampleGeometry {
 public:
  explicit SampleGeometry(const DatapathSetup& host);

  const ViewSetup& view() const { return v_; }
  int frac() const { return pf_; }
  int weight_bits() const { return wb_; }
  std::int64_t zmax() const { return zmax_; }
  int width() const { return v_.last_column; }
  int height() const { return v_.last_row; }
  int slices() const { return v_.last_slice; }
  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nz() const { return n_[2]; }

  // z_v code of slice z_s; whether the slice can hold an inside sample (crop along z).
  std::int64_t zv(int zs) const { return oz_ + std::int64_t(zs) * dzz_; }
  bool slice_inside(int zs) const;
  // Inside samples of row y_s of slice z_s, restricted to columns [x0, x1]: their spans, and
  // the span from the first to the last of them.
  RowSpans row_spans(int zs, int ys, int x0, int x1) const;
  RowSpan row_span(int zs, int ys, int x0, int x1) const {
    return row_spans(zs, ys, x0, x1).hull();
  }
  // x_v, y_v codes of sample (x_s, y_s, z_s).
  std::int64_t xv(int xs, int ys, int zs) const {
    return ox_ + std::int64_t(zs) * dxz_ + std::int64_t(ys) * dxy_ + std::int64_t(xs) * dxx_;
  }
  std::int64_t yv(int xs, int ys, int zs) const {
    return oy_ + std::int64_t(zs) * dyz_ + std::int64_t(ys) * dyy_ + std::int64_t(xs) * dyx_;
  }
  // The x_s in [x0, x1] of row y_s of slice z_s whose sample's cells (both indices of
  // pipelines::cell_weight) lie in [lo[0], hi[0]] along x_v and in [lo[1], hi[1]] along y_v:
  // one span, since the indices are monotone along a row.
  RowSpan cells_within(int zs, int ys, int x0, int x1, const int (&lo)[2],
                       const int (&hi)[2]) const;

 private:
  ViewSetup v_;
  int pf_ = 20;
  int wb_ = 12;
  int n_[3] = {1, 1, 1};
  std::int64_t ox_ = 0, oy_ = 0, oz_ = 0, dxx_ = 0, dxy_ = 0, dxz_ = 0, dyx_ = 0, dyy_ = 0,
               dyz_ = 0, dzz_ = 0;
  std::int64_t zmax_ = 0;
  std::int64_t xlo_ = 0, xhi_ = 0, ylo_ = 0, yhi_ = 0;  // inside x_v, y_v: the border included
  bool crop_ = false;
  std::int64_t crop_lo_[3] = {0, 0, 0}, crop_hi_[3] = {0, 0, 0};  // unpermuted axes
  std::uint8_t crop_function_ = 0x80;
  bool z_in_slab(int zs) const;
};

}  // namespace vpsim::sequencer
