#include "sequencer/section_plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "pipelines/compositor.h"
#include "pipelines/depth_test.h"
#include "pipelines/interpolate.h"
#include "rtl_models/sram.h"
#include "sim/error.h"

namespace vpsim::sequencer {

FetchGrid make_fetch_grid(const std::array<int, 3>& dims, int voxel_bits, int burst_bytes) {
  FetchGrid g;
  g.mini_block_bytes = voxel_bits;  // 8 voxels x bits / 8
  g.voxel_bytes = voxel_bits / 8;
  g.mini_blocks_per_unit = std::max(1, burst_bytes / g.mini_block_bytes);
  g.unit_bytes = g.mini_block_bytes * g.mini_blocks_per_unit;
  g.unit_voxels[0] = 2 * g.mini_blocks_per_unit;
  for (int a = 0; a < 3; ++a) g.units[a] = (dims[a] + g.unit_voxels[a] - 1) / g.unit_voxels[a];
  return g;
}

namespace {

constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();

// The least v in [lo, hi] with pred(v), for pred false then true over the range; kNone when
// pred(hi) is false.
template <class Pred>
std::int64_t first_true(std::int64_t lo, std::int64_t hi, Pred pred) {
  if (lo > hi || !pred(hi)) return kNone;
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    if (pred(mid))
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}

std::int64_t saturate(__int128 v) {
  return static_cast<std::int64_t>(
      std::clamp<__int128>(v, std::numeric_limits<std::int64_t>::min(), kNone));
}

}  // namespace

RowSpan cut_plane_keep(const SampleGeometry& geo, const DatapathSetup& host, int zs, int ys,
                       RowSpan sp) {
  const int pf = host.pf, f = host.cf;
  const std::int64_t one = std::int64_t{1} << f;
  const std::int64_t zv = geo.zv(zs);
  for (int k = 0; k < host.cut_planes && !sp.empty(); ++k) {
    const pipelines::CutPlaneRegisters& c = host.cut[k];
    // The keep-inside weight at distance e outside the slab [0, T] (e >= 1): s = -e. It does
    // not increase with e and is constant from e = 256 voxels on (cut_weight's clamp).
    pipelines::CutPlaneRegisters in = c;
    in.keep_inside = true;
    auto w_in = [&](std::int64_t e) { return pipelines::cut_weight(in, -e, pf, f); };
    const std::int64_t emax = std::int64_t{256} << pf;
    // The set of s where this plane's weight is 0: keep inside, s <= -e0 or s >= T + e0 with e0
    // the least e of weight 0; keep outside, -e1 < s < T + e1 with e1 the least e of weight
    // below 1 (w = 1 - w_in). Here as the kept s interval [lo, hi] (inside) or the weight-0
    // interval (outside).
    const bool inside = c.keep_inside;
    const std::int64_t e = inside
                               ? first_true(1, emax, [&](std::int64_t x) { return w_in(x) == 0; })
                               : first_true(1, emax, [&](std::int64_t x) { return w_in(x) < one; });
    std::int64_t lo = 0, hi = 0;
    if (e == kNone) {
      if (inside) continue;  // no weight 0 anywhere: the plane keeps the whole row
      lo = std::numeric_limits<std::int64_t>::min();  // weight 0 everywhere
      hi = kNone;
    } else {
      lo = saturate(__int128{1} - e);
      hi = saturate(__int128{c.t} + e - 1);
    }
    // s along the row: N·u is affine in x_s (u's components are x_v, y_v, z_v, the first two
    // affine in x_s, z_v constant) and the round half to even of cut_distance is
    // non-decreasing, so s is monotone in x_s and {x_s : lo <= s <= hi} is one interval.
    auto s_at = [&](std::int64_t x) {
      std::int64_t u[3];
      host.unpermute(geo.xv(static_cast<int>(x), ys, zs), geo.yv(static_cast<int>(x), ys, zs), zv,
                     u);
      return pipelines::cut_distance(c, u);
    };
    const bool up = s_at(sp.first) <= s_at(sp.last);
    RowSpan in_range;
    if (up) {
      in_range.first = static_cast<int>(std::min<std::int64_t>(
          first_true(sp.first, sp.last, [&](std::int64_t x) { return s_at(x) >= lo; }),
          sp.last + 1));
      in_range.last =
          static_cast<int>(std::min<std::int64_t>(
              first_true(sp.first, sp.last, [&](std::int64_t x) { return s_at(x) > hi; }),
              sp.last + 1)) -
          1;
    } else {
      in_range.first = static_cast<int>(std::min<std::int64_t>(
          first_true(sp.first, sp.last, [&](std::int64_t x) { return s_at(x) <= hi; }),
          sp.last + 1));
      in_range.last =
          static_cast<int>(std::min<std::int64_t>(
              first_true(sp.first, sp.last, [&](std::int64_t x) { return s_at(x) < lo; }),
              sp.last + 1)) -
          1;
    }
    if (inside) {
      sp = in_range;  // the samples of non-zero weight
    } else if (!in_range.empty()) {
      // The weight-0 interval: only an end of the row can be left out.
      if (in_range.first <= sp.first && in_range.last >= sp.last)
        sp = RowSpan{sp.first, sp.first - 1};
      else if (in_range.first <= sp.first)
        sp.first = in_range.last + 1;
      else if (in_range.last >= sp.last)
        sp.last = in_range.first - 1;
    }
  }
  return sp;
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

// Space leaping: bitmap bits read, rows left out whole or shortened, slices left out.
struct LeapCounts {
  std::uint64_t lookups = 0, rows = 0, trims = 0, slices = 0;
  std::uint64_t cut_positions = 0, cut_rows = 0;        // left out for their cut-plane weight 0
  std::uint64_t near_rows = 0, near_row_positions = 0;  // left out for the near bound
};

// Cut-plane leaping: the planes' registers, and the fault that leaves out one sample more
// (ChipFaults::cut_leap_one_more).
struct CutLeap {
  const DatapathSetup* host = nullptr;
  bool one_more = false;
};

// Scans the samples of a row of one slice for the first (or last) that may change its ray:
// one in a set block of `m` (a border sample in the edge block its cell is clamped to), or
// (MIP) one of a ray with no earlier inside sample. A lookup is counted each time
// the scan enters a block.
class RowScan {
 public:
  RowScan(const SampleGeometry& geo, const LeapBitmap& m, int zs) : geo_(geo), m_(m), zs_(zs) {
    const ViewSetup& v = geo.view();
    n_[0] = geo.nx();
    n_[1] = geo.ny();
    n_[2] = geo.nz();
    const pipelines::CellWeight cz = pipelines::cell_weight(
        std::clamp<std::int64_t>(geo.zv(zs), 0, geo.zmax()), geo.frac(), geo.weight_bits(), n_[2]);
    // Unpermuted cells (0 .. N-2: a last voxel read with weight 0 lies in the last cell; a
    // flipped z_v cell k holds unpermuted voxels N-2-k and N-1-k), then blocks.
    const int last = std::max(0, n_[2] - 2);
    int cell = std::min(cz.i0, last);
    if (v.flip[2]) cell = last - cell;
    bz_ = cell / m.block;
    ax_ = v.axis[0];
    ay_ = v.axis[1];
    az_ = v.axis[2];
  }
  // Whether sample x_s of row y_s is clear (cannot change its ray; `seen`: MIP's test).
  bool clear(int xs, int ys, std::uint64_t& lookups) {
    const int pf = geo_.frac(), wb = geo_.weight_bits();
    const pipelines::CellWeight cx = pipelines::cell_weight(geo_.xv(xs, ys, zs_), pf, wb, n_[0]);
    const pipelines::CellWeight cy = pipelines::cell_weight(geo_.yv(xs, ys, zs_), pf, wb, n_[1]);
    // A border sample's cell (-1, or N-1 reaching N) is clamped to the edge cell: the edge
    // blocks' ranges hold the border record's value (build_leap_bitmap).
    int b[3];
    b[ax_] = std::clamp(cx.i0, 0, std::max(0, n_[0] - 2)) / m_.block;
    b[ay_] = std::clamp(cy.i0, 0, std::max(0, n_[1] - 2)) / m_.block;
    b[az_] = bz_;
    if (b[0] != last_[0] || b[1] != last_[1] || b[2] != last_[2]) {
      ++lookups;
      last_[0] = b[0];
      last_[1] = b[1];
      last_[2] = b[2];
      last_set_ = m_.get(b[0], b[1], b[2]);
    }
    return !last_set_;
  }
  void restart() { last_[0] = -1; }

 private:
  const SampleGeometry& geo_;
  const LeapBitmap& m_;
  int zs_;
  int n_[3] = {1, 1, 1};
  int bz_ = 0, ax_ = 0, ay_ = 1, az_ = 2;
  int last_[3] = {-1, -1, -1};
  bool last_set_ = true;
};

// The least and greatest DDA depth of row span `sp` of row y_s of slice z_s (widening [lo, hi]):
// the depth (DatapathSetup::depth_at) is affine in x_s, so they are its ends'.
void span_depths(const DatapathSetup& h, int zs, int ys, RowSpan sp, std::int64_t& lo,
                 std::int64_t& hi) {
  const std::int64_t a = h.depth_at(sp.first, ys, zs), b = h.depth_at(sp.last, ys, zs);
  lo = std::min({lo, a, b});
  hi = std::max({hi, a, b});
}

// Whether every sample of depths [dlo, dhi] fails the depth tests (verdict Fail) against any
// entries within the section's bounds: depth_code is non-decreasing, so the codes of the ends
// bound the samples' codes (pipelines::depth_range_fails).
bool near_fails(const DatapathSetup& h, const Section& s, std::int64_t dlo, std::int64_t dhi) {
  const auto lo = static_cast<std::uint32_t>(pipelines::depth_code(dlo, h.comp)),
             hi = static_cast<std::uint32_t>(pipelines::depth_code(dhi, h.comp));
  return pipelines::depth_range_fails(h.depth, lo, hi, s.depth_lo, s.depth_hi);
}

// Near-bound skipping: the section's bounds register (the host's reduction of each read
// buffer over the section's rays) and the number of leading slices, in processing order,
// whose every inside sample fails the depth tests against any entries within those bounds
// (pipelines::depth_range_fails; slices without an inside sample count as passed). The depth
// of sample x_s of row y_s of slice z_s is the DDA's d0 + z_s dDz + y_s dDy + x_s dDx, affine
// in x_s, and depth_code is non-decreasing, so a row's least and greatest code are those of
// its span's ends (two evaluations per row, no per-sample scan).
int near_prefix(const SampleGeometry& geo, const NearSkip& nk, bool btf, Section& s) {
  const DatapathSetup& h = *nk.host;
  const std::uint32_t mask = (std::uint32_t{1} << nk.depth_bits) - 1;
  for (int k = 0; k < 2; ++k) {
    s.depth_lo[k] = 0;
    s.depth_hi[k] = mask;
    if (!h.depth.reads(k)) continue;
    std::uint32_t lo = mask, hi = 0;
    const std::vector<std::uint32_t>& d = *nk.depth[k];
    for (int y = s.y0; y <= s.y1; ++y)
      for (int x = s.x0; x <= s.x1; ++x) {
        const std::uint32_t e = d[std::size_t(y) * std::size_t(nk.width) + std::size_t(x)] & mask;
        lo = std::min(lo, e);
        hi = std::max(hi, e);
      }
    s.depth_lo[k] = lo;
    s.depth_hi[k] = hi;
  }
  const int slices = geo.slices();
  int k = 0;
  for (; k < slices; ++k) {
    const int zs = btf ? slices - 1 - k : k;
    std::int64_t dlo = std::numeric_limits<std::int64_t>::max(),
                 dhi = std::numeric_limits<std::int64_t>::min();
    for (int ys = s.y0; ys <= s.y1; ++ys) {
      const RowSpan sp = geo.row_span(zs, ys, s.x0, s.x1);
      if (!sp.empty()) span_depths(h, zs, ys, sp, dlo, dhi);
    }
    if (dlo > dhi) continue;  // no inside sample
    if (!near_fails(h, s, dlo, dhi)) break;
  }
  if (nk.one_more && k > 0 && k < slices) {
    // The fault: the next slice with an inside sample is left out too.
    for (; k < slices; ++k) {
      const int zs = btf ? slices - 1 - k : k;
      bool any = false;
      for (int ys = s.y0; ys <= s.y1 && !any; ++ys) any = !geo.row_span(zs, ys, s.x0, s.x1).empty();
      if (any) {
        ++k;
        break;
      }
    }
  }
  return k;
}

void plan_section(const SampleGeometry& geo, const FetchGrid& grid, bool gradients, bool btf,
                  const LeapBitmap* leap, const CutLeap& cuts, const NearSkip* near, LeapCounts& lc,
                  Section& s) {
  const ViewSetup& v = geo.view();
  const int pf = geo.frac(), g = gradients ? 1 : 0;
  const int n[3] = {geo.nx(), geo.ny(), geo.nz()};
  const int slices = geo.slices();
  const int near_slices = near ? near_prefix(geo, *near, btf, s) : 0;
  std::vector<int> slab_of(static_cast<std::size_t>(grid.units[v.axis[2]]), -1);
  const int w = s.x1 - s.x0 + 1, h = s.y1 - s.y0 + 1;
  // Rays with an inside sample: per row, +1 at a span's first ray and -1 after its last.
  std::vector<int> edges(static_cast<std::size_t>(h) * std::size_t(w + 1), 0);
  // MIP leaping: the rays that have had an inside sample in an earlier slice (the first one
  // of each ray is never left out, so the ray holds a sample when a later one is).
  const bool mip = leap && leap->rule == LeapBitmap::Rule::MipRepeat;
  std::vector<std::uint8_t> seen(mip ? std::size_t(w) * std::size_t(h) : 0, 0);
  // Near-bound skipping of rows goes through the same per-row plan (row_keep).
  const bool trim = leap || cuts.host || (near && near->rows);
  std::vector<Section::RowKeep> rows(trim ? std::size_t(h) : 0);
  auto rel = [&](int x) { return static_cast<std::int16_t>(x - s.x0); };
  for (int k = 0; k < slices; ++k) {
    const int zs = btf ? slices - 1 - k : k;
    Box b;
    bool any = false, computed = false;
    std::uint64_t inside = 0, left_out = 0, trimmed = 0;
    std::optional<RowScan> scan;
    if (leap) scan.emplace(geo, *leap, zs);
    // ChipFaults::depth_near_row_one_more: 0 before the slice's first near row, 1 until the
    // next row the rule keeps (left out too), then 2.
    int row_fault = near && near->row_one_more ? 0 : 2;
    for (int ys = s.y0; ys <= s.y1; ++ys) {
      const RowSpans spans = geo.row_spans(zs, ys, s.x0, s.x1);
      if (trim) rows[std::size_t(ys - s.y0)] = {};
      if (spans.empty()) continue;
      any = true;
      inside += std::uint64_t(spans.size());
      int* row = edges.data() + std::size_t(ys - s.y0) * std::size_t(w + 1);
      for (int i = 0; i < spans.n; ++i) {
        ++row[spans.span[i].first - s.x0];
        --row[spans.span[i].last - s.x0 + 1];
      }
      if (k < near_slices) continue;  // left out whole below: no trimming, no footprint
      // Leaping trims the row's hull (with a crop of several spans per row the chip has no
      // bitmap rule, leap_rule, and the cut planes trim only rows of one span, so nothing is
      // trimmed there).
      RowSpan sp = spans.hull();
      if (near && near->rows && spans.n == 1) {
        // Near-bound skipping of a row of a kept slice: the slice rule on the row's one span
        // (its depth extremes are its ends), before the cut planes or the bitmap trim it. Left
        // out whole (the stepper's row-leaving machinery); its samples all fail with verdict
        // Fail, so, as a near slice's, they are not trimmed, scanned or marked seen (MIP).
        std::int64_t dlo = std::numeric_limits<std::int64_t>::max(),
                     dhi = std::numeric_limits<std::int64_t>::min();
        span_depths(*near->host, zs, ys, sp, dlo, dhi);
        bool out = near_fails(*near->host, s, dlo, dhi);
        if (out && row_fault == 0) {
          row_fault = 1;
        } else if (!out && row_fault == 1) {
          out = true;  // the fault: a row the rule keeps
          row_fault = 2;
        }
        if (out) {
          rows[std::size_t(ys - s.y0)] = {rel(sp.first), rel(sp.first - 1), rel(sp.first),
                                          rel(sp.last), true};
          ++lc.near_rows;
          lc.near_row_positions += std::uint64_t(sp.size());
          continue;
        }
      }
      if (trim) {
        // The part of non-zero cut-plane weight, then within it (space leaping) from the
        // first sample that may change its ray to the last.
        RowSpan ck = sp;
        if (cuts.host && spans.n == 1) {
          ck = cut_plane_keep(geo, *cuts.host, zs, ys, sp);
          if (cuts.one_more && !ck.empty() && ck.first > sp.first) ++ck.first;
          lc.cut_positions += std::uint64_t(sp.size() - ck.size());
          if (ck.empty()) ++lc.cut_rows;
        }
        std::uint8_t* r = mip ? seen.data() + std::size_t(ys - s.y0) * std::size_t(w) : nullptr;
        RowSpan keep{ck.first, ck.first - 1};
        if (!leap) {
          keep = ck;
        } else if (!ck.empty()) {
          auto clear = [&](int x) {
            return scan->clear(x, ys, lc.lookups) && (!r || r[x - s.x0] != 0);
          };
          scan->restart();
          int x = ck.first;
          while (x <= ck.last && clear(x)) ++x;
          if (x <= ck.last) {
            keep.first = x;
            scan->restart();
            int e = ck.last;
            while (e > x && clear(e)) --e;
            keep.last = e;
          }
        }
        if (r)
          for (int i = sp.first; i <= sp.last; ++i) r[i - s.x0] = 1;
        if (ck.empty()) ck = RowSpan{sp.first, sp.first - 1};
        if (keep.empty()) keep = RowSpan{sp.first, sp.first - 1};
        rows[std::size_t(ys - s.y0)] = {rel(keep.first), rel(keep.last), rel(ck.first),
                                        rel(ck.last), false};
        if (keep.empty()) {
          ++left_out;
          continue;
        }
        if (keep.size() < sp.size()) ++trimmed;
        sp = keep;
      }
      computed = true;
      b.add(geo.xv(sp.first, ys, zs), geo.yv(sp.first, ys, zs));
      b.add(geo.xv(sp.last, ys, zs), geo.yv(sp.last, ys, zs));
    }
    if (!any) {
      s.leaped_slice_samples += std::uint64_t(s.rays());
      continue;
    }
    if (k < near_slices) {  // in front of the section's near bound: left out whole
      s.near.push_back({zs, 0, inside});
      s.near_inside += inside;
      continue;
    }
    lc.rows += left_out;
    lc.trims += trimmed;
    if (!computed) {  // every row left out: nothing to fetch or z-interpolate
      s.leaped.push_back({zs, static_cast<int>(s.slices.size()), inside});
      s.leaped_keep.insert(s.leaped_keep.end(), rows.begin(), rows.end());
      ++lc.slices;
      continue;
    }
    if (trim) s.row_keep.insert(s.row_keep.end(), rows.begin(), rows.end());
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
    // Unpermuted fetch-unit box, in the stored volume's grid: the active sub-volume's voxel
    // u is stored voxel volume_base + u, so an odd base straddles fetch units.
    int ulo[3], uhi[3];
    for (int a = 0; a < 3; ++a) {
      int lo = plo[a], hi = phi[a];
      if (a == 2 && v.flip[2]) std::tie(lo, hi) = std::pair(n[2] - 1 - hi, n[2] - 1 - lo);
      const int ua = v.axis[a];
      ulo[ua] = (lo + v.volume_base[ua]) / grid.unit_voxels[ua];
      uhi[ua] = (hi + v.volume_base[ua]) / grid.unit_voxels[ua];
    }
    SliceWork sw;
    sw.zs = zs;
    sw.inside = inside;
    // The cells the samples interpolate from (cell_weight: i0 >= floor(lo), i1 <= floor(hi) + 1).
    sw.x0 = std::clamp(static_cast<int>(b.lo[0] >> pf), 0, n[0] - 1);
    sw.y0 = std::clamp(static_cast<int>(b.lo[1] >> pf), 0, n[1] - 1);
    sw.x1 = std::clamp(static_cast<int>(b.hi[0] >> pf) + 1, 0, n[0] - 1);
    sw.y1 = std::clamp(static_cast<int>(b.hi[1] >> pf) + 1, 0, n[1] - 1);
    sw.voxels = static_cast<std::uint32_t>((sw.x1 - sw.x0 + 1) * (sw.y1 - sw.y0 + 1));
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
        SlabWork nw;
        for (int a = 0; a < 3; ++a) {
          nw.lo[a] = ulo[a];
          nw.hi[a] = uhi[a];
        }
        nw.lo[za] = nw.hi[za] = u;
        s.slabs.push_back(nw);
      }
      SlabWork& slab = s.slabs[static_cast<std::size_t>(si)];
      for (int a = 0; a < 3; ++a) {
        if (a == za) continue;
        slab.lo[a] = std::min(slab.lo[a], ulo[a]);
        slab.hi[a] = std::max(slab.hi[a], uhi[a]);
      }
      slab.last_use = slice_index;
      first = std::min(first, si);
      last = std::max(last, si);
    }
    sw.slab_first = first;
    sw.slab_last = last;
    s.slices.push_back(sw);
  }
  s.lit.assign(static_cast<std::size_t>(w) * std::size_t(h), 0);
  for (int y = 0; y < h; ++y) {
    int c = 0;
    const int* row = edges.data() + std::size_t(y) * std::size_t(w + 1);
    for (int x = 0; x < w; ++x) {
      c += row[x];
      const bool lit = c > 0;
      s.lit[std::size_t(y) * std::size_t(w) + std::size_t(x)] = lit ? 1 : 0;
      s.lit_rays += lit ? 1 : 0;
    }
  }
}

}  // namespace

