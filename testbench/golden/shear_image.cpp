// render_golden: shear-image order (paper §3.3, Fig. 6) in double precision.
//
// voxelStepper: for each sample slice z_s, linear interpolation in z_v between the two voxel
// slices around z_v = z_s / z_sampling, of the field value and central-difference gradient
// (classify-first: of the classified RGBA and the gradient), at every voxel (x_v, y_v); the
// per-voxel-slice data is cached (two slices) so that several sample slices share it.
// sampleStepper: walks the slice's footprint in sample space, x_s fastest, then y_s, with
// DDA increments from R⁻¹ (Eq. 7), and interpolates bilinearly in x_v, y_v from the slice
// buffer — true trilinear interpolation with four interpolations per channel and sample.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "sim/error.h"
#include "testbench/golden/golden.h"
#include "testbench/golden/pipeline.h"

namespace vpsim {
namespace {

using golden::ViewSetup;
using namespace golden::detail;

// Range of integer x in [0, n-1] with lo <= a0 + a1*x <= hi, widened by one sample each side
// (the exact per-sample test decides). Empty when first > last.
void footprint(double a0, double a1, double lo, double hi, int n, int& first, int& last) {
  if (a1 == 0.0) {
    if (a0 >= lo && a0 <= hi) {
      first = std::max(first, 0);
      last = std::min(last, n - 1);
    } else {
      first = 0;
      last = -1;
    }
    return;
  }
  double x0 = (lo - a0) / a1, x1 = (hi - a0) / a1;
  if (x0 > x1) std::swap(x0, x1);
  const double f = std::clamp(std::ceil(x0) - 1.0, -1.0, static_cast<double>(n));
  const double l = std::clamp(std::floor(x1) + 1.0, -1.0, static_cast<double>(n));
  first = std::max(first, static_cast<int>(f));
  last = std::min(last, static_cast<int>(l));
}

template <int NC>
class ShearImageRenderer {
 public:
  ShearImageRenderer(const Pipeline& p, int w) : p_(p), v_(p.view), w_(w) {
    nx_ = v_.dims_p[0];
    ny_ = v_.dims_p[1];
    nz_ = v_.dims_p[2];
    const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
    for (auto& c : cache_) c.data.resize(n * NC);
    bzs_.resize(n * NC);
  }

  // The rays of image rows [row0, row1].
  void render(std::vector<Pixel>& px, GoldenStats& st, int row0, int row1) {
    row0_ = row0;
    row1_ = row1;
    const bool btf = p_.mode == BlendMode::BackToFront;
    const int slices = v_.slices;
    for (int k = 0; k < slices; ++k) {
      const int zs = btf ? slices - 1 - k : k;
      sample_stepper(zs, px, st);
    }
  }

 private:
  struct VoxelSlice {
    int index = -1;
    std::vector<double> data;
  };

  // The voxelStepper's per-voxel data of permuted voxel slice zv: NC channels per voxel.
  // Two cached slots; the one holding `keep` is never evicted.
  const double* voxel_slice(int zv, int keep) {
    for (auto& c : cache_)
      if (c.index == zv) return c.data.data();
    VoxelSlice& c = cache_[0].index == keep ? cache_[1] : cache_[0];
    c.index = zv;
    int u[3];
    u[v_.axis[2]] = v_.flip_z ? nz_ - 1 - zv : zv;
    double* out = c.data.data();
    Rec r;
    for (int yv = 0; yv < ny_; ++yv) {
      u[v_.axis[1]] = yv;
      for (int xv = 0; xv < nx_; ++xv, out += NC) {
        u[v_.axis[0]] = xv;
        voxel_record(p_, u[0], u[1], u[2], r);
        for (int k = 0; k < NC; ++k) out[k] = r[k];
      }
    }
    return c.data.data();
  }

  // voxelStepper: the slice Bzs of z-interpolated samples at z_v.
  void voxel_stepper(double zv) {
    const Cell cz = cell(std::clamp(zv, 0.0, static_cast<double>(nz_ - 1)), nz_);
    const double* s0 = voxel_slice(cz.i0, cz.i1);
    const double* s1 = voxel_slice(cz.i1, cz.i0);
    if (cz.f == 0.0) {  // the slice lies on a voxel slice: its data as it is
      slice_ = s0;
      return;
    }
    const std::size_t n = bzs_.size();
    for (std::size_t i = 0; i < n; ++i) bzs_[i] = lerp(s0[i], s1[i], cz.f);
    slice_ = bzs_.data();
  }

  // The z-interpolated record at voxel (x_v, y_v) of the current slice; outside the volume the
  // border record (the same in every slice), or with border mode edge the nearest voxel's.
  const double* record(int xv, int yv) const {
    if (xv < 0 || xv >= nx_ || yv < 0 || yv >= ny_) {
      if (!p_.border_edge) return p_.border.data();
      xv = std::clamp(xv, 0, nx_ - 1);
      yv = std::clamp(yv, 0, ny_ - 1);
    }
    return &slice_[(static_cast<std::size_t>(yv) * nx_ + xv) * NC];
  }

