#include "sequencer/z_interpolator.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>

#include "pipelines/combiner.h"
#include "pipelines/field.h"
#include "pipelines/interpolate.h"

namespace vpsim::sequencer {

using namespace pipelines;

namespace {
// Voxel j of a fetch unit's bytes (little-endian words when 16-bit).
std::uint16_t voxel_of(const std::uint8_t* b, std::size_t j, bool wide) {
  return wide ? std::uint16_t(b[2 * j] | (b[2 * j + 1] << 8)) : std::uint16_t(b[j]);
}

// A whole fetch unit's voxels (no face tests): voxel j of its bytes to out[offset[j]]. The
// common counts (one 16-byte word of 8-bit or 16-bit voxels) as constants, for the loop to
// unroll.
template <bool Wide>
void place_unit(std::uint16_t* out, const std::ptrdiff_t* offset, const std::uint8_t* b,
                std::size_t n) {
  auto put = [&](std::size_t j) { out[offset[j]] = voxel_of(b, j, Wide); };
  constexpr std::size_t kWord = Wide ? 8 : 16;
  if (n == kWord) {
    for (std::size_t j = 0; j < kWord; ++j) put(j);
    return;
  }
  for (std::size_t j = 0; j < n; ++j) put(j);
}
}  // namespace

ZInterpolator::ZInterpolator(const ChipConfig& cfg, FrameState& f, const DatapathSetup& host,
                             const RecordLayout& layout, rtl::DataSram<VoxelWord>& voxels,
                             const std::vector<std::uint32_t>& slot_owner, TableMemories& tables)
    : buffer(cfg.zslice_sram(), "sample stepper (interpolation)", "slice"),
      cfg_(cfg),
      f_(f),
      host_(host),
      layout_(layout),
      voxels_(voxels),
      slot_owner_(slot_owner),
      tables_(tables) {
  buffer.set_clock(&now_);
  // A 16-byte word holds 16 / b voxels of b bytes, two along z: 8 / b columns.
  const int voxel_bytes = f.plan->grid.voxel_bytes;
  columns_per_word_ = std::uint32_t(std::max(1, 8 / voxel_bytes));
  decoded_.resize(static_cast<std::size_t>(f.slots));
  const std::size_t nwords = std::size_t{1} << (8 * voxel_bytes);
  auto table_of = [&](const FieldExtractor& fx) {
    std::vector<std::uint16_t> t(nwords);
    for (std::size_t w = 0; w < nwords; ++w)
      t[w] = static_cast<std::uint16_t>(fx(std::uint32_t(w)));
    return t;
  };
  value_of_ = table_of(host.field);
  grad_of_ = table_of(host.grad_field);
  for (const FieldExtractor& lx : host.leaf_fields) leaf_of_.push_back(table_of(lx));
  for (const SlabState& st : f.slabs) {
    const Section& sec = f.plan->sections[static_cast<std::size_t>(st.section)];
    last_slice_.push_back(std::size_t(f.first_slice[static_cast<std::size_t>(st.section)]) +
                          std::size_t(sec.slabs[static_cast<std::size_t>(st.slab)].last_use));
  }
  rec0_.resize(std::size_t(f.plan->max_slice_voxels));
  rec1_.resize(std::size_t(f.plan->max_slice_voxels));
}

void ZInterpolator::model_error(const std::string& m) {
  rtl::report_model_error(errors_, fmt::format("z-interpolator at cycle {}: {}", now_, m));
}

ZInterpolator::SliceCost ZInterpolator::slice_cost(const SliceWork& w, const SliceRef& r) const {
  SliceCost k;
  k.words = (std::uint64_t(w.voxels) + columns_per_word_ - 1) / columns_per_word_ *
            std::uint64_t(r.last_slab - r.first_slab + 1);
  k.compute = (w.voxels + std::uint64_t(cfg_.zinterp_voxels_per_cycle) - 1) /
              std::uint64_t(cfg_.zinterp_voxels_per_cycle);
  k.ports = voxels_.read_cycles(k.words);
  return k;
}

const ZInterpolator::DecodedSlab& ZInterpolator::decode(int slab) {
  const std::uint64_t slot = std::uint64_t(slab) % f_.slots;
  const std::uint32_t tag = std::uint32_t(slab) + 1;
  const std::uint64_t base = slot * f_.max_slab_words;
  DecodedSlab& d = decoded_[static_cast<std::size_t>(slot)];
  // The slot must still hold the slab: its owner unchanged and its words neither released nor
  // overwritten (a release clears every word of the slot; a new owner's bursts retag them).
  if (slot_owner_[static_cast<std::size_t>(slot)] != tag || !voxels_.holds(base, tag)) {
    model_error(fmt::format(
        "slab {} is read from voxel slice buffer slot {}, which {} (released too early?)", slab,
        slot,
        slot_owner_[static_cast<std::size_t>(slot)] == tag
            ? std::string("no longer holds it")
            : fmt::format("now belongs to slab {}",
                          std::int64_t(slot_owner_[static_cast<std::size_t>(slot)]) - 1)));
  }
  if (d.owner == tag && voxels_.holds(base, tag)) return d;
  const FrameState& f = f_;
  const SlabState& st = f.slabs[static_cast<std::size_t>(slab)];
  const SlabWork& sw = f.plan->sections[static_cast<std::size_t>(st.section)]
                           .slabs[static_cast<std::size_t>(st.slab)];
  const FetchGrid& g = f.plan->grid;
  const ViewSetup& v = host_.view;
  // The active sub-volume (the whole volume without one): the slab's units are in the stored
  // volume's grid, its stored voxel s is the box's s - vb; voxels outside the box are not
  // decoded.
  const auto& dims = v.volume_dims;
  const auto& vb = v.volume_base;
  const int a0 = v.axis[0], a1 = v.axis[1], a2 = v.axis[2];
  // Unpermuted voxel range of the slab in the box's coordinates, clipped to the box.
  int vlo[3], vhi[3];
  for (int a = 0; a < 3; ++a) {
    vlo[a] = std::max(0, sw.lo[a] * g.unit_voxels[a] - vb[a]);
    vhi[a] = std::min(dims[a] - 1, (sw.hi[a] + 1) * g.unit_voxels[a] - 1 - vb[a]);
  }
  d.owner = tag;
  d.x0 = vlo[a0];
  d.y0 = vlo[a1];
  d.w = vhi[a0] - vlo[a0] + 1;
  d.h = vhi[a1] - vlo[a1] + 1;
  d.layers = vhi[a2] - vlo[a2] + 1;
  d.words.assign(std::size_t(d.layers) * std::size_t(d.h) * std::size_t(d.w), 0);
  const int wpu = g.unit_bytes / 16;
  // Where each voxel of a unit goes in the decoded layers: the destination strides of the
  // unpermuted axes (x_v: 1, y_v: w, layer: h x w) and, per voxel of the unit in the order of
  // its bytes (voxel j at byte j x voxel_bytes: FetchGrid::byte_of numbers a unit's voxels
  // without a gap), its offset from the unit's first voxel and its place in the unit.
  std::ptrdiff_t stride[3];
  stride[a0] = 1;
  stride[a1] = d.w;
  stride[a2] = std::ptrdiff_t(d.h) * d.w;
  const int uvx = g.unit_voxels[0];
  const std::size_t nvox = std::size_t(g.unit_bytes / g.voxel_bytes);
  std::vector<std::ptrdiff_t> offset(nvox);
  std::vector<std::array<int, 3>> place(nvox);
  for (int vz = 0; vz < 2; ++vz)
    for (int vy = 0; vy < 2; ++vy)
      for (int vx = 0; vx < uvx; ++vx) {
        const std::size_t j = std::size_t(g.byte_of(vx, vy, vz) / g.voxel_bytes);
        offset[j] = vx * stride[0] + vy * stride[1] + vz * stride[2];
        place[j] = {vx, vy, vz};
      }
  const bool wide = g.voxel_bytes == 2;
  std::uint16_t* out = d.words.data();
  std::uint8_t bytes[64];
  // A unit's bytes (every word's tag checked, in order): a one-word unit's as the word holds
  // them, a longer unit's copied together.
  const auto unit_bytes = [&](std::uint64_t first) -> const std::uint8_t* {
    if (wpu == 1) return voxels_.peek(first, tag).b;
    for (int j = 0; j < wpu; ++j)
      std::copy_n(voxels_.peek(first + std::uint64_t(j), tag).b, 16, bytes + 16 * j);
    return bytes;
  };
  // The x bounds in locals: the peeks' error path is a call, after which members and the
  // host's fields would be read again for every unit.
  const int ux_lo = sw.lo[0], ux_hi = sw.hi[0], vb0 = vb[0], dims0 = dims[0];
  const std::ptrdiff_t sx = stride[0], dx0 = std::ptrdiff_t(vlo[0]) * sx;
  std::uint64_t unit = 0;
  for (int uz = sw.lo[2]; uz <= sw.hi[2]; ++uz)
    for (int uy = sw.lo[1]; uy <= sw.hi[1]; ++uy) {
      // The first voxel of the row's units along y and z in the box's coordinates (negative
      // below an odd base), whether those of the row lie inside the box, and the row's index
      // in the decoded layers (negative off the box's low faces: only the voxels inside the
      // box are written).
      const int uy0 = uy * 2 - vb[1], uz0 = uz * 2 - vb[2];
      const bool row_inside = uy0 >= 0 && uz0 >= 0 && uy0 + 2 <= dims[1] && uz0 + 2 <= dims[2];
      const std::ptrdiff_t row = (uy0 - vlo[1]) * stride[1] + (uz0 - vlo[2]) * stride[2] - dx0;
      for (int ux = ux_lo; ux <= ux_hi; ++ux, ++unit) {
        const std::uint8_t* b = unit_bytes(base + unit * std::uint64_t(wpu));
        const int ux0 = ux * uvx - vb0;
        const std::ptrdiff_t dst = row + ux0 * sx;
        // Units on the box's faces are partly outside it (padding of odd sizes, voxels beyond
        // the active sub-volume): voxel by voxel.
        if (row_inside && ux0 >= 0 && ux0 + uvx <= dims0) {  // the common case, no tests
          if (wide)
            place_unit<true>(out + dst, offset.data(), b, nvox);
          else
            place_unit<false>(out + dst, offset.data(), b, nvox);
          continue;
        }
        for (std::size_t j = 0; j < nvox; ++j) {
          const auto [vx, vy, vz] = place[j];
          if (ux0 + vx < 0 || uy0 + vy < 0 || uz0 + vz < 0 || ux0 + vx >= dims[0] ||
              uy0 + vy >= dims[1] || uz0 + vz >= dims[2])
            continue;
          out[dst + offset[j]] = voxel_of(b, j, wide);
        }
      }
    }
  // Permuted z of layer l: u2 = vlo[a2] + l, z_v = u2 (or N - 1 - u2 when z_v is flipped).
  d.z0 = v.flip[2] ? host_.nz - 1 - vlo[a2] : vlo[a2];
  d.zstep = v.flip[2] ? -1 : 1;
  return d;
}

ZInterpolator::PlaneView ZInterpolator::plane(const SliceRef& r, int zv) {
  const FetchGrid& g = f_.plan->grid;
  const ViewSetup& v = host_.view;
  const int a2 = v.axis[2];
  const int u2 = v.flip[2] ? host_.nz - 1 - zv : zv;
  const int unit = (u2 + v.volume_base[a2]) / g.unit_voxels[a2];  // in the stored grid
  for (int s = r.first_slab; s <= r.last_slab; ++s) {
    const SlabState& st = f_.slabs[static_cast<std::size_t>(s)];
    const SlabWork& sw = f_.plan->sections[static_cast<std::size_t>(st.section)]
                             .slabs[static_cast<std::size_t>(st.slab)];
    if (sw.lo[a2] != unit) continue;
    const DecodedSlab& d = decode(s);
    const int l = (zv - d.z0) * d.zstep;
    PlaneView p;
    p.base = d.words.data() + std::size_t(l) * std::size_t(d.h) * std::size_t(d.w);
    p.x0 = d.x0;
    p.y0 = d.y0;
    p.x1 = d.x0 + d.w - 1;
    p.y1 = d.y0 + d.h - 1;
    p.w = d.w;
    return p;
  }
  model_error(fmt::format("voxel slice z_v = {} is in none of the slabs {}..{} the slice reads", zv,
                          r.first_slab, r.last_slab));
  return {};
}

template <class Out>
void ZInterpolator::make_records(const SliceWork& w, const PlaneView* pl, Out&& out_of) {
  // pl[0], pl[1], pl[2]: the planes at z_v - 1, z_v, z_v + 1 (permuted; the centre when a
  // neighbour is outside the volume or not needed).
  const PlaneView& pc = pl[1];
  const int nx = host_.nx, ny = host_.ny;
  const bool fw = host_.forward_gradient, flip = host_.view.flip[2];
  // Unpermuted neighbours along z_v's axis: u + 1 is z_v - 1 when the axis is flipped.
  const PlaneView& pu = flip ? pl[0] : pl[2];
  const PlaneView& pd = fw ? pc : (flip ? pl[2] : pl[0]);
  const int ncol = layout_.ncol;
  const int g = layout_.grad ? 1 : 0;
  // Every voxel the records read must be inside the planes' resident footprints.
  const int rx0 = std::max(0, w.x0 - g), rx1 = std::min(nx - 1, w.x1 + g);
  const int ry0 = std::max(0, w.y0 - g), ry1 = std::min(ny - 1, w.y1 + g);
  for (const PlaneView* p : {&pc, &pu, &pd})
    if (!p->base || rx0 < p->x0 || rx1 > p->x1 || ry0 < p->y0 || ry1 > p->y1) {
      model_error(fmt::format(
          "the footprint x_v {}..{}, y_v {}..{} of slice z_s = {} is not inside the voxels the "
          "slabs hold (x_v {}..{}, y_v {}..{})",
          rx0, rx1, ry0, ry1, w.zs, p->x0, p->x1, p->y0, p->y1));
      for (std::uint32_t i = 0; i < w.voxels; ++i) out_of(i) = ZRecord{};
      return;
    }
  // The loop with the record kind and the gradient channels as constants.
  const int kind = host_.classify_first ? 2 : (ncol == 4 ? 1 : 0);
  switch (kind * 2 + g) {
    case 0:
      records<0, false>(w, pc, pu, pd, out_of);
      break;
    case 1:
      records<0, true>(w, pc, pu, pd, out_of);
      break;
    case 2:
      records<1, false>(w, pc, pu, pd, out_of);
      break;
    case 3:
      records<1, true>(w, pc, pu, pd, out_of);
      break;
    case 4:
      records<2, false>(w, pc, pu, pd, out_of);
      break;
    default:
      records<2, true>(w, pc, pu, pd, out_of);
  }
}

// Kind 0: the field value; 1: the values of up to four fields; 2: classify-first RGBA.
template <int Kind, bool Grad, class Out>
void ZInterpolator::records(const SliceWork& w, const PlaneView& pc, const PlaneView& pu,
                            const PlaneView& pd, Out&& out_of) {
  // A copy of the record sink: its own, it stays in registers (the records' stores could
  // otherwise be to the caller's and it would be reloaded for every record).
  std::decay_t<Out> record_at = out_of;
  const int nx = host_.nx, ny = host_.ny, up = host_.up, cf = host_.cf;
  const bool fw = host_.forward_gradient;
  constexpr int ncol = Kind == 0 ? 1 : 4;
  // The record channels of the differences along x_v, y_v and z_v (the unpermuted axes').
  const int kx = ncol + host_.view.axis[0], ky = ncol + host_.view.axis[1],
            kz = ncol + host_.view.axis[2];
  const std::uint16_t* value_of = value_of_.data();
  const std::uint16_t* grad_of = grad_of_.data();
  // Offsets into the planes' voxel words of row y (plus x).
  auto row = [](const PlaneView& p, int y) { return std::ptrdiff_t(y - p.y0) * p.w - p.x0; };
  const std::uint16_t *bc = pc.base, *bu = pu.base, *bd = pd.base;
  std::uint32_t i = 0;
  for (int y = w.y0, y1 = w.y1, x1 = w.x1; y <= y1; ++y) {
    const int yu = y + 1 < ny ? y + 1 : y, yd = fw ? y : (y > 0 ? y - 1 : y);
    const std::ptrdiff_t rc = row(pc, y), ryu = row(pc, yu), ryd = row(pc, yd);
    const std::ptrdiff_t ru = row(pu, y), rd = row(pd, y);
    // The record of x, its neighbours along x_v at xu and xd (for the gradient).
    const auto put = [&](int x, int xu, int xd) {
      std::int32_t* out = record_at(i++).c;
      const std::uint16_t word = bc[rc + x];
      if constexpr (Kind == 2) {
        Rgba leaf[4];
        for (int l = 0; l < host_.leaves; ++l) {
          const Classifier& cl =
              l == 0 ? host_.classifier : host_.leaf_classifier[std::size_t(l - 1)];
          const std::uint16_t v = l == 0 ? value_of[word] : leaf_of_[std::size_t(l - 1)][word];
          leaf[l] = tables_.lut(l, std::size_t(cl.index(v)));
        }
        Rgba c = combine_tree(host_.cls, leaf, host_.leaves, cf);
        if (host_.cf_weighted)
          for (int k = 0; k < 3; ++k) c[k] = weight_color(c[3], c[k], cf);
        for (int k = 0; k < 4; ++k) out[k] = static_cast<std::int32_t>(c[k]);
      } else if constexpr (Kind == 1) {
        out[0] = std::int32_t(value_of[word]) << up;
        for (int l = 1; l < 4; ++l)
          out[l] = l < host_.leaves ? std::int32_t(leaf_of_[std::size_t(l - 1)][word]) << up : 0;
      } else {
        out[0] = std::int32_t(value_of[word]) << up;
      }
      if constexpr (Grad) {
        out[kx] = central_difference(grad_of[bc[rc + xu]], grad_of[bc[rc + xd]]) << up;
        out[ky] = central_difference(grad_of[bc[ryu + x]], grad_of[bc[ryd + x]]) << up;
        out[kz] = central_difference(grad_of[bu[ru + x]], grad_of[bd[rd + x]]) << up;
      }
    };
    if constexpr (Grad) {
      // The neighbours clamped at the volume's faces (x itself beyond them; the forward
      // difference's lower one is x); inside, x + 1 and x - 1 (or x) without the tests.
      const auto face = [&](int x) {
        put(x, x + 1 < nx ? x + 1 : x, fw ? x : (x > 0 ? x - 1 : x));
      };
      const int lo = std::max(w.x0, 1), hi = std::min(x1, nx - 2), down = fw ? 0 : 1;
      int x = w.x0;
      for (; x <= x1 && x < lo; ++x) face(x);
      for (; x <= hi; ++x) put(x, x + 1, x - down);
      for (; x <= x1; ++x) face(x);
    } else {
      for (int x = w.x0; x <= x1; ++x) put(x, x, x);
    }
  }
}

void ZInterpolator::start(const SliceRef& r, const SliceWork& w) {
  const DatapathSetup& h = host_;
  const std::int64_t zv = std::clamp<std::int64_t>(h.oz + std::int64_t(w.zs) * h.dzz, 0, h.zmax);
  const CellWeight cz = cell_weight(zv, h.pf, h.wb, h.nz);
  const bool grad = layout_.grad;
  auto planes_at = [&](int z, PlaneView* pl) {
    pl[1] = plane(r, z);
    pl[0] = grad && z - 1 >= 0 ? plane(r, z - 1) : pl[1];
    pl[2] = grad && z + 1 < h.nz ? plane(r, z + 1) : pl[1];
  };
  // Into the free half of the z-slice buffer (the halves alternate; the fault swaps late once).
  const bool swap = std::int64_t(swaps_) != cfg_.faults.zslice_swap_late;
  ++swaps_;
  if (swap) half_ ^= 1u;
  for (const ZSliceReady& z : f_.zslices)
    if (z.half == half_)
      model_error(
          fmt::format("slice {} is written into z-slice half {}, which still holds "
                      "slice {} (not yet sampled)",
                      next_, half_, z.slice));
  const std::uint64_t base = std::uint64_t(half_) * (buffer.words() / 2);
  const std::uint32_t tag = std::uint32_t(next_) + 1;
  PlaneView pl[3];
  planes_at(cz.i0, pl);
  auto run = buffer.write_run(base, w.voxels, tag);
  if (cz.w == 0) {  // the slice lies on a voxel slice: its records as they are
    make_records(w, pl, [run](std::uint32_t i) mutable -> ZRecord& { return run[i]; });
    return;
  }
  make_records(w, pl, [r = rec0_.data()](std::uint32_t i) -> ZRecord& { return r[i]; });
  planes_at(cz.i1, pl);
  make_records(w, pl, [r = rec1_.data()](std::uint32_t i) -> ZRecord& { return r[i]; });
  const int nc = layout_.channels();
  z_lerps += std::uint64_t(w.voxels) * std::uint64_t(nc);  // the loop's lerp_code calls
  for (std::uint32_t i = 0; i < w.voxels; ++i) {
    ZRecord& o = run[i];
    const ZRecord &a = rec0_[i], &b = rec1_[i];
    for (int k = 0; k < nc; ++k)
      o.c[k] = static_cast<std::int32_t>(lerp_code(a.c[k], b.c[k], cz.w, h.wb));
  }
}

void ZInterpolator::release() {
  // In fetch order: a slab goes when every slice that reads it has been made (or skipped),
  // or when its section ended early and none of its bursts is still in flight.
  std::uint64_t released = 0;
  while (next_slab_free()) {
    release_slab();
    ++released;
  }
  // Fault: one slab more than may go, each time some go.
  if (released > 0 && cfg_.faults.release_slab_early && f_.slabs_released < f_.slabs_started)
    release_slab();
}

void ZInterpolator::release_slab() {
  const std::uint64_t slot = f_.slabs_released % f_.slots;
  voxels_.release(slot * f_.max_slab_words, f_.max_slab_words);
  ++f_.slabs_released;
}

void ZInterpolator::skip_ended() {
  while (remaining_ == 0 && next_ < f_.slices.size() && next_slice_ended()) {
    const SliceRef& r = f_.slices[next_];
    const SliceWork& w = f_.plan->sections[static_cast<std::size_t>(r.section)]
                             .slices[static_cast<std::size_t>(r.slice)];
    const int d = f_.section_ended[static_cast<std::size_t>(r.section)] == kEndedByDepth ? 1 : 0;
    cycles_saved[d] += slice_cost(w, r).cycles();
    ++slices_skipped[d];
    ++next_;
  }
}

bool ZInterpolator::step(Cycle c, Tick now_ps) {
  Cause cause = Cause::Idle;
  bool progress = false;
  const std::uint64_t before = f_.slabs_released;
  skip_ended();
  release();
  if (f_.slabs_released != before) progress = true;
  if (remaining_ == 0 && next_ < f_.slices.size()) {
    const SliceRef& r = f_.slices[next_];
    auto resident = [&] {
      for (int s = r.first_slab; s <= r.last_slab; ++s)
        if (!f_.slabs[static_cast<std::size_t>(s)].resident(now_ps)) return false;
      return true;
    };
    if (both_halves_full()) {
      cause = Cause::BufferFull;
    } else if (!resident()) {
      cause = r.slice == 0 ? Cause::SectionSwitch : Cause::Memory;
    } else {
      const SliceWork& w = f_.plan->sections[static_cast<std::size_t>(r.section)]
                               .slices[static_cast<std::size_t>(r.slice)];
      cur_voxels_ = w.voxels;
      const SliceCost k = slice_cost(w, r);
      remaining_ = k.cycles();
      static_cast<rtl::Sram&>(voxels_).read(k.words);  // the hardware's reads of the slice
      if (k.ports > k.compute) port_limited_cycles += k.ports - k.compute;
      start(r, w);
    }
  }
  if (remaining_ > 0) {
    cause = Cause::Busy;
    progress = true;
    if (--remaining_ == 0) finish(c);
  }
  cycles.add(cause);
  last_ = cause;
  return progress;
}

void ZInterpolator::finish(Cycle c) {
  f_.zslices.push_back({c + 1, half_, next_});
  buffer.occupancy(std::uint64_t(cur_voxels_) * f_.zslices.size());
  ++slices_made;
  voxels_made += cur_voxels_;
  ++next_;
  release();
}

void ZInterpolator::describe(std::ostream& os) const {
  os << "    z-interpolator: slice " << next_ << "/" << f_.slices.size() << ", " << remaining_
     << " cycles left, " << f_.zslices.size() << "/2 z-slice halves full, slabs released "
     << f_.slabs_released << "/" << f_.slabs_started << " started, last " << cause_name(last_)
     << "\n";
}

}  // namespace vpsim::sequencer