namespace {

SectionPlan plan_fixed(const SampleGeometry& geo, int sw, int sh, const FetchGrid& grid,
                       bool gradients, bool back_to_front, const LeapBitmap* leap = nullptr,
                       const CutLeap& cuts = {}, const NearSkip* near = nullptr) {
  LeapCounts lc;
  SectionPlan p;
  p.grid = grid;
  p.gradients = gradients;
  p.back_to_front = back_to_front;
  p.section_width = sw;
  p.section_height = sh;
  const int w = geo.width(), h = geo.height();
  p.sections_x = (w + sw - 1) / sw;
  p.sections_y = (h + sh - 1) / sh;
  for (int sy = 0; sy < p.sections_y; ++sy)
    for (int sx = 0; sx < p.sections_x; ++sx) {
      Section s;
      s.index = static_cast<int>(p.sections.size());
      s.x0 = sx * sw;
      s.y0 = sy * sh;
      s.x1 = std::min(w, s.x0 + sw) - 1;
      s.y1 = std::min(h, s.y0 + sh) - 1;
      plan_section(geo, grid, gradients, back_to_front, leap, cuts, near, lc, s);
      for (const auto& sl : s.slabs) {
        p.max_slab_units = std::max(p.max_slab_units, sl.units());
        p.units += sl.units();
      }
      p.slabs += s.slabs.size();
      for (const auto& sl : s.slices) {
        p.max_slice_voxels = std::max<std::uint64_t>(p.max_slice_voxels, sl.voxels);
        p.voxels += sl.voxels;
        p.max_slabs_per_slice = std::max(p.max_slabs_per_slice, sl.slab_last - sl.slab_first + 1);
      }
      p.max_rays = std::max(p.max_rays, s.rays());
      p.near_slices += s.near.size();
      p.near_positions += s.near_inside;
      p.sections.push_back(std::move(s));
    }
  p.leaping = leap != nullptr;
  p.leap_lookups = lc.lookups;
  p.leap_rows = lc.rows;
  p.leap_trims = lc.trims;
  p.leap_slices = lc.slices;
  p.near_rows = lc.near_rows;
  p.near_row_positions = lc.near_row_positions;
  p.cut_leaping = cuts.host != nullptr;
  p.cut_positions = lc.cut_positions;
  p.cut_rows = lc.cut_rows;
  p.units_without_leap = p.units;
  p.voxels_without_leap = p.voxels;
  p.near_skipping = near != nullptr;
  p.slabs_without_near = p.slabs;
  p.units_without_near = p.units;
  p.voxels_without_near = p.voxels;
  return p;
}

}  // namespace

