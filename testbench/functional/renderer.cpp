// render_functional: the bit-true shear-image renderer (see functional.h).
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <variant>

#include "pipelines/classifier.h"
#include "pipelines/combiner.h"
#include "pipelines/compositor.h"
#include "pipelines/dda.h"
#include "pipelines/depth_test.h"
#include "pipelines/field.h"
#include "pipelines/gradient_correction.h"
#include "pipelines/gradient_magnitude.h"
#include "pipelines/interpolate.h"
#include "pipelines/opacity_correction.h"
#include "pipelines/reflectance_map.h"
#include "sequencer/host/datapath_setup.h"
#include "sim/error.h"
#include "testbench/functional/functional.h"
#include "testbench/golden/golden.h"

namespace vpsim {
namespace {

using namespace pipelines;
using rtl::Rounding;

int64_t to_code(double x, int f) {
  return register_code(x, f);
}

// Columns x in [0, n-1] with lo <= a0 + a1·x <= hi, widened by two samples each side (the
// fixed-point inside test decides). Sequencer control, not datapath: double is fine here.
void footprint(double a0, double a1, double lo, double hi, int n, int& first, int& last) {
  if (a1 == 0.0) {
    if (!(a0 >= lo - 1e-6 && a0 <= hi + 1e-6)) {
      first = 0;
      last = -1;
    }
    return;
  }
  double x0 = (lo - a0) / a1, x1 = (hi - a0) / a1;
  if (x0 > x1) std::swap(x0, x1);
  const double f = std::clamp(std::ceil(x0) - 2.0, -1.0, static_cast<double>(n));
  const double l = std::clamp(std::floor(x1) + 2.0, -1.0, static_cast<double>(n));
  first = std::max(first, static_cast<int>(f));
  last = std::min(last, static_cast<int>(l));
}

// The host's programming of the datapath (sequencer/host/datapath_setup) and the renderer's
// own per-word look-up tables, pure functions of the voxel word that save recomputing them
// per voxel.
struct Datapath : sequencer::DatapathSetup {
  std::vector<uint16_t> value_of;  // internal 16-bit value of each voxel word
  std::vector<Rgba> rgba_of;       // classify-first: classified (weighted) RGBA of each word
  std::vector<std::vector<uint16_t>> leaf_value_of;
  std::vector<uint16_t> grad_value_of;
  // Interpolate-first, one table: bit v set when the table alpha at interpolated value v is 0
  // (a host-side image of classifier.alpha(v) == 0 over every value code; empty when not used).
  std::vector<uint64_t> zero_alpha;
  // Empty-space skipping (docs/functional.md, "Skipping"): the blocks of kBlock³ cells of the
  // volume (unpermuted axes, x fastest; block b of an axis holds cells [b·kBlock,
  // (b+1)·kBlock) and so voxels [b·kBlock, (b+1)·kBlock], clamped to the volume) and per
  // block the bound of what its samples can be: Skip::ZeroAlpha — 0 when every sample in it
  // has classified alpha 0, else 1; Skip::Mip — the largest extremum-channel code a sample
  // in it can have. Empty (Skip::None) when the scene's datapath admits no exact skip.
  enum class Skip { None, ZeroAlpha, Mip };
  Skip skip = Skip::None;
  int nblocks[3] = {0, 0, 0};
  std::vector<int32_t> block_bound;
  // The scene's depth buffers and colour layers (Scene::depth; registers in `depth`).
  const DepthBuffers* buffers = nullptr;
};

constexpr int kBlockShift = 2;  // blocks of 4³ cells
constexpr int kBlock = 1 << kBlockShift;

// Whether a sample of classified alpha 0 leaves the ray exactly as it was: front-to-back or
// back-to-front, opacity-weighted, depth at the first non-zero alpha, no termination
// threshold 0 (which a ray of alpha 0 would reach).
bool zero_alpha_leaves_ray(const CompositorConfig& k) {
  return k.weighted && k.depth_mode == DepthOutput::FirstNonZero &&
         (k.mode == BlendMode::FrontToBack || k.mode == BlendMode::BackToFront) &&
         !(k.ert && k.ert_code == 0);
}

// Per block of kBlock³ cells, the minimum and maximum of value_of over the block's voxels
// (shared faces included), in three separable passes: per z block, the voxel slices' values
// folded into one plane (contiguous rows: the loops vectorise), then its rows per y block,
// then the x blocks of that row.
void block_min_max(const Volume& vol, const std::vector<uint16_t>& value_of, const int nb[3],
                   std::vector<uint16_t>& lo, std::vector<uint16_t>& hi) {
  const int d0 = vol.dims[0], d1 = vol.dims[1], d2 = vol.dims[2];
  auto range = [](int b, int d, int& a, int& e) {
    a = b * kBlock;
    e = std::min(a + kBlock, d - 1);
  };
  const std::size_t plane = static_cast<std::size_t>(d0) * d1;
  const std::size_t layer = static_cast<std::size_t>(nb[1]) * nb[0];
  lo.assign(layer * nb[2], 0xFFFF);
  hi.assign(layer * nb[2], 0);
  std::vector<uint16_t> zl(plane), zh(plane), vals(plane), yl(d0), yh(d0);
  const uint16_t* map = value_of.data();
  // A non-decreasing value_of (a field of the word's top bits, or all of them) maps the
  // words' minimum and maximum to the values': the passes then fold the words themselves
  // and map each block's two results.
  const bool monotonic = std::is_sorted(value_of.begin(), value_of.end());
  for (int bz = 0; bz < nb[2]; ++bz) {
    int za, ze;
    range(bz, d2, za, ze);
    std::fill(zl.begin(), zl.end(), uint16_t{0xFFFF});
    std::fill(zh.begin(), zh.end(), uint16_t{0});
    for (int z = za; z <= ze; ++z) {
      const uint16_t* w = vol.words.data() + static_cast<std::size_t>(z) * plane;
      const uint16_t* v = w;
      if (!monotonic) {
        for (std::size_t i = 0; i < plane; ++i) vals[i] = map[w[i]];
        v = vals.data();
      }
      for (std::size_t i = 0; i < plane; ++i) {
        zl[i] = std::min(zl[i], v[i]);
        zh[i] = std::max(zh[i], v[i]);
      }
    }
    for (int by = 0; by < nb[1]; ++by) {
      int ya, ye;
      range(by, d1, ya, ye);
      std::fill(yl.begin(), yl.end(), uint16_t{0xFFFF});
      std::fill(yh.begin(), yh.end(), uint16_t{0});
      for (int y = ya; y <= ye; ++y) {
        const uint16_t* rl = zl.data() + static_cast<std::size_t>(y) * d0;
        const uint16_t* rh = zh.data() + static_cast<std::size_t>(y) * d0;
        for (int x = 0; x < d0; ++x) {
          yl[x] = std::min(yl[x], rl[x]);
          yh[x] = std::max(yh[x], rh[x]);
        }
      }
      const std::size_t o = (static_cast<std::size_t>(bz) * nb[1] + by) * nb[0];
      for (int bx = 0; bx < nb[0]; ++bx) {
        int xa, xe;
        range(bx, d0, xa, xe);
        uint16_t mn = 0xFFFF, mx = 0;
        for (int x = xa; x <= xe; ++x) {
          mn = std::min(mn, yl[x]);
          mx = std::max(mx, yh[x]);
        }
        lo[o + bx] = monotonic ? map[mn] : mn;  // every block has a voxel: mn, mx are words
        hi[o + bx] = monotonic ? map[mx] : mx;
      }
    }
  }
}

// The per-view bound of every block (Datapath::block_bound) from the blocks' value ranges.
// Exact because every interpolated value lies between the smallest and largest of the voxel
// values it is interpolated from (lerp_code rounds a point between two integers to one of
// the integers between them), and the table index is a non-decreasing function of the value.
void make_block_bounds(Datapath& p, const Scene& s, const DatapathConfig& cfg) {
  const CompositorConfig& k = p.comp;
  const bool one_table = p.leaves == 1 && !p.multi;
  const bool table = one_table && !p.classify_first && !cfg.exact_classification;
  if (zero_alpha_leaves_ray(k) && (table || (one_table && p.classify_first)))
    p.skip = Datapath::Skip::ZeroAlpha;
  // MIP compares the classified extremum channel itself: only without shading (which would
  // count shaded samples) and without magnitude modulation or filters reading gradients.
  else if (k.mode == BlendMode::Mip && table && !p.shade && !p.need_magnitude)
    p.skip = Datapath::Skip::Mip;
  else
    return;
  // The bounds are over the active sub-volume's voxels (a copy of the box's words for the
  // bound passes only; the render reads the stored volume).
  Volume box;
  if (s.active.enabled) {
    const Volume& whole = *s.volume;
    box.dims = s.active_dims();
    box.words.reserve(std::size_t(box.dims[0]) * std::size_t(box.dims[1]) *
                      std::size_t(box.dims[2]));
    for (int z = 0; z < box.dims[2]; ++z)
      for (int y = 0; y < box.dims[1]; ++y) {
        const auto row =
            whole.words.begin() + static_cast<std::ptrdiff_t>(whole.index(
                                      s.active.lo[0], s.active.lo[1] + y, s.active.lo[2] + z));
        box.words.insert(box.words.end(), row, row + box.dims[0]);
      }
  }
  const Volume& vol = s.active.enabled ? box : *s.volume;
  for (int a = 0; a < 3; ++a) p.nblocks[a] = (vol.dims[a] - 1) / kBlock + 1;
  std::vector<uint16_t> lo, hi;
  block_min_max(vol, p.value_of, p.nblocks, lo, hi);
  p.block_bound.resize(lo.size());
  if (p.classify_first) {
    // Values some word of which classifies to alpha > 0; prefix counts over the values.
    std::vector<uint32_t> seen(65537, 0);
    for (std::size_t w = 0; w < p.rgba_of.size(); ++w)
      if (p.rgba_of[w][3] != 0) seen[p.value_of[w] + 1] = 1;
    for (std::size_t v = 1; v < seen.size(); ++v) seen[v] += seen[v - 1];
    for (std::size_t b = 0; b < lo.size(); ++b)
      p.block_bound[b] = lo[b] <= hi[b] && seen[hi[b] + 1] != seen[lo[b]];
    return;
  }
  const Classifier& cl = p.classifier;
  const int n = cl.size();
  auto index = [&](uint16_t v) { return cl.index(static_cast<int64_t>(v) << p.up); };
  if (p.skip == Datapath::Skip::ZeroAlpha) {
    std::vector<int> nonzero(n + 1, 0);  // entries with alpha > 0 before entry i
    for (int i = 0; i < n; ++i) nonzero[i + 1] = nonzero[i] + (cl.entry(i)[3] != 0);
    for (std::size_t b = 0; b < lo.size(); ++b)
      p.block_bound[b] = lo[b] <= hi[b] && nonzero[index(hi[b]) + 1] != nonzero[index(lo[b])];
    return;
  }
  // MIP: the largest extremum-channel entry over the block's index range (sparse table).
  std::vector<std::vector<int32_t>> mx(1, std::vector<int32_t>(n));
  for (int i = 0; i < n; ++i) mx[0][i] = static_cast<int32_t>(cl.entry(i)[k.ext]);
  for (int l = 1; (1 << l) <= n; ++l) {
    mx.emplace_back(n - (1 << l) + 1);
    for (int i = 0; i + (1 << l) <= n; ++i)
      mx[l][i] = std::max(mx[l - 1][i], mx[l - 1][i + (1 << (l - 1))]);
  }
  for (std::size_t b = 0; b < lo.size(); ++b) {
    if (lo[b] > hi[b]) continue;  // no voxel (cannot happen: every block has one)
    const int i0 = index(lo[b]), i1 = index(hi[b]);
    const int l = std::bit_width(static_cast<unsigned>(i1 - i0 + 1)) - 1;
    p.block_bound[b] = std::max(mx[l][i0], mx[l][i1 - (1 << l) + 1]);
  }
}

Datapath make_datapath(const Scene& s, const DatapathConfig& cfg, bool skip_empty) {
  golden::check_scene(s);
  Datapath p;
  static_cast<sequencer::DatapathSetup&>(p) = sequencer::make_datapath_setup(s, cfg);
  const Volume& vol = *s.volume;
  const std::size_t nwords = std::size_t{1} << vol.word_bits;
  auto table_of = [&](const FieldExtractor& fx) {
    std::vector<uint16_t> t(nwords);
    for (std::size_t w = 0; w < nwords; ++w) t[w] = static_cast<uint16_t>(fx(w));
    return t;
  };
  p.value_of = table_of(p.field);
  for (const FieldExtractor& lx : p.leaf_fields) p.leaf_value_of.push_back(table_of(lx));
  p.grad_value_of = table_of(p.grad_field);
  if (!p.classify_first && p.leaves == 1 && !cfg.exact_classification && p.up <= 8) {
    const std::size_t nv = std::size_t{1} << (16 + p.up);
    p.zero_alpha.assign(nv / 64, 0);
    for (std::size_t v = 0; v < nv; ++v)
      if (p.classifier.alpha(static_cast<int64_t>(v)) == 0)
        p.zero_alpha[v >> 6] |= uint64_t{1} << (v & 63);
  }
  if (p.classify_first) {
    p.rgba_of.resize(nwords);
    for (std::size_t w = 0; w < nwords; ++w) {
      Rgba leaf[4];
      for (int l = 0; l < p.leaves; ++l) {
        const Classifier& cl = l == 0 ? p.classifier : p.leaf_classifier[l - 1];
        const uint16_t v = l == 0 ? p.value_of[w] : p.leaf_value_of[l - 1][w];
        if (cfg.exact_classification) {
          const auto e = cl.exact(v);
          for (int k = 0; k < 4; ++k) leaf[l][k] = to_code(e[k], p.cf);
        } else {
          leaf[l] = cl.lookup(v);
        }
      }
      Rgba c = combine_tree(p.cls, leaf, p.leaves, p.cf);
      if (p.cf_weighted)
        for (int k = 0; k < 3; ++k) c[k] = weight_color(c[3], c[k], p.cf);
      p.rgba_of[w] = c;
    }
    // The border record from the same classification (exact_classification included).
    for (int k = 0; k < 4; ++k)
      p.border_record[k] = static_cast<int32_t>(p.rgba_of[p.border_word][k]);
  }
  p.buffers = &s.depth;
  // Depth tests and writes decide per sample (the block skip would step over samples whose
  // test ends their ray): the exact skip is off with them.
  if (skip_empty && !p.depth.testing() && !p.depth.writing()) make_block_bounds(p, s, cfg);
  return p;
}

// NCOL: interpolated colour channels (1: the value, interpolate-first with one field; 4:
// RGBA classify-first, or up to four field values interpolate-first). GRAD: the three
// gradient channels are computed and interpolated (only when the scene needs gradients:
// shading, gradient-magnitude modulation or filter).
template <int NCOL, bool GRAD>
class FunctionalRenderer {
  static constexpr int NC = NCOL + (GRAD ? 3 : 0);

