#include "sequencer/section_plan.h"

#include <algorithm>
#include <limits>

#include "rtl_models/sram.h"
#include "sim/error.h"

namespace vpsim::sequencer {

FetchGrid make_fetch_grid(const std::array<int, 3>& dims, int voxel_bits, int burst_bytes) {
  FetchGrid g;
  g.mini_block_bytes = voxel_bits;  // 8 voxels x bits / 8
  g.mini_blocks_per_unit = std::max(1, burst_bytes / g.mini_block_bytes);
  g.unit_bytes = g.mini_block_bytes * g.mini_blocks_per_unit;
  g.unit_voxels[0] = 2 * g.mini_blocks_per_unit;
  for (int a = 0; a < 3; ++a) g.units[a] = (dims[a] + g.unit_voxels[a] - 1) / g.unit_voxels[a];
  return g;
}

namespace {

struct Box {
  std::int64_t lo[3] = {std::numeric_limits<std::int64_t>::max(),
                        std::numeric_limits<std::int64_t>::max(), 0};
  std::int64_t hi[3] = {std::numeric_limits<std::int64_t>::min(),
                        std::numeric_limits<std::int64_t>::min(), 0};
  void add(std::int64_t x, std::int64_t y) {
    lo[0] = std::min(lo[0], x);
    hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y);
    hi[1] = std::max(hi[1], y);
  }
};

void plan_section(const SampleGeometry& geo, const FetchGrid& grid, bool gradients, bool btf,
                  Section& s) {
  const ViewSetup& v = geo.view();
  const int pf = geo.frac(), g = gradients ? 1 : 0;
  const int n[3] = {geo.nx(), geo.ny(), geo.nz()};
  const int slices = geo.slices();
  std::vector<int> slab_of(static_cast<std::size_t>(grid.units[v.axis[2]]), -1);
  for (int k = 0; k < slices; ++k) {
    const int zs = btf ? slices - 1 - k : k;
    Box b;
    bool any = false;
    for (int ys = s.y0; ys <= s.y1; ++ys) {
      const RowSpan sp = geo.row_span(zs, ys, s.x0, s.x1);
      if (sp.empty()) continue;
      any = true;
      b.add(geo.xv(sp.first, ys, zs), geo.yv(sp.first, ys, zs));
      b.add(geo.xv(sp.last, ys, zs), geo.yv(sp.last, ys, zs));
    }
    if (!any) {
      s.leaped_slice_samples += std::uint64_t(s.rays());
      continue;
    }
    const std::int64_t zv = std::clamp<std::int64_t>(geo.zv(zs), 0, std::int64_t(n[2] - 1) << pf);
    // Permuted voxel box: interpolation cell plus the central-difference neighbours.
    int plo[3], phi[3];
    for (int a = 0; a < 2; ++a) {
      plo[a] = static_cast<int>(b.lo[a] >> pf) - g;
      phi[a] = static_cast<int>(b.hi[a] >> pf) + 1 + g;
    }
    plo[2] = static_cast<int>(zv >> pf) - g;
    phi[2] = static_cast<int>(zv >> pf) + 1 + g;
    for (int a = 0; a < 3; ++a) {
      plo[a] = std::clamp(plo[a], 0, n[a] - 1);
      phi[a] = std::clamp(phi[a], 0, n[a] - 1);
    }
    // Unpermuted fetch-unit box.
    int ulo[3], uhi[3];
    for (int a = 0; a < 3; ++a) {
      int lo = plo[a], hi = phi[a];
      if (a == 2 && v.flip[2]) std::tie(lo, hi) = std::pair(n[2] - 1 - hi, n[2] - 1 - lo);
      const int ua = v.axis[a];
      ulo[ua] = lo / grid.unit_voxels[ua];
      uhi[ua] = hi / grid.unit_voxels[ua];
    }
    SliceWork w;
    w.zs = zs;
    w.voxels = static_cast<std::uint32_t>((phi[0] - plo[0] + 1) * (phi[1] - plo[1] + 1));
    const int za = v.axis[2];
    const int slice_index = static_cast<int>(s.slices.size());
    int first = std::numeric_limits<int>::max(), last = -1;
    // Visit the units in the order slices need them, so slabs are listed in fetch order.
    const bool down = v.flip[2] != btf;
    for (int j = 0; j <= uhi[za] - ulo[za]; ++j) {
      const int u = down ? uhi[za] - j : ulo[za] + j;
      int& si = slab_of[static_cast<std::size_t>(u)];
      if (si < 0) {
        si = static_cast<int>(s.slabs.size());
        SlabWork sw;
        for (int a = 0; a < 3; ++a) {
          sw.lo[a] = ulo[a];
          sw.hi[a] = uhi[a];
        }
        sw.lo[za] = sw.hi[za] = u;
        s.slabs.push_back(sw);
      }
      SlabWork& sw = s.slabs[static_cast<std::size_t>(si)];
      for (int a = 0; a < 3; ++a) {
        if (a == za) continue;
        sw.lo[a] = std::min(sw.lo[a], ulo[a]);
        sw.hi[a] = std::max(sw.hi[a], uhi[a]);
      }
      sw.last_use = slice_index;
      first = std::min(first, si);
      last = std::max(last, si);
    }
    w.slab_first = first;
    w.slab_last = last;
    s.slices.push_back(w);
  }
}

}  // namespace