  // sampleStepper for slice z_s.
  void sample_stepper(int zs, std::vector<Pixel>& px, GoldenStats& st) {
    const double zv = zs / v_.z_sampling;
    const dmat4& ri = v_.r_inv;
    const double dxv_xs = ri[0][0], dyv_xs = ri[0][1];
    const double dxv_ys = ri[1][0], dyv_ys = ri[1][1];
    const double xv_slice = ri[3][0] + ri[2][0] * zs;  // originX_v + dx_v z_s · z_s
    const double yv_slice = ri[3][1] + ri[2][1] * zs;
    const double d_slice = v_.depth0 + v_.dDzs * zs;  // Eq. 8

    // Footprint rows: the slice rectangle mapped to sample space (R, Eq. 4).
    const dmat4& r = v_.r;
    double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
    for (int c = 0; c < 4; ++c) {  // the slice rectangle with its one-voxel border
      const double xv = (c & 1) ? nx_ : -1, yv = (c & 2) ? ny_ : -1;
      const double ys = r[0][1] * xv + r[1][1] * yv + r[2][1] * zv + r[3][1];
      ymin = std::min(ymin, ys);
      ymax = std::max(ymax, ys);
    }
    const int y_first = std::max(row0_, static_cast<int>(std::ceil(ymin)) - 1);
    const int y_last = std::min(row1_, static_cast<int>(std::floor(ymax)) + 1);
    if (y_first > y_last) return;

    bool built = false;
    const double lo = -1.0, hix = nx_, hiy = ny_;  // the border included (inside_volume)
    Rec s{};
    for (int ys = y_first; ys <= y_last; ++ys) {
      const double xrow = xv_slice + dxv_ys * ys;
      const double yrow = yv_slice + dyv_ys * ys;
      const double drow = d_slice + v_.dDys * ys;
      int first = 0, last = w_ - 1;
      footprint(xrow, dxv_xs, lo, hix, w_, first, last);
      footprint(yrow, dyv_xs, lo, hiy, w_, first, last);
      if (first > last) continue;
      double xv = xrow + dxv_xs * first;
      double yv = yrow + dyv_xs * first;
      double d = drow + v_.dDxs * first;
      Pixel* prow = px.data() + static_cast<std::size_t>(ys) * w_;
      for (int xs = first; xs <= last; ++xs, xv += dxv_xs, yv += dyv_xs, d += v_.dDxs) {
        if (!inside_volume(p_, xv, yv, zv) || !inside_crop(p_, xv, yv, zv)) continue;
        Pixel& pix = prow[xs];
        if (pix.done) {
          count_ended(pix, st);
          continue;
        }
        if (p_.depth_testing && !depth_pass(p_, pix, static_cast<std::size_t>(ys) * w_ + xs, d, st))
          continue;
        if (!built) {
          voxel_stepper(zv);
          built = true;
        }
        // Bilinear interpolation in x_v, y_v of the z-interpolated slice (and its border).
        const Cell cx = border_cell(xv), cy = border_cell(yv);
        const double* b00 = record(cx.i0, cy.i0);
        const double* b01 = record(cx.i1, cy.i0);
        const double* b10 = record(cx.i0, cy.i1);
        const double* b11 = record(cx.i1, cy.i1);
        for (int k = 0; k < NC; ++k)
          s[k] = lerp(lerp(b00[k], b01[k], cx.f), lerp(b10[k], b11[k], cx.f), cy.f);
        ++st.samples;
        if (process_sample(p_, pix, s, d, cut_weight(p_, xv, yv, zv))) ++st.rays_terminated;
      }
    }
  }

  const Pipeline& p_;
  const ViewSetup& v_;
  int w_;
  int row0_ = 0, row1_ = -1;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  VoxelSlice cache_[2];
  std::vector<double> bzs_;
  const double* slice_ = nullptr;  // Bzs of the current slice (bzs_ or a cached voxel slice)
};

}  // namespace

Image render_golden(const Scene& scene, GoldenStats* stats, int threads) {
  if (threads < 1) fail("BadThreads", "thread count {} (it must be at least 1)", threads);
  const auto t0 = std::chrono::steady_clock::now();
  const ViewSetup view = golden::make_view_setup(scene);
  const Pipeline p = make_pipeline(scene, view);
  const int w = scene.camera.width, h = scene.camera.height;
  std::vector<Pixel> px(static_cast<std::size_t>(w) * h);
  start_pixels(p, px);
  GoldenStats st = start_stats(view, px.size());
  // Bands of image rows, one renderer (and voxel-slice cache) each; counters summed.
  const int bands = std::min(threads, h);
  std::vector<GoldenStats> band_stats(bands);
  golden::for_each_band(bands, [&](int b) {
    int first, last;
    golden::band_rows(b, bands, h, first, last);
    if (p.classify_first || p.leaves > 1) {
      ShearImageRenderer<7> r(p, w);
      r.render(px, band_stats[b], first, last);
    } else {
      ShearImageRenderer<4> r(p, w);
      r.render(px, band_stats[b], first, last);
    }
  });
  add_band_stats(band_stats, st);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Image img = finish_image(p, px, w, h, "golden", st);
  if (stats) *stats = st;
  return img;
}

}  // namespace vpsim