 public:
  FunctionalRenderer(Datapath& p, const Volume& vol, int w)
      : p_(p), vol_(vol), w_(w) {
    const std::size_t n = static_cast<std::size_t>(p.nx) * p.ny * NC;
    for (auto& c : cache_) {
      c.data.resize(n);
      c.key.resize(n / NC);
    }
    bzs_.resize(n);
    bkey_.resize(n / NC);
    skip_zero_alpha_ = zero_alpha_leaves_ray(p.comp);
    ert_ = p.comp.ert;
    depth_on_ = p.depth.testing();
    writing_ = p.depth.writing();
    // A picking write records the first sample leaving A ≥ θ, which a sample of alpha 0 can be
    // (A already at θ): every sample goes through the compositor then.
    if (p.depth.write[0] == DepthWrite::Termination || p.depth.write[1] == DepthWrite::Termination)
      skip_zero_alpha_ = false;
    stop_ = ert_ || depth_on_;
    if (p.skip != Datapath::Skip::None) {
      layer_nx_ = p.nblocks[p.view.axis[0]];
      layer_.resize(static_cast<std::size_t>(layer_nx_) * p.nblocks[p.view.axis[1]]);
      runs_ = !p.crop;  // the crop box is tested per sample
    }
    slice_z_multiplies.assign(std::max(0, p.view.last_slice), 0);
    same_field_ = p.cls.shading_field() == p.cls.field;
    forward_ = p.forward_gradient;
  }

