// Section planner and sample geometry: row spans equal the per-sample fixed-point inside
// test; every voxel an inside sample reads (interpolation cell and central-difference
// neighbours) lies in a slab the slice's plan fetches and every cell in the slice's
// footprint; slabs are listed in the order slices need them; skipped slices are exactly
// those without an inside sample; auto sections are the largest that fit, and an explicit
// section that does not fit is refused naming the buffer and the size that would.
#include <gtest/gtest.h>

#include <algorithm>

#include "pipelines/interpolate.h"
#include "sequencer/chip_config.h"
#include "sequencer/section_plan.h"
#include "sim/error.h"
#include "testbench/scene/scene_file.h"

namespace vpsim {
namespace {

using namespace sequencer;

struct Case {
  std::vector<std::string> overrides;
};

std::vector<Case> cases() {
  return {{{"volume.phantom.size=[40,36,32]", "camera.image=[64,64]"}},
          {{"volume.phantom.size=[40,36,32]", "camera.image=[60,62]", "camera.azimuth=100",
            "camera.elevation=50"}},
          {{"volume.phantom.size=[32,32,32]", "camera.image=[48,48]", "shading.enabled=false",
            "classification.order=interpolate_first", "blend.mode=back_to_front"}},
          {{"volume.phantom.size=[32,32,32]", "camera.image=[56,56]", "crop.enabled=true",
            "crop.lo=[4,6,8]", "crop.hi=[20,28,24]"}}};
}

bool inside(const SampleGeometry& g, const Scene& s, int xs, int ys, int zs) {
  const std::int64_t xv = g.xv(xs, ys, zs), yv = g.yv(xs, ys, zs);
  // Inside the volume or its one-voxel border along x_v, y_v: -1 < x_v < N_x (docs/datapath.md).
  const std::int64_t one = std::int64_t{1} << g.frac();
  if (xv <= -one || xv >= g.nx() * one || yv <= -one || yv >= g.ny() * one) return false;
  if (!s.crop.enabled) return true;
  const auto& v = g.view();
  std::int64_t u[3];
  u[v.axis[0]] = xv;
  u[v.axis[1]] = yv;
  const std::int64_t zmax = std::int64_t(g.nz() - 1) << g.frac();
  u[v.axis[2]] = v.flip[2] ? zmax - g.zv(zs) : g.zv(zs);
  for (int a = 0; a < 3; ++a) {
    const auto lo = static_cast<std::int64_t>(std::nearbyint(std::ldexp(s.crop.lo[a], g.frac())));
    const auto hi = static_cast<std::int64_t>(std::nearbyint(std::ldexp(s.crop.hi[a], g.frac())));
    if (u[a] < lo || u[a] > hi) return false;
  }
  return true;
}

TEST(SequencerPlan, RowSpansAreTheInsideTest) {
  for (const Case& c : cases()) {
    const Scene s = default_scene(c.overrides);
    const DatapathSetup h = make_datapath_setup(s, pipelines::DatapathConfig{});
    const SampleGeometry g(h);
    for (int zs = 0; zs < g.slices(); ++zs)
      for (int ys = 0; ys < g.height(); ++ys) {
        const RowSpan sp = g.row_span(zs, ys, 0, g.width() - 1);
        for (int xs = 0; xs < g.width(); ++xs)
          ASSERT_EQ(inside(g, s, xs, ys, zs), !sp.empty() && xs >= sp.first && xs <= sp.last)
              << "sample " << xs << "," << ys << "," << zs;
      }
  }
}

TEST(SequencerPlan, CellsWithinIsThePerSampleCellTest) {
  // Weights with and without rounding of the position (pf > wb, pf = wb).
  const int bits[3][2] = {{20, 12}, {13, 12}, {12, 12}};
  for (const Case& c : cases())
    for (const auto& b : bits) {
      const Scene s = default_scene(c.overrides);
      pipelines::DatapathConfig dc;
      dc.position_frac = b[0];
      dc.weight_bits = b[1];
      const DatapathSetup h = make_datapath_setup(s, dc);
      const SampleGeometry g(h);
      const int n[2] = {g.nx(), g.ny()};
      // Cell ranges: the volume, a footprint inside it, one cell, and none.
      const int ranges[4][2][2] = {{{0, n[0] - 1}, {0, n[1] - 1}},
                                   {{3, n[0] - 6}, {5, n[1] - 4}},
                                   {{n[0] / 2, n[0] / 2}, {0, n[1] - 1}},
                                   {{4, 3}, {0, n[1] - 1}}};
      for (const auto& r : ranges) {
        const int lo[2] = {r[0][0], r[1][0]}, hi[2] = {r[0][1], r[1][1]};
        for (int zs = 0; zs < g.slices(); zs += 3)
          for (int ys = 0; ys < g.height(); ++ys) {
            const RowSpan sp = g.cells_within(zs, ys, 2, g.width() - 3, lo, hi);
            for (int xs = 2; xs <= g.width() - 3; ++xs) {
              const auto cx = pipelines::cell_weight(g.xv(xs, ys, zs), g.frac(), g.weight_bits(), n[0]);
              const auto cy = pipelines::cell_weight(g.yv(xs, ys, zs), g.frac(), g.weight_bits(), n[1]);
              const bool in = cx.i0 >= lo[0] && cx.i1 <= hi[0] && cy.i0 >= lo[1] && cy.i1 <= hi[1];
              ASSERT_EQ(in, xs >= sp.first && xs <= sp.last)
                  << "sample " << xs << "," << ys << "," << zs << " bits " << b[0] << "," << b[1];
            }
          }
      }
    }
}

TEST(SequencerPlan, SlabsCoverEveryVoxelASampleReads) {
  for (const Case& c : cases()) {
    const Scene s = default_scene(c.overrides);
    const DatapathSetup h = make_datapath_setup(s, pipelines::DatapathConfig{});
    const SampleGeometry g(h);
    ChipConfig cfg;
    cfg.section_width = cfg.section_height = 16;
    const FetchGrid grid = make_fetch_grid(s.volume->dims, s.volume->word_bits, 16);
    const bool grad = s.shading.enabled;
    const bool btf = s.blend.mode == BlendMode::BackToFront;
    const SectionPlan plan = plan_sections(g, cfg, grid, grad, btf);
    const auto& v = g.view();
    const int n[3] = {g.nx(), g.ny(), g.nz()};
    const int pf = g.frac(), m = grad ? 1 : 0;
    for (const Section& sec : plan.sections) {
      // Slab order along the z axis is monotone.
      for (std::size_t i = 1; i < sec.slabs.size(); ++i)
        EXPECT_NE(sec.slabs[i].lo[v.axis[2]], sec.slabs[i - 1].lo[v.axis[2]]);
      std::size_t k = 0;
      for (int j = 0; j < g.slices(); ++j) {
        const int zs = btf ? g.slices() - 1 - j : j;
        bool any = false;
        for (int ys = sec.y0; ys <= sec.y1; ++ys)
          any |= !g.row_span(zs, ys, sec.x0, sec.x1).empty();
        if (!any) continue;
        ASSERT_LT(k, sec.slices.size());
        const SliceWork& w = sec.slices[k++];
        ASSERT_EQ(w.zs, zs);
        for (int ys = sec.y0; ys <= sec.y1; ++ys) {
          const RowSpan sp = g.row_span(zs, ys, sec.x0, sec.x1);
          for (int xs = sp.first; xs <= sp.last; ++xs) {
            const std::int64_t p[3] = {
                g.xv(xs, ys, zs), g.yv(xs, ys, zs),
                std::clamp<std::int64_t>(g.zv(zs), 0, std::int64_t(n[2] - 1) << pf)};
            // The interpolation cell's voxels inside the volume are in the footprint the
            // z-interpolator makes (an index -1 or N is the border register's).
            const auto cx = pipelines::cell_weight(p[0], pf, h.wb, n[0]);
            const auto cy = pipelines::cell_weight(p[1], pf, h.wb, n[1]);
            auto in = [](int i, int lo, int hi, int nn) { return i < 0 || i >= nn || (i >= lo && i <= hi); };
            ASSERT_TRUE(in(cx.i0, w.x0, w.x1, n[0]) && in(cx.i1, w.x0, w.x1, n[0]) &&
                        in(cy.i0, w.y0, w.y1, n[1]) && in(cy.i1, w.y0, w.y1, n[1]))
                << "sample " << xs << "," << ys << "," << zs;
            ASSERT_TRUE(cx.i0 >= -1 && cx.i1 <= n[0] && cy.i0 >= -1 && cy.i1 <= n[1]);
            // Every permuted voxel of the cell and its neighbours, unpermuted, in a slab.
            for (int dz = -m; dz <= 1 + m; ++dz)
              for (int dy = -m; dy <= 1 + m; ++dy)
                for (int dx = -m; dx <= 1 + m; ++dx) {
                  const int d[3] = {dx, dy, dz};
                  int u[3];
                  for (int a = 0; a < 3; ++a) {
                    int q = std::clamp(int(p[a] >> pf) + d[a], 0, n[a] - 1);
                    if (a == 2 && v.flip[2]) q = n[2] - 1 - q;
                    u[v.axis[a]] = q / grid.unit_voxels[v.axis[a]];
                  }
                  bool found = false;
                  for (int sl = w.slab_first; sl <= w.slab_last && !found; ++sl) {
                    const SlabWork& b = sec.slabs[std::size_t(sl)];
                    found = true;
                    for (int a = 0; a < 3; ++a) found &= u[a] >= b.lo[a] && u[a] <= b.hi[a];
                  }
                  ASSERT_TRUE(found) << "sample " << xs << "," << ys << "," << zs << " unit "
                                     << u[0] << "," << u[1] << "," << u[2];
                }
          }
        }
      }
      EXPECT_EQ(k, sec.slices.size());
    }
  }
}

TEST(SequencerPlan, AutoSectionIsTheLargestThatFits) {
  // 128^3 16-bit at 1.95 voxels per pixel: footprints are large, so the voxel slice buffer
  // limits the section (not the 4096-ray accumulator sets).
  const Scene s =
      default_scene({"volume.phantom.size=[128,128,128]", "volume.phantom.bits=16",
                     "camera.image=[100,100]", "camera.azimuth=0", "camera.elevation=0"});
  const DatapathSetup h = make_datapath_setup(s, pipelines::DatapathConfig{});
  const SampleGeometry g(h);
  const FetchGrid grid = make_fetch_grid(s.volume->dims, s.volume->word_bits, 16);
  for (const char* buffer : {"163840", "65536", "32768"}) {
    SCOPED_TRACE(buffer);
    ChipConfig cfg = ChipConfig::load("", {std::string("buffers.voxel_slice_bytes=") + buffer});
    const auto [w, hgt] = choose_section(g, cfg, grid, true, false);
    ASSERT_GT(w, 0);
    EXPECT_EQ(w, hgt);
    cfg.section_width = cfg.section_height = w;
    const SectionPlan p = plan_sections(g, cfg, grid, true, false);
    EXPECT_EQ(plan_shortfall(p, cfg), "");
    std::printf("voxel slice buffer %s bytes: auto section %dx%d\n", buffer, w, hgt);
    if (w * w < cfg.accumulator_rays && w < g.width()) {
      // Two rays more does not fit.
      ChipConfig big = cfg;
      big.section_width = big.section_height = w + 2;
      try {
        plan_sections(g, big, grid, true, false);
        ADD_FAILURE() << "section " << w + 2 << " fits";
      } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_EQ(e.code(), "BufferTooSmall") << m;
        EXPECT_NE(m.find("voxel slice buffer"), std::string::npos) << m;
        EXPECT_NE(
            m.find("largest section that fits is " + std::to_string(w) + "x" + std::to_string(w)),
            std::string::npos)
            << m;
      }
    }
  }
}

}  // namespace
}  // namespace vpsim