std::pair<int, int> choose_section(const SampleGeometry& geo, const ChipConfig& cfg,
                                   const FetchGrid& grid, bool gradients, bool back_to_front) {
  const bool aw = cfg.section_width == 0, ah = cfg.section_height == 0;
  auto even_up = [](int n) { return std::max(2, n + (n & 1)); };
  // Sections larger than the image (rounded up to whole stamps) add nothing.
  const int wmax = std::min(4096, even_up(geo.width())),
            hmax = std::min(4096, even_up(geo.height()));
  auto size = [&](int s) {
    return std::pair<int, int>{aw ? std::min(s, wmax) : cfg.section_width,
                               ah ? std::min(s, hmax) : cfg.section_height};
  };
  auto fits = [&](int s) {
    const auto [w, h] = size(s);
    if (std::int64_t(w) * h > cfg.accumulator_rays) return false;
    return plan_shortfall(plan_fixed(geo, w, h, grid, gradients, back_to_front), cfg).empty();
  };
  // The largest size the accumulator sets allow: s x s (both auto) or s x fixed rays.
  int top = std::max(aw ? wmax : 2, ah ? hmax : 2);
  const int fixed = aw && ah ? 0 : (aw ? cfg.section_height : cfg.section_width);
  int by_rays = fixed ? cfg.accumulator_rays / fixed
                      : static_cast<int>(std::sqrt(double(cfg.accumulator_rays)));
  while (fixed == 0 && std::int64_t(by_rays + 1) * (by_rays + 1) <= cfg.accumulator_rays) ++by_rays;
  top = std::min(top, by_rays & ~1);
  if (top < 2) return {0, 0};
  // From the top down by halving to the first size that fits, then the largest even size
  // between it and twice it (a plan's footprint grows with its section).
  int lo = top, hi = top + 2;  // lo: the candidate; hi: the smallest size known not to fit
  while (!fits(lo)) {
    if (lo == 2) return {0, 0};
    hi = lo;
    lo = std::max(2, (lo / 2) & ~1);
  }
  while (hi - lo > 2) {
    const int mid = ((lo + hi) / 2) & ~1;
    if (mid <= lo || mid >= hi) break;
    if (fits(mid))
      lo = mid;
    else
      hi = mid;
  }
  return size(lo);
}