  // The rays of image rows [row0, row1] (rays are independent: a band of rows renders the
  // same whatever the other bands do).
  void render(std::vector<RayAccumulator>& px, std::vector<DepthRecord>& rec, FunctionalStats& st,
              int row0, int row1) {
    const bool btf = p_.comp.mode == BlendMode::BackToFront;
    const int slices = p_.view.last_slice;
    row0_ = row0;
    row1_ = row1;
    px_ = px.data();
    rec_ = rec.data();
    if (stop_) {
      done_.assign(static_cast<std::size_t>(std::max(0, row1 - row0 + 1)) * w_, 0);
      for (std::size_t i = 0; i < done_.size(); ++i)  // rays the front layer terminated
        done_[i] = px[static_cast<std::size_t>(row0) * w_ + i].done ? 1 : 0;
    }
    for (int k = 0; k < slices; ++k) sample_stepper(btf ? slices - 1 - k : k, px, st);
  }

  // The voxelStepper's lerp multiplies per sample slice (0 where no sample of these rows ran
  // it): the chip z-interpolates a slice once for all rays, so bands merge by maximum.
  std::vector<uint64_t> slice_z_multiplies;

 private:
  // Records of one voxel slice (NC channels per voxel), and a compact copy of the channel the
  // zero-alpha test reads (value; classify-first: alpha) so that test touches less memory.
  static constexpr int kKey = NCOL == 1 ? 0 : 3;

  // A rectangle of voxel positions (x_v, y_v inclusive) of a slice: the part of a slice
  // buffer that holds data. Buffers keep the whole slice's layout (index y_v · n_x + x_v) and
  // are filled only over the rectangle the current samples reach (a section's footprint).
  struct Box {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    bool empty() const { return x0 > x1 || y0 > y1; }
    bool contains(const Box& b) const {
      return b.empty() || (!empty() && b.x0 >= x0 && b.x1 <= x1 && b.y0 >= y0 && b.y1 <= y1);
    }
  };
  // The smallest rectangle holding `have` and `want`; f(y, xa, xb) for each row segment of it
  // that `have` does not hold.
  template <class F>
  static Box extend(const Box& have, const Box& want, F&& f) {
    if (have.empty()) {
      for (int y = want.y0; y <= want.y1; ++y) f(y, want.x0, want.x1);
      return want;
    }
    const Box u{std::min(have.x0, want.x0), std::min(have.y0, want.y0), std::max(have.x1, want.x1),
                std::max(have.y1, want.y1)};
    for (int y = u.y0; y <= u.y1; ++y) {
      if (y < have.y0 || y > have.y1) {
        f(y, u.x0, u.x1);
        continue;
      }
      if (u.x0 < have.x0) f(y, u.x0, have.x0 - 1);
      if (have.x1 < u.x1) f(y, have.x1 + 1, u.x1);
    }
    return u;
  }

  struct VoxelSlice {
    int index = -1;
    Box box;
    std::vector<int32_t> data;
    std::vector<int32_t> key;
  };

  // A permuted voxel slice as read from memory: words and field values, x_v fastest.
  struct Plane {
    int index = -1;
    Box box;
    std::vector<uint16_t> word, value;
  };
  const Plane& plane(int zv, const Box& want) {
    Plane& pl = planes_[zv & 3];  // z_v - 1, z_v, z_v + 1 never share a slot
    const bool same = pl.index == zv;
    if (same && pl.box.contains(want)) return pl;
    const std::size_t n = static_cast<std::size_t>(p_.nx) * p_.ny;
    if (pl.word.size() != n) {
      pl.word.resize(n);
      pl.value.resize(n);
    }
    const Box have = same ? pl.box : Box{};
    pl.index = zv;
    const auto& ax = p_.view.axis;
    const std::ptrdiff_t stride[3] = {1, vol_.dims[0],
                                      static_cast<std::ptrdiff_t>(vol_.dims[0]) * vol_.dims[1]};
    const std::ptrdiff_t sx = stride[ax[0]], sy = stride[ax[1]];
    const int uz = p_.view.flip[2] ? p_.nz - 1 - zv : zv;
    // The active sub-volume's voxel (0, 0, 0) is the stored volume's volume_base.
    const auto& vb = p_.view.volume_base;
    const uint16_t* words = vol_.words.data() + vb[0] * stride[0] + vb[1] * stride[1] +
                            vb[2] * stride[2] + uz * stride[ax[2]];
    const uint16_t* val = p_.grad_value_of.data();
    const int nx = p_.nx;
    pl.box = extend(have, want, [&](int yv, int xa, int xb) {
      const uint16_t* w = words + yv * sy + xa * sx;
      std::size_t o = static_cast<std::size_t>(yv) * nx + xa;
      for (int xv = xa; xv <= xb; ++xv, ++o, w += sx) {
        pl.word[o] = *w;
        pl.value[o] = val[*w];
      }
    });
    return pl;
  }

  // The voxelStepper's per-voxel records of permuted voxel slice zv: field value (or
  // classified RGBA) and the three central differences, unpermuted axes; value and differences
  // carry interp_extra_frac fraction bits (appended zeros), so a z lerp needs no shift.
  // Built over `want` (and kept over what was built before in this section).
  const VoxelSlice& voxel_slice(int zv, int keep, const Box& want) {
    VoxelSlice* slot = nullptr;
    for (auto& c : cache_)
      if (c.index == zv) slot = &c;
    if (slot && slot->box.contains(want)) return *slot;
    VoxelSlice& c = slot ? *slot : (cache_[0].index == keep ? cache_[1] : cache_[0]);
    const Box have = slot ? c.box : Box{};
    c.index = zv;
    const auto& ax = p_.view.axis;
    const bool flip = p_.view.flip[2];
    const int nx = p_.nx, ny = p_.ny, up = p_.up;
    // The planes over the new rectangle and its neighbours.
    const Box grown{std::min(have.empty() ? want.x0 : have.x0, want.x0),
                    std::min(have.empty() ? want.y0 : have.y0, want.y0),
                    std::max(have.empty() ? want.x1 : have.x1, want.x1),
                    std::max(have.empty() ? want.y1 : have.y1, want.y1)};
    const Box margin{std::max(0, grown.x0 - 1), std::max(0, grown.y0 - 1),
                     std::min(nx - 1, grown.x1 + 1), std::min(ny - 1, grown.y1 + 1)};
    // Unpermuted neighbours along z_v's axis: u + 1 is z_v - 1 when the axis is flipped.
    const int zu = flip ? zv - 1 : zv + 1, zd = flip ? zv + 1 : zv - 1;
    const Plane& pc = plane(zv, margin);
    const Plane& pu = GRAD ? plane(zu >= 0 && zu < p_.nz ? zu : zv, margin) : pc;
    const Plane& pd = GRAD ? plane(zd >= 0 && zd < p_.nz ? zd : zv, margin) : pc;
    const int a0 = ax[0], a1 = ax[1], a2 = ax[2];
    const bool fw = forward_;
    const int back = fw ? 0 : 1;
    auto build = [&](int yv, int xa, int xb) {
      const std::size_t row = static_cast<std::size_t>(yv) * nx;
      const uint16_t* v = pc.value.data() + row;
      const uint16_t* vyu = v + (yv + 1 < ny ? nx : 0);
      // The "down" neighbours: u - 1 for central differences, u itself for forward ones.
      const uint16_t* vyd = fw ? v : v - (yv > 0 ? nx : 0);
      const uint16_t* vzu = pu.value.data() + row;
      const uint16_t* vzd = (fw ? pc : pd).value.data() + row;
      int32_t* out = c.data.data() + (row + xa) * NC;
      int32_t* key = c.key.data() + row;
      for (int xv = xa; xv <= xb; ++xv, out += NC) {
        int32_t d[3] = {0, 0, 0};
        if constexpr (GRAD) {
          const int xu = xv + 1 < nx ? xv + 1 : xv, xd = xv >= back ? xv - back : xv;
          d[a0] = central_difference(v[xu], v[xd]);
          d[a1] = central_difference(vyu[xv], vyd[xv]);
          d[a2] = central_difference(vzu[xv], vzd[xv]);
        }
        if constexpr (NCOL == 4) {
          const uint16_t word = pc.word[row + xv];
          if (p_.multi) {
            out[0] = static_cast<int32_t>(p_.value_of[word]) << up;
            for (int l = 1; l < 4; ++l)
              out[l] =
                  l < p_.leaves ? static_cast<int32_t>(p_.leaf_value_of[l - 1][word]) << up : 0;
          } else {
            const Rgba& c4 = p_.rgba_of[word];
            for (int k = 0; k < 4; ++k) out[k] = static_cast<int32_t>(c4[k]);
          }
        } else {
          const int32_t value = same_field_ ? v[xv] : p_.value_of[pc.word[row + xv]];
          out[0] = value << up;
        }
        if constexpr (GRAD)
          for (int a = 0; a < 3; ++a) out[NCOL + a] = d[a] << up;
        key[xv] = out[kKey];
      }
    };
    if (p_.skip == Datapath::Skip::ZeroAlpha && have.empty()) {
      // Only the records computed samples read: voxel slice zv is the lower voxel of cell
      // zv and the upper one of cell zv - 1, so the voxels those slices need (the rest of
      // the buffer is never read; the box stands for the whole slice's needs).
      layer_of(zv, vs_layer_);
      mark_needed(vs_layer_, vs_need_, false);
      if (zv > 0) {
        layer_of(zv - 1, vs_layer_);
        mark_needed(vs_layer_, vs_need_, true);
      }
      for (int y = want.y0; y <= want.y1; ++y) needed_runs(vs_need_, y, build);
      c.box = want;
    } else {
      c.box = extend(have, want, build);
    }
    return c;
  }

