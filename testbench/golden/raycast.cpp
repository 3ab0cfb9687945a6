// render_raycast: full image order in double precision. One ray per pixel centre, from the
// inverse of VP·P·V·M·C, intersected with the sample slices z_v = z_s / z_sampling of the
// shear-image renderer; at each intersection the 8 surrounding voxels (unpermuted voxel
// space) are interpolated trilinearly. Classification, shading and compositing are the same
// code as render_golden's (pipeline.h).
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

// Trilinear interpolation at unpermuted voxel position u: inside the volume along axis `za`
// (z_v's), inside the volume or its one-voxel border along the other two, where an index
// outside the volume reads the border record (or, with border mode edge, the nearest voxel).
template <class Count>
void trilinear(const Pipeline& p, const double u[3], int za, Rec& out, Count& n) {
  Cell c[3];
  for (int a = 0; a < 3; ++a) c[a] = a == za ? cell(u[a], p.dims[a]) : border_cell(u[a]);
  const Cell &cx = c[0], &cy = c[1], &cz = c[2];
  Rec v[2][2][2];
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        int x[3] = {i ? cx.i1 : cx.i0, j ? cy.i1 : cy.i0, k ? cz.i1 : cz.i0};
        bool outside = false;
        for (int a = 0; a < 3; ++a) {
          if (x[a] >= 0 && x[a] < p.dims[a]) continue;
          outside = true;
          x[a] = std::clamp(x[a], 0, p.dims[a] - 1);
        }
        if (outside && !p.border_edge)
          v[k][j][i] = p.border;
        else
          voxel_record(p, x[0], x[1], x[2], v[k][j][i]);
      }
  for (int c = 0; c < kChannels; ++c) {
    const double y0 = lerp(n, lerp(n, v[0][0][0][c], v[0][0][1][c], cx.f),
                           lerp(n, v[0][1][0][c], v[0][1][1][c], cx.f), cy.f);
    const double y1 = lerp(n, lerp(n, v[1][0][0][c], v[1][0][1][c], cx.f),
                           lerp(n, v[1][1][0][c], v[1][1][1][c], cx.f), cy.f);
    out[c] = lerp(n, y0, y1, cz.f);
  }
}

// The rays of image rows [first, last]; with Count, the lerps into bst.lerps.
template <bool Count>
void raycast_rows(const Pipeline& p, const ViewSetup& view, int w, int first, int last,
                  std::vector<Pixel>& px, GoldenStats& bst) {
  const bool btf = p.mode == BlendMode::BackToFront;
  const int za = view.axis[2], xa = view.axis[0], ya = view.axis[1];
  const dvec3 d = view.ray_dir_voxel;  // one unit of image depth D along the ray
  LerpCount<Count> n;
  Rec s{};
  for (int yi = first; yi <= last; ++yi) {
    for (int xi = 0; xi < w; ++xi) {
      // Ray through the pixel centre: o + t·d in voxel space, with D = t.
      const dvec3 o = dvec3(view.image_to_voxel * dvec4(xi, yi, 0.0, 1.0));
      Pixel& pix = px[static_cast<std::size_t>(yi) * w + xi];
      for (int k = 0; k < view.slices; ++k) {
        const int zs = btf ? view.slices - 1 - k : k;
        const double zv = zs / view.z_sampling;
        const double uz = unpermute_z(p, zv);
        const double t = (uz - o[za]) / d[za];  // intersection with the slice plane
        const double xv = o[xa] + t * d[xa];
        const double yv = o[ya] + t * d[ya];
        if (!inside_volume(p, xv, yv, zv) || !inside_crop(p, xv, yv, zv)) continue;
        if (pix.done) {
          count_ended(pix, bst);
          continue;
        }
        if (p.depth_testing && !depth_pass(p, pix, static_cast<std::size_t>(yi) * w + xi, t, bst))
          continue;
        double u[3];
        u[xa] = xv;  // in (-1, N): the border included
        u[ya] = yv;
        u[za] = unpermute_z(p, std::clamp(zv, 0.0, static_cast<double>(view.dims_p[2] - 1)));
        trilinear(p, u, za, s, n);
        ++bst.samples;
        if (process_sample(p, pix, s, t, cut_weight(p, xv, yv, zv))) ++bst.rays_terminated;
      }
    }
  }
  if constexpr (Count) bst.lerps += n.n;
}

Image raycast(const Scene& scene, GoldenStats* stats, int threads, bool count_lerps) {
  if (threads < 1) fail("BadThreads", "thread count {} (it must be at least 1)", threads);
  const auto t0 = std::chrono::steady_clock::now();
  const ViewSetup view = golden::make_view_setup(scene);
  const Pipeline p = make_pipeline(scene, view);
  const int w = scene.camera.width, h = scene.camera.height;
  std::vector<Pixel> px(static_cast<std::size_t>(w) * h);
  start_pixels(p, px);
  GoldenStats st = start_stats(view, px.size());

  // Bands of image rows; counters summed.
  const int bands = std::min(threads, h);
  std::vector<GoldenStats> band_stats(bands);
  golden::for_each_band(bands, [&](int b) {
    int first, last;
    golden::band_rows(b, bands, h, first, last);
    if (count_lerps)
      raycast_rows<true>(p, view, w, first, last, px, band_stats[b]);
    else
      raycast_rows<false>(p, view, w, first, last, px, band_stats[b]);
  });
  add_band_stats(band_stats, st);
  if (count_lerps) st.lerp_channels = kChannels;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Image img = finish_image(p, px, w, h, "raycast", st);
  if (stats) *stats = st;
  return img;
}

}  // namespace

Image render_raycast(const Scene& scene, GoldenStats* stats, int threads) {
  return raycast(scene, stats, threads, false);
}

Image render_raycast_counting_lerps(const Scene& scene, GoldenStats* stats, int threads) {
  return raycast(scene, stats, threads, true);
}

}  // namespace vpsim