SectionPlan plan_sections(const SampleGeometry& geo, const ChipConfig& cfg, const FetchGrid& grid,
                          bool gradients, bool back_to_front) {
  SectionPlan p;
  p.grid = grid;
  p.gradients = gradients;
  p.back_to_front = back_to_front;
  const int w = geo.width(), h = geo.height();
  p.sections_x = (w + cfg.section_width - 1) / cfg.section_width;
  p.sections_y = (h + cfg.section_height - 1) / cfg.section_height;
  for (int sy = 0; sy < p.sections_y; ++sy)
    for (int sx = 0; sx < p.sections_x; ++sx) {
      Section s;
      s.index = static_cast<int>(p.sections.size());
      s.x0 = sx * cfg.section_width;
      s.y0 = sy * cfg.section_height;
      s.x1 = std::min(w, s.x0 + cfg.section_width) - 1;
      s.y1 = std::min(h, s.y0 + cfg.section_height) - 1;
      plan_section(geo, grid, gradients, back_to_front, s);
      for (const auto& sl : s.slabs) {
        p.max_slab_units = std::max(p.max_slab_units, sl.units());
        p.units += sl.units();
      }
      p.slabs += s.slabs.size();
      for (const auto& sl : s.slices) {
        p.max_slice_voxels = std::max<std::uint64_t>(p.max_slice_voxels, sl.voxels);
        p.max_slabs_per_slice = std::max(p.max_slabs_per_slice, sl.slab_last - sl.slab_first + 1);
      }
      p.max_rays = std::max(p.max_rays, s.rays());
      p.sections.push_back(std::move(s));
    }
  check_plan(p, cfg);
  return p;
}

void check_plan(const SectionPlan& p, const ChipConfig& cfg) {
  const int k1 = cfg.slabs_ahead + 1;
  cfg.voxel_slice_sram().require(
      std::uint64_t(k1) * p.max_slab_units * std::uint64_t(p.grid.unit_bytes) / 16,
      std::to_string(k1) + " slabs of the largest section footprint (" +
          std::to_string(p.max_slab_units) + " fetch units of " +
          std::to_string(p.grid.unit_bytes) + " bytes each)");
  cfg.zslice_sram().require(2 * p.max_slice_voxels,
                            "two halves of the largest z-interpolated slice (" +
                                std::to_string(p.max_slice_voxels) + " voxels each)");
  // Each section uses one of the two sets, so one set must hold a section.
  if (p.max_rays > cfg.accumulator_rays)
    fail("BufferTooSmall",
         "one section of rays needs {} ray accumulators of SRAM 'ray accumulators', whose sets "
         "hold {} each (buffers.accumulator_rays): short by {} rays",
         p.max_rays, cfg.accumulator_rays, p.max_rays - cfg.accumulator_rays);
  if (cfg.check_slab_slots && p.max_slabs_per_slice > k1)
    fail("BufferTooSmall",
         "a slice reads {} slabs at once but the voxel slice buffer holds k+1 = {} "
         "(buffers.slabs_ahead = {}): short by {} slabs",
         p.max_slabs_per_slice, k1, cfg.slabs_ahead, p.max_slabs_per_slice - k1);
}

}  // namespace vpsim::sequencer