  // The rectangle of voxel positions the samples of the current slice can reach: the whole
  // slice.
  Box slice_box() const { return Box{0, 0, p_.nx - 1, p_.ny - 1}; }

  // voxelStepper: slice buffer of z-interpolated records at z_v (code, pf fraction bits).
  void voxel_stepper(int64_t zv) {
    const CellWeight cz = cell_weight(
        std::clamp<int64_t>(zv, 0, static_cast<int64_t>(p_.nz - 1) << p_.pf), p_.pf, p_.wb, p_.nz);
    const Box box = slice_box();
    const VoxelSlice& v0 = voxel_slice(cz.i0, cz.i1, box);
    const VoxelSlice& v1 = voxel_slice(cz.i1, cz.i0, box);
    const int wb = p_.wb, nx = p_.nx;
    if (cz.w == 0) {  // the slice lies on a voxel slice: its records as they are
      slice_ = v0.data.data();
      key_ = v0.key.data();
      return;
    }
    auto lerp_run = [&](int y, int xa, int xb) {
      const std::size_t first = static_cast<std::size_t>(y) * nx + xa;
      const int32_t *s0 = v0.data.data() + first * NC, *s1 = v1.data.data() + first * NC;
      int32_t* o = bzs_.data() + first * NC;
      int32_t* key = bkey_.data() + first;
      for (int x = xa; x <= xb; ++x, s0 += NC, s1 += NC, o += NC) {
        for (int k = 0; k < NC; ++k) o[k] = static_cast<int32_t>(lerp_code(s0[k], s1[k], cz.w, wb));
        *key++ = o[kKey];
      }
    };
    // With zero-alpha skipping only the voxels a computed sample can read (needed_runs).
    const bool all = p_.skip != Datapath::Skip::ZeroAlpha;
    if (!all) mark_needed(layer_, need_, false);
    for (int y = box.y0; y <= box.y1; ++y) {
      if (all)
        lerp_run(y, box.x0, box.x1);
      else
        needed_runs(need_, y, lerp_run);
    }
    slice_ = bzs_.data();
    key_ = bkey_.data();
  }

  // The voxelStepper's multiplies of the current slice, counted at its first live sample
  // (whether or not the renderer needs the slice buffer: the chip interpolates the whole
  // slice).
  void count_slice(FunctionalStats& st) {
    counted_ = true;
    const CellWeight cz =
        cell_weight(std::clamp<int64_t>(cur_zv_, 0, p_.zmax), p_.pf, p_.wb, p_.nz);
    if (cz.w == 0) return;
    const Box box = slice_box();
    const uint64_t mults = static_cast<uint64_t>(box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) * NC;
    st.z_multiplies += mults;
    slice_z_multiplies[cur_zs_] = mults;
  }

  // The gradient path of one sample, computed once when first needed: correction, block
  // normalisation and (for modulation and the filter) the relative magnitude.
  struct GradientPath {
    std::array<int32_t, 3> n{};
    int shift = 0;
    bool nonzero = false;
    int64_t u = 0;
    bool done = false;
  };
  void gradient_path(const int32_t* d, GradientPath& gp, FunctionalStats& st) {
    if (gp.done) return;
    gp.done = true;
    st.gradient_multiplies += p_.gcorr.multiplies();
    gp.nonzero = block_normalise(p_.gcorr.apply(d), gp.n, &gp.shift);
    if (p_.need_magnitude && gp.nonzero) gp.u = p_.gmu.relative_magnitude(gp.n, gp.shift);
  }

  // Whether the cut planes keep the current sample (weight > 0): a sample of weight 0 is
  // dropped and not counted as a shaded zero-gradient sample.
  bool cut_kept() const { return p_.cut_planes == 0 || cut_w_ != 0; }

  void shade(Rgba& c, const int32_t* d, GradientPath& gp, int64_t fe, int64_t fd, int64_t fs,
             FunctionalStats& st) {
    ++st.shaded;
    if (p_.cfg.exact_shading) {
      const dvec3 g = p_.g_double * dvec3(d[0], d[1], d[2]);
      const double n2 = glm::dot(g, g);
      double sd = 0.0, ss = 0.0;
      if (n2 > 0.0) {
        p_.phong.sums(g / std::sqrt(n2), sd, ss);
      } else if (c[3] > 0 && cut_kept() && lit_by_direction(p_.material, fd, fs)) {
        ++st.shaded_zero_gradient;
      }
      const double u = std::ldexp(1.0, -GradientMagnitudeUnit::kFactorFrac);
      const double kd = p_.phong.emissive * fe * u + p_.phong.diffuse * fd * u * sd;
      const double ks = p_.phong.specular * fs * u * ss;
      const double one = std::ldexp(1.0, p_.cf);
      for (int k = 0; k < 3; ++k) {
        const double v = c[k] * kd + ks * p_.spec_color[k];
        c[k] = static_cast<int64_t>(std::nearbyint(std::clamp(v, 0.0, one)));
      }
      return;
    }
    gradient_path(d, gp, st);
    if (!gp.nonzero && c[3] > 0 && cut_kept() && lit_by_direction(p_.material, fd, fs))
      ++st.shaded_zero_gradient;
    const Reflectance sums = gp.nonzero ? p_.rmap.lookup(gp.n) : Reflectance{};
    const Reflectance r = apply_material(sums, p_.material, fe, fd, fs, p_.cfg.rmap_frac,
                                         GradientMagnitudeUnit::kFactorFrac);
    for (int k = 0; k < 3; ++k)
      c[k] = shade_channel(c[k], p_.spec_color[k], r, p_.cf, p_.cfg.rmap_frac);
  }

  bool filters_pass(int64_t a, int64_t u, const RayAccumulator& px, const int32_t* d) const {
    const sequencer::FilterRegisters& f = p_.filters;
    return p_.face_passes(d) &&
           (!f.gm || (u >= f.gm_lo && u <= f.gm_hi)) &&
           (!f.alpha || (a >= f.alpha_lo && a <= f.alpha_hi)) &&
           (!f.acc || (px.c[3] >= f.acc_lo && px.c[3] <= f.acc_hi));
  }

