#include "sequencer/space_leaping.h"

#include <algorithm>

#include "sim/error.h"
#include "sim/host_time.h"

namespace vpsim::sequencer {

using vpsim::BlendMode;
using vpsim::DepthOutput;
using vpsim::DepthWrite;

const char* leap_rule_name(LeapBitmap::Rule r) {
  switch (r) {
    case LeapBitmap::Rule::ZeroAlpha:
      return "zero alpha";
    case LeapBitmap::Rule::MipRepeat:
      return "mip, ray holds a sample";
    case LeapBitmap::Rule::None:
      break;
  }
  return "none";
}

LeapBitmap::Rule leap_rule(const DatapathSetup& host) {
  const pipelines::CompositorConfig& k = host.comp;
  if (host.leaves != 1 || host.multi) return LeapBitmap::Rule::None;
  // The planner trims a row's one inside span; a crop other than the sub-volume can give a
  // row several spans (docs/cycle-model.md, "Crop"), which leaping does not trim.
  if (host.crop && host.crop_function != 0x80) return LeapBitmap::Rule::None;
  const bool first_nonzero = k.depth_mode == DepthOutput::FirstNonZero;
  // A sample of alpha 0 adds round(t·0) = 0 to every channel (front to back) or keeps
  // round(1·C) = C (back to front); the depth waits for alpha > 0; only a threshold of 0 would
  // end the ray on it.
  if ((k.mode == BlendMode::FrontToBack || k.mode == BlendMode::BackToFront) && k.weighted &&
      first_nonzero && !(k.ert && k.ert_code == 0))
    return LeapBitmap::Rule::ZeroAlpha;
  // MIP keeps a later sample only when its extremum channel is strictly larger; a sample whose
  // classified entry is all-zero in alpha and that channel is never kept once the ray holds
  // one. Shading (which could light a zero colour), the magnitude path, filters and cut planes
  // (which may drop the first sample) and classify-first (unweighted colours) are left out.
  if (k.mode == BlendMode::Mip && !host.classify_first && !host.shade && !host.need_magnitude &&
      !host.filters.any && host.cut_planes == 0 && first_nonzero)
    return LeapBitmap::Rule::MipRepeat;
  return LeapBitmap::Rule::None;
}

std::string leap_depth_conflict(const DatapathSetup& setup,
                                const std::vector<std::int64_t>& colour_in) {
  const LeapBitmap::Rule rule = leap_rule(setup);
  if (rule == LeapBitmap::Rule::None) return {};  // nothing is left out
  const pipelines::DepthTestConfig& d = setup.depth;
  const pipelines::CompositorConfig& k = setup.comp;
  const bool mip = rule == LeapBitmap::Rule::MipRepeat;
  // MIP: a left-out sample has alpha 0 and extremum 0. A ray holding a sample never takes it;
  // one holding none (its first sample failed the depth test) would, and without leaping it
  // then holds that sample instead of none. With the extremum channel alpha, an opacity-
  // weighted output (colour times alpha) and the accumulators starting empty (no colour_in)
  // and blended with nothing behind (no colour_back), both output 0 and take the same later
  // samples (any of alpha > 0); otherwise the left-out sample's colour can show.
  if (mip && d.testing() && (k.ext != 3 || !k.weighted || setup.depth_layers))
    return fmt::format(
        "depth tests (depth_buffers.d0/d1.test) and blend.mode mip with {}: a ray whose first "
        "sample fails its test holds no sample, so a left-out sample (alpha 0, extremum 0) "
        "could have been its first, and its colour shown",
        k.ext != 3       ? "blend.channel other than a"
        : !k.weighted    ? "blend.opacity_weighted false"
        : setup.depth_in ? "a front colour layer (colour_in)"
                         : "a back colour layer (colour_back)");
  // The termination filter records the first composited sample after which the ray's alpha
  // passes the threshold compare. A left-out sample leaves the alpha as it was, so it can be
  // that sample only when the compare passed before the ray's first composited sample: at the
  // ray's start (MIP without depth tests: that first sample is never left out).
  for (int b = 0; b < 2; ++b) {
    if (d.write[b] != DepthWrite::Termination || k.mode == BlendMode::BackToFront) continue;
    if (mip && !d.testing()) continue;
    const auto passes = [&](std::int64_t a) {
      return static_cast<__int128>(a) * ((std::int64_t{1} << k.ert_bits) - 1) >=
             static_cast<__int128>(k.ert_code) << k.f;
    };
    // With early termination on, a ray that starts at or above the threshold is done before
    // its first sample and records nothing, leaped or not.
    if (k.ert) continue;
    if (passes(0))
      return fmt::format(
          "depth_buffers.d{}.write = termination with early_ray_termination.threshold 0 "
          "(termination off): every ray records its first composited sample, whatever its "
          "alpha, which may be a left-out one",
          b);
    for (std::size_t i = 3; i < colour_in.size(); i += 4)
      if (passes(colour_in[i]))
        return fmt::format(
            "depth_buffers.d{}.write = termination with a front colour layer (colour_in) whose "
            "alpha at pixel {} is at or above early_ray_termination.threshold (termination "
            "off): that ray records its first composited sample, whatever its alpha, which may "
            "be a left-out one",
            b, i / 4);
  }
  return {};
}

void leap_blocks(const std::array<int, 3>& dims, int block, int (&nblocks)[3]) {
  // Cells 0 .. N-2 per axis; block b holds cells [bB, bB + B) and so voxels [bB, bB + B].
  for (int a = 0; a < 3; ++a)
    nblocks[a] = std::max(1, (dims[std::size_t(a)] - 1 + block - 1) / block);
}

LeapBitmap leap_bitmap_of(const std::array<int, 3>& dims, int block, const DatapathSetup& setup,
                          std::vector<std::uint8_t> bits) {
  LeapBitmap m;
  m.block = block;
  m.rule = leap_rule(setup);
  leap_blocks(dims, block, m.nblocks);
  const std::size_t nb =
      std::size_t(m.nblocks[0]) * std::size_t(m.nblocks[1]) * std::size_t(m.nblocks[2]);
  if (bits.size() != nb)
    fail("NoTable",
         "the space-leaping bitmap has {} bits; blocks of {} cells of a {}x{}x{} volume "
         "need {}",
         bits.size(), block, dims[0], dims[1], dims[2], nb);
  for (std::size_t i = 0; i < nb; ++i)
    if (bits[i] > 1)
      fail("BadTableEntry", "space-leaping bitmap byte {} is {} (a bit: 0 or 1)", i, bits[i]);
  m.bits = std::move(bits);
  m.set = std::uint64_t(std::count(m.bits.begin(), m.bits.end(), std::uint8_t{1}));
  return m;
}

LeapBitmap build_leap_bitmap(const Volume& vol, const DatapathSetup& host, int block) {
  if (block < 2 || block > 64 || (block & (block - 1)) != 0)
    fail("BadParam",
         "space_leaping.block = {}: a block edge is a power of two in [2, 64] cells (or off)",
         block);
  const double t0 = process_cpu_seconds();
  LeapBitmap m;
  m.block = block;
  m.rule = leap_rule(host);
  // Over the active sub-volume (the view's volume: its size, its voxels from volume_base).
  const auto& box = host.view.volume_dims;
  const auto& base = host.view.volume_base;
  const int n[3] = {box[0], box[1], box[2]};
  leap_blocks(box, block, m.nblocks);
  const std::size_t nb =
      std::size_t(m.nblocks[0]) * std::size_t(m.nblocks[1]) * std::size_t(m.nblocks[2]);
  if (m.rule == LeapBitmap::Rule::None) {
    m.bits.assign(nb, 1);
    m.set = nb;
    m.host_seconds = process_cpu_seconds() - t0;
    return m;
  }
  // The classified field of every voxel word.
  const std::size_t nwords = std::size_t{1} << vol.word_bits;
  std::vector<std::uint16_t> value_of(nwords);
  for (std::size_t w = 0; w < nwords; ++w)
    value_of[w] = static_cast<std::uint16_t>(host.field(std::uint32_t(w)));
  // Min and max of the field over each block's voxels: per voxel row, per x block, merged into
  // the (one or two, on a shared face) y and z blocks the row belongs to.
  std::vector<std::uint16_t> lo(nb, 0xFFFF), hi(nb, 0);
  auto blocks_of = [&](int v, int a, int out[2]) {
    int k = 0;
    const int b = v / block;
    if (b < m.nblocks[a]) out[k++] = b;
    if (v % block == 0 && b > 0) out[k++] = b - 1;
    return k;
  };
  std::vector<std::uint16_t> rlo(std::size_t(m.nblocks[0])), rhi(rlo.size());
  for (int z = 0; z < n[2]; ++z) {
    int bz[2];
    const int kz = blocks_of(z, 2, bz);
    for (int y = 0; y < n[1]; ++y) {
      int by[2];
      const int ky = blocks_of(y, 1, by);
      const std::uint16_t* row = vol.words.data() + vol.index(base[0], base[1] + y, base[2] + z);
      for (int bx = 0; bx < m.nblocks[0]; ++bx) {
        const int x0 = bx * block, x1 = std::min(x0 + block, n[0] - 1);
        std::uint16_t mn = 0xFFFF, mx = 0;
        for (int x = x0; x <= x1; ++x) {
          const std::uint16_t v = value_of[row[x]];
          mn = std::min(mn, v);
          mx = std::max(mx, v);
        }
        rlo[std::size_t(bx)] = mn;
        rhi[std::size_t(bx)] = mx;
      }
      for (int iz = 0; iz < kz; ++iz)
        for (int iy = 0; iy < ky; ++iy) {
          const std::size_t base =
              (std::size_t(bz[iz]) * std::size_t(m.nblocks[1]) + std::size_t(by[iy])) *
              std::size_t(m.nblocks[0]);
          for (std::size_t bx = 0; bx < rlo.size(); ++bx) {
            lo[base + bx] = std::min(lo[base + bx], rlo[bx]);
            hi[base + bx] = std::max(hi[base + bx], rhi[bx]);
          }
        }
    }
  }
  // Border samples (a cell index -1 or N along x_v or y_v) interpolate the border register's
  // record, made from the border word, with edge voxels (border mode value; in edge mode the
  // edge voxel's own record): the blocks on the volume's faces take its value into their
  // range, so that a border sample is bounded by the edge block its cell is clamped to.
  if (!host.border_edge) {
    const std::uint16_t bv = value_of[std::size_t(host.border_word) & (nwords - 1)];
    for (int bz = 0; bz < m.nblocks[2]; ++bz)
      for (int by = 0; by < m.nblocks[1]; ++by)
        for (int bx = 0; bx < m.nblocks[0]; ++bx) {
          if (bx > 0 && bx + 1 < m.nblocks[0] && by > 0 && by + 1 < m.nblocks[1] && bz > 0 &&
              bz + 1 < m.nblocks[2])
            continue;
          const std::size_t b = (std::size_t(bz) * std::size_t(m.nblocks[1]) + std::size_t(by)) *
                                    std::size_t(m.nblocks[0]) +
                                std::size_t(bx);
          lo[b] = std::min(lo[b], bv);
          hi[b] = std::max(hi[b], bv);
        }
  }
  // Per table entry: whether a sample classified to it may change its ray; prefix counts.
  const pipelines::Classifier& cl = host.classifier;
  const int entries = cl.size();
  const int ext = host.comp.ext;
  std::vector<std::uint32_t> live(std::size_t(entries) + 1, 0);
  for (int i = 0; i < entries; ++i) {
    const pipelines::Rgba& e = cl.entry(i);
    const bool may = m.rule == LeapBitmap::Rule::ZeroAlpha ? e[3] != 0 : (e[3] != 0 || e[ext] != 0);
    live[std::size_t(i) + 1] = live[std::size_t(i)] + (may ? 1 : 0);
  }
  // The table index of a value: classify-first indexes the voxel's field value; interpolate-
  // first the interpolated value (up extra fraction bits). Both are non-decreasing in the
  // value, and an interpolated value lies between the least and largest voxel it comes from.
  const int shift = host.classify_first ? 0 : host.up;
  m.bits.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const int i0 = cl.index(std::int64_t(lo[b]) << shift);
    const int i1 = cl.index(std::int64_t(hi[b]) << shift);
    const bool may = live[std::size_t(i1) + 1] != live[std::size_t(i0)];
    m.bits[b] = may ? 1 : 0;
    m.set += may ? 1 : 0;
  }
  m.host_seconds = process_cpu_seconds() - t0;
  return m;
}

}  // namespace vpsim::sequencer