SectionPlan plan_sections(const SampleGeometry& geo, const ChipConfig& cfg, const FetchGrid& grid,
                          bool gradients, bool back_to_front, const LeapBitmap* leap,
                          const DatapathSetup* cuts, const NearSkip* near) {
  int sw = cfg.section_width, sh = cfg.section_height;
  if (sw == 0 || sh == 0) {
    const auto [w, h] = choose_section(geo, cfg, grid, gradients, back_to_front);
    if (w == 0) {
      // Not even the smallest section fits: report what it needs.
      ChipConfig two = cfg;
      two.section_width = sw ? sw : 2;
      two.section_height = sh ? sh : 2;
      const SectionPlan p =
          plan_fixed(geo, two.section_width, two.section_height, grid, gradients, back_to_front);
      fail("BufferTooSmall", "no section fits the buffers for this view: a {}x{} section: {}",
           two.section_width, two.section_height, plan_shortfall(p, cfg));
    }
    sw = w;
    sh = h;
  }
  SectionPlan p = plan_fixed(geo, sw, sh, grid, gradients, back_to_front);
  const std::string shortfall = plan_shortfall(p, cfg);
  if (!shortfall.empty()) {
    ChipConfig a = cfg;
    a.section_width = a.section_height = 0;
    const auto [w, h] = choose_section(geo, a, grid, gradients, back_to_front);
    fail(
        "BufferTooSmall", "section {}x{}: {}; {}", sw, sh, shortfall,
        w ? fmt::format("the largest section that fits is {}x{} (section.width/height: auto)", w, h)
          : std::string("no section fits"));
  }
  p.auto_size = cfg.section_width == 0 || cfg.section_height == 0;
  if (cuts && cuts->cut_planes == 0) cuts = nullptr;
  if (near && !near_skip_applies(*near)) near = nullptr;
  if (leap || cuts || near) {
    // The same sections with rows and slices left out: every footprint is a subset of the one
    // above, so the plan fits the same buffers.
    const CutLeap cl{cuts, cfg.faults.cut_leap_one_more};
    SectionPlan l = plan_fixed(geo, sw, sh, grid, gradients, back_to_front, leap, cl, near);
    l.auto_size = p.auto_size;
    l.units_without_leap = p.units;
    l.voxels_without_leap = p.voxels;
    if (near) {
      // What near-bound skipping saves: against the same plan without it.
      const SectionPlan w =
          leap || cuts ? plan_fixed(geo, sw, sh, grid, gradients, back_to_front, leap, cl) : p;
      l.slabs_without_near = w.slabs;
      for (const Section& ws : w.sections)
        l.near_work.insert(l.near_work.end(), ws.slices.begin(), ws.slices.end());
      l.units_without_near = w.units;
      l.voxels_without_near = w.voxels;
      // The leaping counters compare with the plan without leaping, near skipping included.
      const SectionPlan nl =
          leap || cuts ? plan_fixed(geo, sw, sh, grid, gradients, back_to_front, nullptr, {}, near)
                       : l;
      l.units_without_leap = nl.units;
      l.voxels_without_leap = nl.voxels;
    }
    return l;
  }
  return p;
}