  Rgba classify_leaf(const Classifier& cl, int32_t v) const {
    if (!p_.cfg.exact_classification) return cl.lookup(v);
    const auto e = cl.exact(std::ldexp(static_cast<double>(v), -p_.up));
    Rgba c;
    for (int k = 0; k < 4; ++k) c[k] = to_code(e[k], p_.cf);
    return c;
  }
  Rgba classify(int32_t v) const { return classify_leaf(p_.classifier, v); }
  // Interpolate-first with several fields: each leaf's table at its value, then the tree.
  Rgba classify_multi(const int32_t* v) const {
    Rgba leaf[4];
    leaf[0] = classify(v[0]);
    for (int l = 1; l < p_.leaves; ++l) leaf[l] = classify_leaf(p_.leaf_classifier[l - 1], v[l]);
    return combine_tree(p_.cls, leaf, p_.leaves, p_.cf);
  }

  // One interpolated sample through classification, correction, illumination, compositing.
  bool process(RayAccumulator& px, const int32_t* s, int64_t depth, FunctionalStats& st) {
    Rgba c;
    // The gradient channels (read only by the shading and magnitude paths, which exist only
    // when GRAD).
    const int32_t* d = GRAD ? s + NCOL : nullptr;
    if constexpr (NCOL == 4) {
      if (p_.multi) {
        c = classify_multi(s);
      } else {
        c = {s[0], s[1], s[2], s[3]};
        if (p_.cf_weighted)
          for (int k = 0; k < 3; ++k) c[k] = unweight_color(s[k], s[3], p_.cf);
      }
    } else {
      c = classify(s[0]);
    }
    // Gradient-magnitude modulation of the opacity (and the factors of the shading terms).
    GradientPath gp;
    constexpr int64_t kOne = int64_t{1} << GradientMagnitudeUnit::kFactorFrac;
    int64_t fe = kOne, fd = kOne, fs = kOne;
    if (p_.need_magnitude) {
      gradient_path(d, gp, st);
      const GradientModulation& gm = p_.gm;
      const int64_t f = gm.any() ? p_.gmu.factor(gp.u) : kOne;
      if (gm.opacity) c[3] = round_shift_half_even(c[3] * f, GradientMagnitudeUnit::kFactorFrac);
      if (gm.emissive) fe = f;
      if (gm.diffuse) fd = f;
      if (gm.specular) fs = f;
    }
    const bool filtered = p_.filters.any;
    switch (p_.comp.mode) {
      case BlendMode::FrontToBack:
      case BlendMode::BackToFront: {
        if (p_.correct) c[3] = p_.cfg.exact_opacity ? p_.opacity.exact(c[3]) : p_.opacity(c[3]);
        if (filtered && !filters_pass(c[3], gp.u, px, d)) return false;
        if (p_.shade && (c[3] > 0 || !p_.comp.weighted)) shade(c, d, gp, fe, fd, fs, st);
        break;
      }
      case BlendMode::Mip:
      case BlendMode::MinIp:
        if (filtered && !filters_pass(c[3], gp.u, px, d)) return false;
        if (p_.shade) shade(c, d, gp, fe, fd, fs, st);
        break;
      case BlendMode::SumAndCount:
      case BlendMode::None:
        if (filtered && !filters_pass(c[3], gp.u, px, d)) return false;
        break;
      case BlendMode::Replace:
        if (filtered && !filters_pass(c[3], gp.u, px, d)) return false;
        if (p_.shade) shade(c, d, gp, fe, fd, fs, st);
        break;
    }
    if (p_.cut_planes > 0) {  // the cut planes' weight of this sample (sample_at)
      if (cut_w_ == 0) return false;
      apply_cut(c, cut_w_, p_.comp.weighted, p_.cf);
    }
    const bool end = composite(px, c, depth, p_.comp);
    if (writing_)
      depth_record(rec_[&px - px_], static_cast<uint32_t>(depth_code(depth, p_.comp)), c[3],
                   px.c[3], p_.comp.mode == BlendMode::BackToFront, p_.comp.ert_code,
                   p_.comp.ert_bits, p_.cf);
    return end;
  }

  // A ray that sample_at ended: by its depth test (trow 2) or by termination (trow 1).
  void end_ray(uint8_t* t, FunctionalStats& st) {
    if (depth_stopped_) {
      depth_stopped_ = false;
      ++st.rays_stopped_depth;
      *t = 2;
      return;
    }
    ++st.rays_terminated;
    if (ert_) *t = 1;
  }

  // sampleStepper for slice z_s.
  void sample_stepper(int zs, std::vector<RayAccumulator>& px, FunctionalStats& st) {
    const ViewSetup& v = p_.view;
    const int64_t zv = p_.oz + zs * p_.dzz;
    const double zvd = v.origin_zv + v.dzv_zs * zs;
    // Footprint rows (control, double): the slice rectangle mapped to sample space.
    const dmat4& r = v.resample;
    double ylo = std::numeric_limits<double>::infinity(), yhi = -ylo;
    for (int c = 0; c < 4; ++c) {  // the slice rectangle with its one-voxel border
      const double xv = (c & 1) ? p_.nx : -1, yv = (c & 2) ? p_.ny : -1;
      const double ys = r[0][1] * xv + r[1][1] * yv + r[2][1] * zvd + r[3][1];
      ylo = std::min(ylo, ys);
      yhi = std::max(yhi, ys);
    }
    const int y_first = std::max(row0_, static_cast<int>(std::ceil(ylo)) - 2);
    const int y_last = std::min(row1_, static_cast<int>(std::floor(yhi)) + 2);
    if (y_first > y_last) return;

    begin_slice(zs);
    const int pf = p_.pf, nx = p_.nx, ny = p_.ny;
    const int64_t xslice = p_.ox + zs * p_.dxz, yslice = p_.oy + zs * p_.dyz;
    const int64_t dslice = p_.d0 + zs * p_.dDz;
    for (int ys = y_first; ys <= y_last; ++ys) {
      const int64_t xrow = xslice + ys * p_.dxy, yrow = yslice + ys * p_.dyy;
      const int64_t drow = dslice + ys * p_.dDy;
      int first = 0, last = w_ - 1;
      const double sc = std::ldexp(1.0, -pf);
      footprint(xrow * sc, p_.dxx * sc, -1.0, nx, w_, first, last);
      footprint(yrow * sc, p_.dyx * sc, -1.0, ny, w_, first, last);
      if (first > last) continue;
      int64_t xv = xrow + first * p_.dxx, yv = yrow + first * p_.dyx;
      int64_t d = drow + first * p_.dDx;
      RayAccumulator* prow = px.data() + static_cast<std::size_t>(ys) * w_;
      uint8_t* trow = stop_ ? done_.data() + static_cast<std::size_t>(ys - row0_) * w_ : nullptr;
      for (int xs = first; xs <= last; ++xs, xv += p_.dxx, yv += p_.dyx, d += p_.dDx) {
        if (runs_) {
          // A run of samples in one skippable block: each one's counters and, for MIP, its
          // ray's test, without its cell weights.
          const int n = empty_run(xv, yv, last - xs + 1);
          if (n > 0 && p_.skip == Datapath::Skip::ZeroAlpha) {
            // Every sample of the run is skippable whatever its ray holds: only the counters,
            // from the compact termination flags (the accumulators are not touched).
            int ended = 0;
            if (stop_)
              for (int k = 0; k < n; ++k) ended += trow[xs + k] != 0;
            st.samples_skipped_ert += static_cast<uint64_t>(ended);
            st.samples += static_cast<uint64_t>(n - ended);
            st.samples_skipped_empty += static_cast<uint64_t>(n - ended);
            if (n > ended && !counted_) count_slice(st);
          } else {
            for (int k = 0; k < n; ++k) {
              RayAccumulator& pix = prow[xs + k];
              if (stop_ && trow[xs + k]) {
                ++st.samples_skipped_ert;
                continue;
              }
              if (!counted_) count_slice(st);
              if (skippable(pix, run_bound_)) {
                ++st.samples;
                ++st.samples_skipped_empty;
              } else if (sample_at(pix, xv + k * p_.dxx, yv + k * p_.dyx, d + k * p_.dDx, st)) {
                end_ray(stop_ ? trow + xs + k : &scratch_, st);
              }
            }
          }
          if (n > 0) {
            xs += n - 1;
            xv += (n - 1) * p_.dxx;
            yv += (n - 1) * p_.dyx;
            d += (n - 1) * p_.dDx;
            continue;
          }
        }
        if (xv < p_.xlo || xv > p_.xhi || yv < p_.ylo || yv > p_.yhi) continue;
        if (p_.crop && !p_.inside_crop(xv, yv, zv)) continue;
        if (stop_ && trow[xs]) {
          if (trow[xs] == 2)
            ++st.samples_skipped_depth;
          else
            ++st.samples_skipped_ert;
          continue;
        }
        if (!counted_) count_slice(st);
        if (sample_at(prow[xs], xv, yv, d, st)) end_ray(stop_ ? trow + xs : &scratch_, st);
      }
    }
  }

