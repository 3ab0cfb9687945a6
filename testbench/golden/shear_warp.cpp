// render_shear_warp: a VP500-like shear-warp variant in double precision, instrumented to
// count its interpolation lerps (paper Table 1, docs/golden.md "Shear-warp variant").
//
// Base plane: the pixels (i, j) of the permuted voxel grid's z_v = 0 plane. Its ray (i, j)
// runs along the view direction, sheared so that one step in z_v moves it by (s_x, s_y)
// voxels: at voxel slice z_v = k it is at (i + s_x k, j + s_y k), where it is sampled
// bilinearly within that voxel slice (three lerps per channel, none in z). Classification,
// shading and compositing are render_golden's (pipeline.h). Warp: each viewport pixel
// centre's ray meets the base plane at a point whose four base pixels are blended
// bilinearly (RGBA; depth from the nearest base pixel that has one).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "sim/error.h"
#include "testbench/golden/golden.h"
#include "testbench/golden/pipeline.h"

namespace vpsim {
namespace {

using golden::ViewSetup;
using namespace golden::detail;

// Permuted voxel coordinates of unpermuted voxel position u.
dvec3 permuted(const ViewSetup& v, const dvec3& u) {
  const double z = u[v.axis[2]];
  return {u[v.axis[0]], u[v.axis[1]], v.flip_z ? (v.dims_p[2] - 1) - z : z};
}

}  // namespace

Image render_shear_warp(const Scene& scene, ShearWarpStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const ViewSetup view = golden::make_view_setup(scene);
  if (view.z_sampling != 1.0)
    fail("BadSamplingFactor",
         "shear-warp samples on the voxel slices: z sampling factor {} (it must be 1)",
         view.z_sampling);
  const Pipeline p = make_pipeline(scene, view);
  if (p.depth_testing || p.depth_writing || !scene.depth.colour_in.empty() ||
      !scene.depth.colour_back.empty())
    fail("NotSupported",
         "shear-warp: depth buffers and colour layers (they are image-space buffers, and "
         "shear-warp composites on the base plane)");
  const int nx = view.dims_p[0], ny = view.dims_p[1], nz = view.dims_p[2];

  // The shear: the ray's move in (x_v, y_v) per voxel slice (direction of increasing z_v).
  const dvec3 o0 = permuted(view, dvec3(view.image_to_voxel * dvec4(0.0, 0.0, 0.0, 1.0)));
  const dvec3 o1 = permuted(view, dvec3(view.image_to_voxel * dvec4(0.0, 0.0, 1.0, 1.0)));
  const dvec3 dir = o1 - o0;  // one unit of image depth D along a ray, permuted
  const double sx = dir[0] / dir[2], sy = dir[1] / dir[2];
  // Base pixels whose ray is inside the volume's one-voxel border at some slice.
  const double ex = sx * (nz - 1), ey = sy * (nz - 1);
  const int i0 = static_cast<int>(std::floor(-1.0 - std::max(0.0, ex))) + 1;
  const int i1 = static_cast<int>(std::ceil(nx - std::min(0.0, ex))) - 1;
  const int j0 = static_cast<int>(std::floor(-1.0 - std::max(0.0, ey))) + 1;
  const int j1 = static_cast<int>(std::ceil(ny - std::min(0.0, ey))) - 1;
  const int bw = i1 - i0 + 1, bh = j1 - j0 + 1;
  std::vector<Pixel> base(static_cast<std::size_t>(bw) * bh);
  ShearWarpStats st;
  st.golden = start_stats(view, base.size());
  st.base_width = bw;
  st.base_height = bh;
  LerpCount<true> n;

  // Sampling: slices front to back (back to front for that mode), base rows, base columns.
  const bool btf = p.mode == BlendMode::BackToFront;
  Rec s{};
  for (int k = 0; k < nz; ++k) {
    const int zv = btf ? nz - 1 - k : k;
    int u[3];
    u[view.axis[2]] = view.flip_z ? nz - 1 - zv : zv;
    for (int j = j0; j <= j1; ++j) {
      const double yv = j + sy * zv;
      for (int i = i0; i <= i1; ++i) {
        const double xv = i + sx * zv;
        if (!inside_volume(p, xv, yv, zv) || !inside_crop(p, xv, yv, zv)) continue;
        Pixel& pix = base[static_cast<std::size_t>(j - j0) * bw + (i - i0)];
        if (pix.done) {
          ++st.golden.samples_skipped_ert;
          continue;
        }
        // Bilinear in the voxel slice z_v (its one-voxel border as render_golden's).
        const Cell cx = border_cell(xv), cy = border_cell(yv);
        Rec v[2][2];
        for (int b = 0; b < 2; ++b)
          for (int a = 0; a < 2; ++a) {
            int x = a ? cx.i1 : cx.i0, y = b ? cy.i1 : cy.i0;
            const bool outside = x < 0 || x >= nx || y < 0 || y >= ny;
            if (outside && !p.border_edge) {
              v[b][a] = p.border;
              continue;
            }
            u[view.axis[0]] = std::clamp(x, 0, nx - 1);
            u[view.axis[1]] = std::clamp(y, 0, ny - 1);
            voxel_record(p, u[0], u[1], u[2], v[b][a]);
          }
        for (int c = 0; c < kChannels; ++c)
          s[c] = lerp(n, lerp(n, v[0][0][c], v[0][1][c], cx.f),
                      lerp(n, v[1][0][c], v[1][1][c], cx.f), cy.f);
        ++st.golden.samples;
        // The sample's depth D: its unpermuted position through T.
        double w[3];
        w[view.axis[0]] = xv;
        w[view.axis[1]] = yv;
        w[view.axis[2]] = unpermute_z(p, zv);
        const double d = (view.voxel_to_image * dvec4(w[0], w[1], w[2], 1.0))[2];
        if (process_sample(p, pix, s, d)) ++st.golden.rays_terminated;
      }
    }
  }
  st.golden.lerps = n.n;
  st.golden.lerp_channels = kChannels;

  // Warp: the viewport pixel centre's ray at z_v = 0, in base-plane pixels.
  const int w = scene.camera.width, h = scene.camera.height;
  std::vector<Pixel> px(static_cast<std::size_t>(w) * h);
  auto base_at = [&](int i, int j) -> const Pixel* {
    if (i < 0 || i >= bw || j < 0 || j >= bh) return nullptr;
    return &base[static_cast<std::size_t>(j) * bw + i];
  };
  for (int yi = 0; yi < h; ++yi)
    for (int xi = 0; xi < w; ++xi) {
      const dvec3 o = permuted(view, dvec3(view.image_to_voxel * dvec4(xi, yi, 0.0, 1.0)));
      const double t = -o[2] / dir[2];
      const double bx = o[0] + t * dir[0] - i0, by = o[1] + t * dir[1] - j0;
      const Cell cx = border_cell(bx), cy = border_cell(by);
      const Pixel* q[2][2] = {{base_at(cx.i0, cy.i0), base_at(cx.i1, cy.i0)},
                              {base_at(cx.i0, cy.i1), base_at(cx.i1, cy.i1)}};
      Pixel& out = px[static_cast<std::size_t>(yi) * w + xi];
      for (int c = 0; c < 4; ++c) {
        auto val = [&](int b, int a) { return q[b][a] ? q[b][a]->c[c] : 0.0; };
        out.c[c] = lerp(lerp(val(0, 0), val(0, 1), cx.f), lerp(val(1, 0), val(1, 1), cx.f), cy.f);
        st.warp_lerps += 3;
      }
      const Pixel* nearest = q[cy.f >= 0.5 ? 1 : 0][cx.f >= 0.5 ? 1 : 0];
      if (nearest && nearest->have_depth) {
        out.depth = nearest->depth;
        out.have_depth = true;
      }
    }
  st.golden.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Image img = finish_image(p, px, w, h, "shear_warp", st.golden);
  if (stats) *stats = st;
  return img;
}

}  // namespace vpsim