bool near_skip_applies(const NearSkip& n) {
  if (!n.host || !n.host->depth.testing()) return false;
  bool any = false;
  for (int k = 0; k < 2; ++k) {
    if (!n.host->depth.reads(k)) continue;
    if (!n.depth[k] || n.depth[k]->size() != std::size_t(n.width) * std::size_t(n.height))
      return false;  // refused later by the host (BadDepthInput)
    any = true;
  }
  // Never/Always alone: nothing to bound (a Never is the stop rule's, ending rays at once).
  return any;
}

std::string plan_shortfall(const SectionPlan& p, const ChipConfig& cfg) {
  const int k1 = cfg.slabs_ahead + 1;
  const std::uint64_t vwords =
      std::uint64_t(k1) * p.max_slab_units * std::uint64_t(p.grid.unit_bytes) / 16;
  const rtl::Sram vs = cfg.voxel_slice_sram();
  if (vwords > vs.words())
    return vs.shortfall(vwords, std::to_string(k1) + " slabs of the largest section footprint (" +
                                    std::to_string(p.max_slab_units) + " fetch units of " +
                                    std::to_string(p.grid.unit_bytes) + " bytes each)");
  const rtl::Sram zs = cfg.zslice_sram();
  if (2 * p.max_slice_voxels > zs.words())
    return zs.shortfall(2 * p.max_slice_voxels, "two halves of the largest z-interpolated slice (" +
                                                    std::to_string(p.max_slice_voxels) +
                                                    " voxels each)");
  // Each section uses one of the two sets, so one set must hold a section.
  if (p.max_rays > cfg.accumulator_rays)
    return fmt::format(
        "one section of rays needs {} ray accumulators of SRAM 'ray accumulators', whose sets "
        "hold {} each (buffers.accumulator_rays): short by {} rays",
        p.max_rays, cfg.accumulator_rays, p.max_rays - cfg.accumulator_rays);
  if (cfg.check_slab_slots && p.max_slabs_per_slice > k1)
    return fmt::format(
        "a slice reads {} slabs at once but the voxel slice buffer holds k+1 = {} "
        "(buffers.slabs_ahead = {}): short by {} slabs",
        p.max_slabs_per_slice, k1, cfg.slabs_ahead, p.max_slabs_per_slice - k1);
  return "";
}

}  // namespace vpsim::sequencer