  // The number of samples from (x_v, y_v) on (at most `left`) whose cells all lie in the
  // sample's block, when that block's bound may let them skip (run_bound_: its bound); 0
  // otherwise (a border sample, a block that is computed, or a sample within the rounding
  // margin of its block's edge). A sample at position p (pf fraction bits) has cell index
  // floor(round(p / 2^(pf-wb)) / 2^wb): for lo ≤ p < hi with lo = a·2^pf and
  // hi = (a + kBlock)·2^pf − 2^(pf−wb) it is in [a, a + kBlock − 1], and for p ≤ (N−1)·2^pf
  // the cell reaches no border voxel.
  int empty_run(int64_t xv, int64_t yv, int left) {
    const int pf = p_.pf;
    const int64_t margin = p_.pf > p_.wb ? int64_t{1} << (pf - p_.wb) : 0;
    int64_t lo[2], hi[2];
    const int64_t pos[2] = {xv, yv}, step[2] = {p_.dxx, p_.dyx};
    const int n[2] = {p_.nx, p_.ny};
    int bc[2];
    for (int a = 0; a < 2; ++a) {
      if (pos[a] < 0) return 0;
      const int b = static_cast<int>(pos[a] >> (pf + kBlockShift));
      bc[a] = b;
      lo[a] = static_cast<int64_t>(b) << (pf + kBlockShift);
      hi[a] = std::min((static_cast<int64_t>(b + 1) << (pf + kBlockShift)) - margin,
                       (static_cast<int64_t>(n[a] - 1) << pf) + 1);
      if (pos[a] >= hi[a]) return 0;
    }
    run_bound_ = layer_[static_cast<std::size_t>(bc[1]) * layer_nx_ + bc[0]];
    if (p_.skip == Datapath::Skip::ZeroAlpha && run_bound_ != 0) return 0;
    // The samples k = 0, 1, ... while both positions stay in [lo, hi): a block spans a few
    // samples, so stepping is cheaper than the two 64-bit divisions that give the count.
    int count = 1;
    for (int64_t x = pos[0] + step[0], y = pos[1] + step[1];
         count < left && x >= lo[0] && x < hi[0] && y >= lo[1] && y < hi[1];
         x += step[0], y += step[1])
      ++count;
    return count;
  }

  // Whether a sample in a block of bound b changes nothing on ray `pix`: alpha 0 where that
  // leaves the ray as it is; MIP: the ray holds a sample (the first is kept whatever it is)
  // whose extremum channel no sample of the block can exceed.
  bool skippable(const RayAccumulator& pix, int32_t b) const {
    return p_.skip == Datapath::Skip::ZeroAlpha ? b == 0
                                                : pix.have_sample && b <= pix.c[p_.comp.ext];
  }

  // ---- Per-slice and per-sample steps --------------------------------------------------
  // The slice z_s whose samples follow (the voxelStepper runs at its first sample).
  void begin_slice(int zs) {
    if (zs == cur_zs_) return;
    cur_zs_ = zs;
    cur_zv_ = p_.oz + zs * p_.dzz;
    built_ = false;
    counted_ = false;
    if (p_.skip != Datapath::Skip::None) block_layer();
  }

  // The bounds of the blocks the current slice's cells lie in, x_v blocks fastest: the cell
  // k along z_v is unpermuted cell k, or N_z - 2 - k on a flipped axis (voxels N_z - 1 - k
  // and N_z - 2 - k; at least 0, for the last voxel with weight 0).
  void block_layer() {
    layer_of(cell_weight(std::clamp<int64_t>(cur_zv_, 0, p_.zmax), p_.pf, p_.wb, p_.nz).i0, layer_);
  }
  void layer_of(int k, std::vector<int32_t>& layer) const {
    const int uz = p_.view.flip[2] ? std::max(0, p_.nz - 2 - k) : k;
    const auto& ax = p_.view.axis;
    const int* nb = p_.nblocks;
    std::size_t stride[3] = {1, static_cast<std::size_t>(nb[0]),
                             static_cast<std::size_t>(nb[0]) * nb[1]};
    const int32_t* base = p_.block_bound.data() + (uz >> kBlockShift) * stride[ax[2]];
    const int ny = nb[ax[1]];
    layer.resize(static_cast<std::size_t>(ny) * layer_nx_);
    for (int by = 0; by < ny; ++by)
      for (int bx = 0; bx < layer_nx_; ++bx)
        layer[static_cast<std::size_t>(by) * layer_nx_ + bx] =
            base[by * stride[ax[1]] + bx * stride[ax[0]]];
  }

  // need[y · layer_nx_ + bx]: whether voxel row y of x block bx is read by a computed sample
  // of a slice with block bounds `layer` (or, with `accumulate`, of any slice marked so far):
  // voxel row y belongs to block row y >> kBlockShift, and to the one before when y is a
  // multiple of kBlock (the shared face).
  void mark_needed(const std::vector<int32_t>& layer, std::vector<uint8_t>& need,
                   bool accumulate) const {
    const int ny = p_.ny;
    need.resize(static_cast<std::size_t>(ny) * layer_nx_);
    if (!accumulate) std::fill(need.begin(), need.end(), 0);
    for (int y = 0; y < ny; ++y) {
      const int32_t* r0 = layer.data() + static_cast<std::size_t>(y >> kBlockShift) * layer_nx_;
      const int32_t* r1 = (y & (kBlock - 1)) == 0 && y > 0 ? r0 - layer_nx_ : r0;
      uint8_t* n = need.data() + static_cast<std::size_t>(y) * layer_nx_;
      for (int bx = 0; bx < layer_nx_; ++bx) n[bx] |= r0[bx] != 0 || r1[bx] != 0;
    }
  }

  // f(y, xa, xb) for the runs of voxels [xa, xb] of row y that `need` marks, and the slice's
  // edge rows and columns (read by border samples, which are not block-tested).
  template <class F>
  void needed_runs(const std::vector<uint8_t>& need, int y, F&& f) const {
    const int nx = p_.nx;
    if (y == 0 || y == p_.ny - 1) {
      f(y, 0, nx - 1);
      return;
    }
    f(y, 0, 0);
    const uint8_t* n = need.data() + static_cast<std::size_t>(y) * layer_nx_;
    int run0 = 1, run1 = 0;  // pending run [run0, run1]
    for (int bx = 0; bx < layer_nx_; ++bx) {
      if (!n[bx]) continue;
      const int xa = bx << kBlockShift, xb = std::min(xa + kBlock, nx - 1);
      if (xa > run1 + 1) {
        if (run0 <= run1) f(y, run0, run1);
        run0 = std::max(xa, 1);
      }
      run1 = xb;
    }
    if (run0 <= run1) f(y, run0, run1);
    if (run1 < nx - 1) f(y, nx - 1, nx - 1);
  }

  // One inside sample of a live ray at fixed-point position (x_v, y_v) and depth d of the
  // current slice: interpolation and the per-sample pipeline. True when the ray terminates.
  [[gnu::always_inline]] bool sample_at(RayAccumulator& pix, int64_t xv, int64_t yv, int64_t d,
                                        FunctionalStats& st) {
    const int pf = p_.pf, wb = p_.wb, nx = p_.nx, ny = p_.ny;
    int32_t s[NC];
    if (!built_) {
      voxel_stepper(cur_zv_);
      built_ = true;
    }
    CellWeight cx = cell_weight(xv, pf, wb, nx);
    CellWeight cy = cell_weight(yv, pf, wb, ny);
    // A cell index -1 or N (a border sample) reads the border record, or with border mode
    // edge the nearest edge voxel's record (DatapathSetup::border_record).
    const bool border = outside(cx, nx) || outside(cy, ny);
    if (border && p_.border_edge) {
      clamp_to_edge(cx, nx);
      clamp_to_edge(cy, ny);
    }
    const bool value_border = border && !p_.border_edge;
    auto at = [&](int i, int j) -> const int32_t* {
      if (value_border && (i < 0 || i >= nx || j < 0 || j >= ny)) return p_.border_record;
      return &slice_[(static_cast<std::size_t>(j) * nx + i) * NC];
    };
    const int32_t* b00 = at(cx.i0, cy.i0);
    const int32_t* b01 = at(cx.i1, cy.i0);
    const int32_t* b10 = at(cx.i0, cy.i1);
    const int32_t* b11 = at(cx.i1, cy.i1);
    auto channel = [&](int k) {
      return static_cast<int32_t>(lerp_code(lerp_code(b00[k], b01[k], cx.w, wb),
                                            lerp_code(b10[k], b11[k], cx.w, wb), cy.w, wb));
    };
    // The key channel from its compact copy (the same numbers as channel(kKey)); the border
    // record has none, so a border sample reads the channel itself.
    auto key = [&]() {
      if (value_border) return channel(kKey);
      const std::size_t r0 = static_cast<std::size_t>(cy.i0) * nx;
      const std::size_t r1 = static_cast<std::size_t>(cy.i1) * nx;
      return static_cast<int32_t>(lerp_code(lerp_code(key_[r0 + cx.i0], key_[r0 + cx.i1], cx.w, wb),
                                            lerp_code(key_[r1 + cx.i0], key_[r1 + cx.i1], cx.w, wb),
                                            cy.w, wb));
    };
    ++st.samples;
    if (depth_on_) {
      const std::size_t i = static_cast<std::size_t>(&pix - px_);
      const DepthVerdict v =
          depth_verdict(p_.depth, static_cast<uint32_t>(depth_code(d, p_.comp)),
                        p_.buffers->buffer[0].at(i), p_.buffers->buffer[1].at(i));
      if (v != DepthVerdict::Pass) {
        ++st.samples_failed_depth;
        depth_stopped_ = v == DepthVerdict::Stop;
        return depth_stopped_;
      }
    }
    if (p_.cut_planes > 0) cut_w_ = p_.cut_weight(xv, yv, cur_zv_);
    // A sample in a block whose bound proves it changes nothing: nothing to interpolate.
    if (p_.skip != Datapath::Skip::None && !border) {
      const int32_t b = layer_[static_cast<std::size_t>(cy.i0 >> kBlockShift) * layer_nx_ +
                               (cx.i0 >> kBlockShift)];
      if (skippable(pix, b)) {
        ++st.samples_skipped_empty;
        return false;
      }
    }
    // A sample whose alpha is 0 leaves the ray unchanged in these blend modes (the stages
    // are pure functions): its remaining channels are not needed.
    if (skip_zero_alpha_) {
      if constexpr (NCOL == 4) {
        if (p_.multi) {
          int32_t v[4] = {0, 0, 0, 0};
          for (int l = 0; l < p_.leaves; ++l) v[l] = channel(l);
          if (classify_multi(v)[3] == 0) return false;
        } else if (key() == 0) {
          return false;
        }
      } else {
        const int32_t v = key();
        if (!p_.zero_alpha.empty()) {
          if ((p_.zero_alpha[static_cast<uint32_t>(v) >> 6] >> (v & 63)) & 1) return false;
        } else if ((p_.cfg.exact_classification ? classify(v)[3] : p_.classifier.alpha(v)) == 0)
          return false;
        if constexpr (NC == 1) {  // the key channel is the only one: already interpolated
          s[0] = v;
          ++st.samples_computed;
          return process(pix, s, d, st);
        }
      }
    }
    for (int k = 0; k < NC; ++k) s[k] = channel(k);
    ++st.samples_computed;
    return process(pix, s, d, st);
  }

 private:
  Datapath& p_;  // the units count their table reads: one copy per renderer
  const Volume& vol_;
  int w_;
  bool skip_zero_alpha_ = false;
  bool ert_ = false;
  bool depth_on_ = false;         // the depth unit can fail samples (DepthTestConfig::testing)
  bool writing_ = false;          // a depth buffer is written
  bool stop_ = false;             // rays can end early (termination or the depth stop rule)
  bool depth_stopped_ = false;    // the last sample_at that ended its ray did so by its depth
  uint8_t scratch_ = 0;           // end_ray's flag when rays keep no flags
  RayAccumulator* px_ = nullptr;  // the frame's rays (a sample's pixel: &pix - px_)
  DepthRecord* rec_ = nullptr;    // their write-filter records
  int row0_ = 0, row1_ = -1;    // the image rows this renderer draws
  // Per ray of those rows, whether it has terminated (RayAccumulator::done, kept apart so the
  // samples a ray skips read one byte, not its accumulator's cache line).
  std::vector<uint8_t> done_;
  std::vector<int32_t> layer_;  // block bounds of the current slice's block layer
  std::vector<uint8_t> need_;   // its voxels computed samples read (mark_needed)
  std::vector<int32_t> vs_layer_;
  std::vector<uint8_t> vs_need_;  // the same for a voxel slice's two cells
  int layer_nx_ = 0;
  int64_t cut_w_ = 0;  // the current sample's cut-plane weight (color_frac bits)
  bool runs_ = false;  // skippable blocks are crossed a run of samples at a time
  int32_t run_bound_ = 0;
  bool counted_ = false;
  int cur_zs_ = -1;
  int64_t cur_zv_ = 0;
  bool built_ = false;
  bool same_field_ = true;
  bool forward_ = false;  // GradientFilter::ForwardDifference  // gradient from the classified
                          // field (plane values reusable)
  VoxelSlice cache_[2];
  Plane planes_[4];
  std::vector<int32_t> bzs_;
  const int32_t* slice_ = nullptr;  // the z-interpolated slice (bzs_ or a voxel slice)
  std::vector<int32_t> bkey_;
  const int32_t* key_ = nullptr;  // its key channel
};

uint64_t fnv1a(const std::vector<uint64_t>& v) {
  uint64_t h = 1469598103934665603ull;
  for (uint64_t x : v)
    for (int b = 0; b < 8; ++b) {
      h ^= (x >> (8 * b)) & 0xFF;
      h *= 1099511628211ull;
    }
  return h;
}

}  // namespace

FunctionalResult result_from_codes(std::vector<uint64_t> codes, const Scene& scene,
                                   const DatapathConfig& config) {
  return result_from_codes(std::move(codes), scene.camera.width, scene.camera.height,
                           scene.blend.mode == BlendMode::SumAndCount, config);
}

FunctionalResult result_from_codes(std::vector<uint64_t> codes, int w, int h, bool sum,
                                   const DatapathConfig& config) {
  FunctionalResult res;
  Image& img = res.image;
  img = Image(w, h);
  const double full = static_cast<double>((int64_t{1} << config.output_bits) - 1);
  const double dfull = static_cast<double>((int64_t{1} << config.depth_bits) - 1);
  const std::size_t n = std::size_t(w) * std::size_t(h);
  if (codes.size() != 5 * n)
    fail("Internal", "{} output codes for a {}x{} image (5 per pixel)", codes.size(), w, h);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) {
      const double code = static_cast<double>(codes[5 * i + k]);
      img.rgba[4 * i + k] = sum                   ? (k == 0 ? code / 4095.0 : (k == 1 ? code : 0.0))
                            : config.exact_output ? std::ldexp(code, -config.color_frac)
                                                  : code / full;
    }
    img.depth[i] = static_cast<double>(codes[5 * i + 4]) / dfull;
  }
  res.codes = std::move(codes);
  res.digest = fnv1a(res.codes);
  img.metadata["datapath"] = config.describe();
  img.metadata["digest"] = digest_hex(res.digest);
  return res;
}

std::string digest_hex(uint64_t digest) {
  static const char* hex = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 0; i < 16; ++i) s[15 - i] = hex[(digest >> (4 * i)) & 15];
  return s;
}

void attach_depth_written(FunctionalResult& res, std::vector<uint32_t> (&written)[2]) {
  if (written[0].empty() && written[1].empty()) return;
  std::vector<uint64_t> all = res.codes;
  Image& img = res.image;
  for (int k = 0; k < 2; ++k) {
    img.depth_written[k].resize(written[k].size());
    for (std::size_t i = 0; i < written[k].size(); ++i) {
      img.depth_written[k][i] = written[k][i] / static_cast<double>(kMaxDepthCode);
      all.push_back(written[k][i]);
    }
    res.depth_written[k] = std::move(written[k]);
    written[k].clear();
  }
  res.digest = fnv1a(all);
  img.metadata["digest"] = digest_hex(res.digest);
}

// Output codes, the image, digest and metadata from the ray accumulators.
void finish_result(const Datapath& p, const Scene& scene, const DatapathConfig& config,
                   const std::vector<RayAccumulator>& px, const std::vector<DepthRecord>& rec,
                   FunctionalResult& res) {
  FunctionalStats& st = res.stats;
  st.xy_multiplies = st.samples * (p.classify_first || p.multi ? 7 : 4) * 3;
  std::vector<uint64_t> codes(px.size() * 5);
  const int ob = config.output_bits;
  const bool sum = scene.blend.mode == BlendMode::SumAndCount;
  for (std::size_t i = 0; i < px.size(); ++i) {
    const RayAccumulator& a = px[i];
    for (int k = 0; k < 4; ++k)
      codes[5 * i + k] =
          sum ? (k < 2 ? static_cast<uint64_t>(a.c[k]) : 0)
          : config.exact_output
              ? static_cast<uint64_t>(output_value(a, k, p.comp))
              : static_cast<uint64_t>(output_code(output_value(a, k, p.comp), p.cf, ob));
    codes[5 * i + 4] = static_cast<uint64_t>(a.have_depth ? a.depth : p.far_code);
  }
  const FunctionalStats keep = st;
  res = result_from_codes(std::move(codes), scene, config);
  res.stats = keep;
  Image& img = res.image;
  // Written depth buffers: what each one's filter recorded, else its input entry.
  if (p.depth.writing()) {
    std::vector<uint32_t> written[2];
    for (int k = 0; k < 2; ++k) {
      const DepthWrite wr = p.depth.write[k];
      if (wr == DepthWrite::None) continue;
      const DepthBuffer& b = p.buffers->buffer[k];
      written[k].resize(px.size());
      for (std::size_t i = 0; i < px.size(); ++i) written[k][i] = depth_written(wr, rec[i], b.at(i));
    }
    attach_depth_written(res, written);
  }
  img.metadata["mode"] = "functional";
  img.metadata["samples"] = std::to_string(st.samples);
  img.metadata["samples_skipped_ert"] = std::to_string(st.samples_skipped_ert);
  img.metadata["samples_skipped_empty"] = std::to_string(st.samples_skipped_empty);
  img.metadata["samples_computed"] = std::to_string(st.samples_computed);
  img.metadata["rays_terminated"] = std::to_string(st.rays_terminated);
  if (p.depth.testing()) {
    img.metadata["samples_failed_depth"] = std::to_string(st.samples_failed_depth);
    img.metadata["samples_skipped_depth"] = std::to_string(st.samples_skipped_depth);
    img.metadata["rays_stopped_depth"] = std::to_string(st.rays_stopped_depth);
  }
  img.metadata["slices"] = std::to_string(st.slices);
}

// The renderer a datapath needs: four colour channels (classify-first or several fields) or
// one, and gradient channels only when something reads them.
using AnyRenderer = std::variant<
    std::unique_ptr<FunctionalRenderer<1, false>>, std::unique_ptr<FunctionalRenderer<1, true>>,
    std::unique_ptr<FunctionalRenderer<4, false>>, std::unique_ptr<FunctionalRenderer<4, true>>>;

AnyRenderer make_renderer(Datapath& p, const Scene& s) {
  const bool four = p.classify_first || p.multi;
  const bool grad = p.shade || p.need_magnitude || p.filters.face != FaceFilter::Off;
  const Volume& v = *s.volume;
  const int w = s.camera.width;
  if (four) {
    if (grad) return std::make_unique<FunctionalRenderer<4, true>>(p, v, w);
    return std::make_unique<FunctionalRenderer<4, false>>(p, v, w);
  }
  if (grad) return std::make_unique<FunctionalRenderer<1, true>>(p, v, w);
  return std::make_unique<FunctionalRenderer<1, false>>(p, v, w);
}

FunctionalResult render_functional(const Scene& scene, const DatapathConfig& config,
                                   const FunctionalOptions& options) {
  if (options.threads < 1)
    fail("BadThreads", "thread count {} (it must be at least 1)", options.threads);
  const auto t0 = std::chrono::steady_clock::now();
  Datapath p = make_datapath(scene, config, options.skip_empty);
  const int w = scene.camera.width, h = scene.camera.height;
  std::vector<RayAccumulator> px(static_cast<std::size_t>(w) * h);
  std::vector<DepthRecord> rec(p.depth.writing() ? px.size() : 0);
  const CompositorConfig& k = p.comp;
  // The front layer: the rays start from it (U1.F codes, RHE); a ray it already terminates
  // is done before its first sample.
  if (const std::vector<double>& in = scene.depth.colour_in; !in.empty())
    for (std::size_t i = 0; i < px.size(); ++i) {
      for (int c = 0; c < 4; ++c) px[i].c[c] = layer_code(in[4 * i + c], p.cf);
      px[i].done = k.ert && static_cast<__int128>(px[i].c[3]) * ((int64_t{1} << k.ert_bits) - 1) >=
                                static_cast<__int128>(k.ert_code) << k.f;
    }
  FunctionalResult res;
  FunctionalStats& st = res.stats;
  st.rays = px.size();
  st.slices = p.view.last_slice;
  // Bands of image rows, one renderer each (rays are independent in shear-image order: a
  // pixel's samples and their order do not depend on the band), merged in band order.
  const int bands = std::min(options.threads, h);
  std::vector<FunctionalStats> band_stats(bands);
  std::vector<std::vector<uint64_t>> band_z(bands);
  // The units count their table reads (ReflectanceMap's reciprocal): a copy per further
  // band, made before any band starts.
  std::vector<Datapath> copies(bands - 1, p);
  const auto band = [&](int b) {
    AnyRenderer renderer = make_renderer(b == 0 ? p : copies[b - 1], scene);
    int first, last;
    golden::band_rows(b, bands, h, first, last);
    std::visit(
        [&](auto& r) {
          r->render(px, rec, band_stats[b], first, last);
          band_z[b] = std::move(r->slice_z_multiplies);
        },
        renderer);
  };
  golden::for_each_band(bands, band);
  for (const FunctionalStats& b : band_stats) {
    st.samples += b.samples;
    st.samples_skipped_ert += b.samples_skipped_ert;
    st.samples_skipped_empty += b.samples_skipped_empty;
    st.samples_computed += b.samples_computed;
    st.rays_terminated += b.rays_terminated;
    st.samples_failed_depth += b.samples_failed_depth;
    st.samples_skipped_depth += b.samples_skipped_depth;
    st.rays_stopped_depth += b.rays_stopped_depth;
    st.shaded += b.shaded;
    st.shaded_zero_gradient += b.shaded_zero_gradient;
    st.gradient_multiplies += b.gradient_multiplies;
  }
  for (std::size_t z = 0; z < band_z[0].size(); ++z) {
    uint64_t m = 0;
    for (const auto& bz : band_z) m = std::max(m, bz[z]);
    st.z_multiplies += m;
  }
  // Last blend: the back layer combined with each ray's result (pipelines::last_blend).
  if (const std::vector<double>& back = scene.depth.colour_back; !back.empty())
    for (std::size_t i = 0; i < px.size(); ++i) {
      int64_t b[4];
      for (int c = 0; c < 4; ++c) b[c] = layer_code(back[4 * i + c], p.cf);
      last_blend(px[i].c, b, p.last_blend, p.cf);
    }
  finish_result(p, scene, config, px, rec, res);
  res.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.image.metadata["host_seconds"] = std::to_string(res.stats.seconds);
  return res;
}

}  // namespace vpsim
