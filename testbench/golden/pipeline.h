// The per-sample code shared by both golden renderers: field values and gradients at voxels,
// classification, Phong shading, opacity correction and compositing. Only sample positioning
// and the interpolation structure differ between render_golden and render_raycast.
// Internal to testbench/golden.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/image.h"
#include "sim/scene.h"
#include "testbench/golden/golden.h"

namespace vpsim::golden::detail {

// A sample is inside the volume when its permuted voxel coordinates lie in [0, N-1] with
// this allowance (voxels); it is then clamped into range.
constexpr double kInsideEps = 1e-9;
// Coordinates within this distance of an integer are taken as that integer, so that both
// renderers give exactly-zero interpolation weights for samples on voxel planes.
constexpr double kSnapEps = 1e-10;
// MIP / MinIP: relative difference under which two samples' extremum channels are tied.
constexpr double kTieRel = 1e-12;

// Linear interpolation, exact when a == b (plateaus), relatively accurate for a, b >= 0.
inline double lerp(double a, double b, double f) {
  return a == b ? a : a * (1.0 - f) + b * f;
}

// Lerp counting (paper Table 1's multiplications): LerpCount<true> adds up the lerps made;
// LerpCount<false> holds nothing and its add() compiles to nothing.
template <bool On>
struct LerpCount {
  void add(uint64_t) {}
};
template <>
struct LerpCount<true> {
  uint64_t n = 0;
  void add(uint64_t k) { n += k; }
};
// lerp, counted by c.
template <class C>
inline double lerp(C& c, double a, double b, double f) {
  c.add(1);
  return lerp(a, b, f);
}

// Interpolation cell along one axis of n voxels for coordinate c in [0, n-1] (already
// clamped). Coordinates within kSnapEps of an integer are taken as that integer.
struct Cell {
  int i0, i1;
  double f;
};
// A fraction within kSnapEps of 0 or 1 is taken as the integer (i0 moves up for 1).
inline void snap(int& i0, double& f) {
  if (f <= kSnapEps) {
    f = 0.0;
  } else if (f >= 1.0 - kSnapEps) {
    ++i0;
    f = 0.0;
  }
}

inline Cell cell(double c, int n) {
  int i0 = static_cast<int>(c);  // c >= 0: truncation is floor
  double f = c - i0;
  snap(i0, f);
  i0 = std::min(i0, n - 1);
  const int i1 = std::min(i0 + 1, n - 1);
  return {i0, i1, f};
}

// Opacity correction 1 - (1 - a)^e, accurate for small a as well.
inline double correct_opacity(double a, double e) {
  if (a < 0.0625) return -std::expm1(e * std::log1p(-a));
  return 1.0 - std::exp(e * std::log(1.0 - a));
}

// x^e for e >= 0; integer exponents up to 64 by repeated squaring.
inline double power(double x, double e, int ie) {
  if (ie < 0) return std::pow(x, e);
  double r = 1.0, b = x;
  for (int k = ie; k; k >>= 1, b *= b)
    if (k & 1) r *= b;
  return r;
}

// Channel layout of an interpolated sample: interpolate-first {v, gx, gy, gz} (several
// fields: {v0, v1, v2, v3, gx, gy, gz}); classify-first {r, g, b, a, gx, gy, gz} (r, g, b
// multiplied by a when opacity-weighted).
// Gradients are in unpermuted voxel axes, field-value units per voxel.
constexpr int kChannels = 8;
using Rec = std::array<double, kChannels>;

// Per-pixel accumulator.
struct Pixel {
  double c[4] = {0.0, 0.0, 0.0, 0.0};
  double depth = 0.0;
  bool done = false;         // ray terminated
  bool have_depth = false;   // depth has been written
  bool have_sample = false;  // MIP / MinIP: an extremum has been recorded
  bool depth_stopped = false;  // the ray ended because its later samples fail the depth test
  double hit = -1.0;           // depth write FirstHit: D of the first blended sample with alpha > 0
  double pick = -1.0;          // depth write Termination: D of the first sample leaving A ≥ θ
};

struct Lamp {
  dvec3 l;  // unit, towards the light
  dvec3 h;  // normalise(l + v), or 0
  double intensity;
};

// Everything the per-sample code needs, precomputed once per render.
struct Pipeline {
  // volume access
  const Volume* vol = nullptr;
  std::array<int, 3> dims{0, 0, 0};
  std::array<std::ptrdiff_t, 3> stride{1, 0, 0};
  std::ptrdiff_t base = 0;       // word index of voxel (0, 0, 0) (the active sub-volume's lo)
  std::vector<double> value_of;  // field value of each voxel word
  std::vector<Rec> rgba_of;      // classify-first: classified (weighted) RGBA of each word

  // classification
  bool classify_first = false;
  bool cf_weighted = false;
  std::vector<std::array<double, 4>> table;
  double table_scale = 1.0;  // table position = field value * table_scale
  // multi-field classification: leaves 1..3 (their field values per word, tables, scales),
  // the combining opcodes, and the field whose differences give the gradient
  int leaves = 1;
  std::vector<std::vector<double>> leaf_value_of;
  std::vector<std::vector<std::array<double, 4>>> leaf_table;
  std::vector<double> leaf_scale;
  std::array<std::array<CombineOp, 4>, 3> ops{};
  std::vector<double> grad_value_of;  // field value of each word for the gradient
  bool forward_gradient = false;      // GradientFilter::ForwardDifference

  // shading
  bool shade = false;
  bool bidirectional = true;
  std::vector<Lamp> lamps;
  double emissive = 0, diffuse = 0, specular = 0, exponent = 0;
  int int_exponent = -1;
  dvec3 spec_color{1.0};
  dmat3 g2w{1.0};
  dvec3 to_viewer{0.0, 0.0, 1.0};  // world, unit: the face filter's V

  // compositing
  BlendMode mode = BlendMode::FrontToBack;
  bool blend_weighted = true;
  int ext = 3;
  bool ert = false;
  double ert_threshold = 1.0;
  bool correct = false;
  double oc_exponent = 1.0;
  DepthOutput depth_mode = DepthOutput::FirstNonZero;
  double depth_far = 1.0;

  // depth buffers and colour layers (Scene::depth; docs/golden.md, "Depth buffers")
  const DepthBuffers* depth = nullptr;
  bool depth_testing = false;  // some sample can fail the combined test
  bool depth_writing = false;  // a buffer is written
  bool depth_grows = true;     // D grows along the traversal order

  // gradient-magnitude modulation and sample filters
  GradientModulation gm;
  bool need_magnitude = false;
  SampleFilters filters;

  // crop (unpermuted voxel coordinates): the slabs, their inverts and the logic
  bool crop = false;
  dvec3 crop_lo{0.0}, crop_hi{0.0};
  CropBox crop_logic;
  // cut planes (unpermuted voxel coordinates)
  std::vector<CutPlane> cuts;

  // border (Scene::border): the record of the voxel word border.value with a zero gradient,
  // read for voxel indices outside the volume along x_v, y_v; or, with mode edge, the nearest
  // edge voxel
  bool border_edge = false;
  Rec border{};

  // view
  ViewSetup view;
};

inline void classify_table(const std::vector<std::array<double, 4>>& table, double scale, double v,
                           double out[4]) {
  const int n = static_cast<int>(table.size());
  if (n == 1) {
    for (int k = 0; k < 4; ++k) out[k] = table[0][k];
    return;
  }
  const double t = std::clamp(v * scale, 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(t), n - 2);
  const double f = t - i0;
  const auto& a = table[i0];
  const auto& b = table[i0 + 1];
  for (int k = 0; k < 4; ++k) out[k] = lerp(a[k], b[k], f);
}

inline void classify(const Pipeline& p, double v, double out[4]) {
  classify_table(p.table, p.table_scale, v, out);
}

// One combining-unit channel (sim/scene.h CombineOp), values in [0, 1]; logic ops on the
// n-bit codes round(v·(2^n - 1)).
inline double combine_value(CombineOp op, double a, double b, int bits) {
  auto cl = [](double v) { return std::clamp(v, 0.0, 1.0); };
  const int o = static_cast<int>(op);
  if (o < 16) {
    if (op == CombineOp::Zero) return 0.0;
    if (op == CombineOp::One) return 1.0;
    if (op == CombineOp::A) return a;
    if (op == CombineOp::B) return b;
    const int64_t full = (int64_t{1} << bits) - 1;
    const int64_t ca = static_cast<int64_t>(std::floor(a * full + 0.5));
    const int64_t cb = static_cast<int64_t>(std::floor(b * full + 0.5));
    int64_t r = 0;
    if (o & 1) r |= ca & cb;
    if (o & 2) r |= ca & ~cb;
    if (o & 4) r |= ~ca & cb;
    if (o & 8) r |= ~ca & ~cb;
    return static_cast<double>(r & full) / full;
  }
  switch (op) {
    case CombineOp::APlusB:
      return cl(a + b);
    case CombineOp::APlus1MinusB:
      return cl(a + 1.0 - b);
    case CombineOp::OneMinusAPlusB:
      return cl(1.0 - a + b);
    case CombineOp::TwoMinusAMinusB:
      return cl(2.0 - a - b);
    case CombineOp::OneMinusAMinusB:
      return cl(1.0 - a - b);
    case CombineOp::BMinusA:
      return cl(b - a);
    case CombineOp::AMinusB:
      return cl(a - b);
    case CombineOp::APlusBMinus1:
      return cl(a + b - 1.0);
    default:
      break;
  }
  if (o < 32) {
    const int i = o - 24;
    const double x = (i & 1) ? 1.0 - a : a, y = (i & 2) ? 1.0 - b : b;
    return (i & 4) ? std::max(x, y) : std::min(x, y);
  }
  const int i = o - 32;
  const double x = (i & 2) ? 1.0 - a : a, y = (i & 1) ? 1.0 - b : b;
  const double v = cl(static_cast<double>(1 << (i >> 3)) * x * y);
  return (i & 4) ? 1.0 - v : v;
}

// The classifier tree over the leaves' RGBA (n = 1..4).
inline void combine_leaves(const Pipeline& p, const double (*leaf)[4], int n, double out[4]) {
  auto unit = [&](int u, const double* a, const double* b, double* r) {
    for (int c = 0; c < 4; ++c) r[c] = combine_value(p.ops[u][c], a[c], b[c], c < 3 ? 8 : 12);
  };
  if (n == 1) {
    for (int c = 0; c < 4; ++c) out[c] = leaf[0][c];
    return;
  }
  if (n == 2) return unit(2, leaf[0], leaf[1], out);
  double u0[4], u1[4];
  unit(0, leaf[0], leaf[1], u0);
  if (n == 4) {
    unit(1, leaf[2], leaf[3], u1);
  } else {
    for (int c = 0; c < 4; ++c) u1[c] = leaf[2][c];
  }
  unit(2, u0, u1, out);
}

// Classification of a sample (or voxel) from the leaves' field values v[0..leaves-1].
inline void classify_multi(const Pipeline& p, const double* v, double out[4]) {
  if (p.leaves == 1) return classify(p, v[0], out);
  double leaf[4][4];
  classify(p, v[0], leaf[0]);
  for (int l = 1; l < p.leaves; ++l)
    classify_table(p.leaf_table[l - 1], p.leaf_scale[l - 1], v[l], leaf[l]);
  combine_leaves(p, leaf, p.leaves, out);
}

inline Pipeline make_pipeline(const Scene& s, const ViewSetup& view) {
  Pipeline p;
  p.view = view;
  const Volume& vol = *s.volume;
  p.vol = &vol;
  // The active sub-volume (the whole volume when not set): its size, the stored volume's
  // strides, and its first voxel's word.
  p.dims = s.active_dims();
  p.stride = {1, vol.dims[0], static_cast<std::ptrdiff_t>(vol.dims[0]) * vol.dims[1]};
  const std::array<int, 3> lo = s.active_lo();
  p.base = static_cast<std::ptrdiff_t>(vol.index(lo[0], lo[1], lo[2]));

  const Field& f = s.fields[s.classification.field];
  const uint32_t mask = (f.bits >= 32) ? ~0u : ((1u << f.bits) - 1u);
  const double maxcode = static_cast<double>(mask);
  const bool frac = f.format == FieldFormat::UnsignedFraction;
  const std::size_t nwords = std::size_t{1} << vol.word_bits;
  p.value_of.resize(nwords);
  for (std::size_t w = 0; w < nwords; ++w) {
    const uint32_t code = (static_cast<uint32_t>(w) >> f.position) & mask;
    p.value_of[w] = frac ? code / maxcode : static_cast<double>(code);
  }

  const auto& entries = s.classification.table.entries;
  p.table.resize(entries.size());
  for (std::size_t i = 0; i < entries.size(); ++i)
    p.table[i] = {entries[i].r / 255.0, entries[i].g / 255.0, entries[i].b / 255.0,
                  entries[i].a / 4095.0};
  p.table_scale = frac ? static_cast<double>(entries.size() - 1) : 1.0;

  // Field values of each word for any field index.
  auto values_of = [&](const Field& fl, std::vector<double>& out) {
    const uint32_t m = (fl.bits >= 32) ? ~0u : ((1u << fl.bits) - 1u);
    const bool fr = fl.format == FieldFormat::UnsignedFraction;
    out.resize(nwords);
    for (std::size_t w = 0; w < nwords; ++w) {
      const uint32_t code = (static_cast<uint32_t>(w) >> fl.position) & m;
      out[w] = fr ? code / static_cast<double>(m) : static_cast<double>(code);
    }
  };
  const Classification& cls = s.classification;
  p.leaves = cls.leaves();
  p.ops = cls.ops;
  for (const ClassLeaf& leaf : cls.more) {
    const Field& lf = s.fields[leaf.field];
    p.leaf_value_of.emplace_back();
    values_of(lf, p.leaf_value_of.back());
    std::vector<std::array<double, 4>> t(leaf.table.entries.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto& e = leaf.table.entries[i];
      t[i] = {e.r / 255.0, e.g / 255.0, e.b / 255.0, e.a / 4095.0};
    }
    p.leaf_table.push_back(std::move(t));
    p.leaf_scale.push_back(lf.format == FieldFormat::UnsignedFraction
                               ? static_cast<double>(leaf.table.entries.size() - 1)
                               : 1.0);
  }
  if (cls.shading_field() == cls.field) {
    p.grad_value_of = p.value_of;
  } else {
    values_of(s.fields[cls.shading_field()], p.grad_value_of);
  }

  p.forward_gradient = s.gradient_filter == GradientFilter::ForwardDifference;
  p.classify_first = s.classification.order == ClassifyOrder::ClassifyFirst;
  p.cf_weighted = s.classification.opacity_weighted;
  if (p.classify_first) {
    p.rgba_of.resize(nwords);
    for (std::size_t w = 0; w < nwords; ++w) {
      double c[4];
      double v[4] = {p.value_of[w], 0.0, 0.0, 0.0};
      for (int l = 1; l < p.leaves; ++l) v[l] = p.leaf_value_of[l - 1][w];
      classify_multi(p, v, c);
      Rec r{};
      for (int k = 0; k < 3; ++k) r[k] = p.cf_weighted ? c[3] * c[k] : c[k];
      r[3] = c[3];
      p.rgba_of[w] = r;
    }
  }

  p.shade = s.shading.enabled;
  p.bidirectional = s.shading.bidirectional;
  for (const Light& l : s.shading.lights) {
    Lamp lamp;
    lamp.l = glm::normalize(l.direction);
    const dvec3 hv = lamp.l + view.to_viewer_world;
    const double hn = glm::length(hv);
    lamp.h = hn > 0.0 ? hv / hn : dvec3(0.0);
    lamp.intensity = l.intensity;
    p.lamps.push_back(lamp);
  }
  const Material& m = s.shading.material;
  p.emissive = m.emissive;
  p.diffuse = m.diffuse;
  p.specular = m.specular;
  p.exponent = m.exponent;
  p.int_exponent = (m.exponent == std::floor(m.exponent) && m.exponent <= 64.0)
                       ? static_cast<int>(m.exponent)
                       : -1;
  p.spec_color = m.specular_color;
  p.g2w = view.gradient_to_world;
  p.to_viewer = view.to_viewer_world;

  p.mode = s.blend.mode;
  p.blend_weighted = s.blend.opacity_weighted;
  p.ext = s.blend.extremum_channel;
  p.ert = s.ert.enabled && s.blend.mode == BlendMode::FrontToBack;
  p.ert_threshold = s.ert.threshold;
  p.correct = s.opacity_correction.enabled &&
              (s.blend.mode == BlendMode::FrontToBack || s.blend.mode == BlendMode::BackToFront);
  p.oc_exponent = view.opacity_exponent;
  p.depth_mode = s.depth_output;
  p.depth_far = view.depth_far;
  {
    const DepthBuffers& d = s.depth;
    p.depth = &d;
    const bool a0 = d.buffer[0].test == DepthTest::Always,
               a1 = d.buffer[1].test == DepthTest::Always;
    p.depth_testing = d.combine == DepthCombine::Xor ||
                      (d.combine == DepthCombine::And && !(a0 && a1)) ||
                      (d.combine == DepthCombine::Or && !(a0 || a1));
    p.depth_writing =
        d.buffer[0].write != DepthWrite::None || d.buffer[1].write != DepthWrite::None;
    p.depth_grows = s.blend.mode == BlendMode::BackToFront ? view.dDzs < 0.0 : view.dDzs > 0.0;
  }

  p.crop = s.crop.enabled;
  p.border_edge = s.border.mode == BorderMode::Edge;
  {
    const uint32_t b = s.border.value;
    Rec& r = p.border;
    if (p.classify_first) {
      for (int k = 0; k < 4; ++k) r[k] = p.rgba_of[b][k];
    } else {
      r[0] = p.value_of[b];
      for (int l = 1; l < p.leaves; ++l) r[l] = p.leaf_value_of[l - 1][b];
    }
  }
  p.crop_lo = s.crop.lo;
  p.crop_hi = s.crop.hi;
  p.crop_logic = s.crop;
  p.cuts = s.cut_planes;

  p.gm = s.gradient_modulation;
  p.filters = s.filters;
  p.need_magnitude = p.gm.any() || p.filters.gradient_magnitude.enabled;
  return p;
}

// Field value at voxel (x, y, z), and its central-difference gradient (clamp to edge).
inline void voxel_record(const Pipeline& p, int x, int y, int z, Rec& out) {
  const uint16_t* w = p.vol->words.data() + p.base;
  const std::ptrdiff_t i = x * p.stride[0] + y * p.stride[1] + z * p.stride[2];
  const double* val = p.value_of.data();
  const double* gval = p.grad_value_of.data();
  const int u[3] = {x, y, z};
  double g[3];
  for (int a = 0; a < 3; ++a) {
    const std::ptrdiff_t up = u[a] + 1 < p.dims[a] ? p.stride[a] : 0;
    const std::ptrdiff_t dn = u[a] > 0 ? p.stride[a] : 0;
    g[a] = p.forward_gradient ? gval[w[i + up]] - gval[w[i]]
                              : 0.5 * (gval[w[i + up]] - gval[w[i - dn]]);
  }
  if (p.classify_first) {
    const Rec& c = p.rgba_of[w[i]];
    out[0] = c[0];
    out[1] = c[1];
    out[2] = c[2];
    out[3] = c[3];
    out[4] = g[0];
    out[5] = g[1];
    out[6] = g[2];
    out[7] = 0.0;
  } else if (p.leaves > 1) {  // interpolate-first, several fields: {v0, v1, v2, v3, g}
    out[0] = val[w[i]];
    for (int l = 1; l < 4; ++l) out[l] = l < p.leaves ? p.leaf_value_of[l - 1][w[i]] : 0.0;
    out[4] = g[0];
    out[5] = g[1];
    out[6] = g[2];
    out[7] = 0.0;
  } else {
    out[0] = val[w[i]];
    out[1] = g[0];
    out[2] = g[1];
    out[3] = g[2];
    out[4] = out[5] = out[6] = out[7] = 0.0;
  }
}

// Inside the volume and its one-voxel border along x_v, y_v (open: -1 < x_v < N_x), and
// inside the volume along z_v (with allowance; the slices cover exactly [0, N_z - 1]).
inline bool inside_volume(const Pipeline& p, double xv, double yv, double zv) {
  const auto& d = p.view.dims_p;
  return xv > -1.0 && xv < d[0] && yv > -1.0 && yv < d[1] && zv >= -kInsideEps &&
         zv <= d[2] - 1 + kInsideEps;
}

// Interpolation cell of a coordinate c in (-1, n) along x_v or y_v: i0 = floor(c) in
// [-1, n - 1], i1 = i0 + 1 (i0 when the weight is 0); an index -1 or n is the border.
// Coordinates within kSnapEps of an integer are taken as that integer.
inline Cell border_cell(double c) {
  const double fl = std::floor(c);
  int i0 = static_cast<int>(fl);
  double f = c - fl;
  snap(i0, f);
  return {i0, f > 0.0 ? i0 + 1 : i0, f};
}

// z_v -> unpermuted coordinate along axis[2].
inline double unpermute_z(const Pipeline& p, double zv) {
  return p.view.flip_z ? (p.view.dims_p[2] - 1) - zv : zv;
}

// The crop: the three slab tests (each within 1e-9 voxel of its bounds), their inverts, and
// the two-level logic of docs/scene.md ("Crop") written out.
inline bool inside_crop(const Pipeline& p, double xv, double yv, double zv) {
  if (!p.crop) return true;
  double u[3];
  u[p.view.axis[0]] = xv;
  u[p.view.axis[1]] = yv;
  u[p.view.axis[2]] = unpermute_z(p, zv);
  bool in[3];
  for (int a = 0; a < 3; ++a)
    in[a] = (u[a] >= p.crop_lo[a] - kInsideEps && u[a] <= p.crop_hi[a] + kInsideEps) !=
            p.crop_logic.invert[a];
  const bool pair_and = p.crop_logic.pair == CropOp::And;
  const bool xy = pair_and ? in[0] && in[1] : in[0] || in[1];
  const bool yz = pair_and ? in[1] && in[2] : in[1] || in[2];
  const bool zx = pair_and ? in[2] && in[0] : in[2] || in[0];
  const bool f = p.crop_logic.combine == CropOp::And ? xy && yz && zx : xy || yz || zx;
  return f != p.crop_logic.invert_output;
}

// The cut planes' opacity weight at permuted position (x_v, y_v, z_v): per plane, the
// distance e outside the slab 0 <= n·u + d <= thickness, weight 1 - e / falloff clamped to
// [0, 1] (0 outside when there is no falloff), complemented for keep outside; the product.
inline double cut_weight(const Pipeline& p, double xv, double yv, double zv) {
  if (p.cuts.empty()) return 1.0;
  dvec3 u;
  u[p.view.axis[0]] = xv;
  u[p.view.axis[1]] = yv;
  u[p.view.axis[2]] = unpermute_z(p, zv);
  double w = 1.0;
  for (const CutPlane& c : p.cuts) {
    const double s = glm::dot(c.normal(), u) + c.d();
    const double e = std::max({-s, s - c.thickness, 0.0});
    double k = 1.0;
    if (e > 0.0) k = c.falloff > 0.0 ? std::max(0.0, 1.0 - e / c.falloff) : 0.0;
    w *= c.keep_inside ? k : 1.0 - k;
  }
  return w;
}

// Gradient magnitude |G_w·g| (world space) of a voxel-space gradient.
inline double gradient_magnitude(const Pipeline& p, const double* g) {
  return glm::length(p.g2w * dvec3(g[0], g[1], g[2]));
}

// The modulation table as a piecewise-linear function of the magnitude, clamped.
inline double modulation(const Pipeline& p, double m) {
  const int n = static_cast<int>(p.gm.table.size());
  const double t = std::clamp(m / p.gm.full_scale * (n - 1), 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(t), n - 2);
  return lerp(p.gm.table[i0], p.gm.table[i0 + 1], t - i0);
}

// Phong shading of colour c (in place) with voxel-space gradient g; f = the modulation
// factor (1 when modulation is off).
inline void shade(const Pipeline& p, const double* g, double* c, double f = 1.0) {
  const double fe = p.gm.emissive ? f : 1.0, fd = p.gm.diffuse ? f : 1.0,
               fs = p.gm.specular ? f : 1.0;
  const dvec3 gw = p.g2w * dvec3(g[0], g[1], g[2]);
  const double n2 = glm::dot(gw, gw);
  if (!(n2 > 0.0)) {
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(c[k] * p.emissive * fe, 0.0, 1.0);
    return;
  }
  const dvec3 n = gw / std::sqrt(n2);
  double sd = 0.0, ss = 0.0;
  for (const Lamp& l : p.lamps) {
    double nl = glm::dot(n, l.l);
    double nh = glm::dot(n, l.h);
    if (p.bidirectional) {
      nl = std::abs(nl);
      nh = std::abs(nh);
    } else {
      nl = std::max(0.0, nl);
      nh = std::max(0.0, nh);
    }
    sd += l.intensity * nl;
    ss += l.intensity * power(nh, p.exponent, p.int_exponent);
  }
  const double kd = p.emissive * fe + p.diffuse * fd * sd;
  const double ks = p.specular * fs * ss;
  for (int k = 0; k < 3; ++k) c[k] = std::clamp(c[k] * kd + ks * p.spec_color[k], 0.0, 1.0);
}

// The cut-plane weight w of a sample applied after shading, just before compositing: its alpha
// times w, and its colour too when blending is not opacity-weighted; w = 0 drops it.
inline bool apply_cut(const Pipeline& p, double* c, double w) {
  if (w == 1.0) return true;
  if (w == 0.0) return false;
  c[3] *= w;
  if (!p.blend_weighted)
    for (int k = 0; k < 3; ++k) c[k] *= w;
  return true;
}

// ---- Depth buffers (docs/golden.md, "Depth buffers") -----------------------------------
// The golden compares the sample's exact depth D with the buffer entry's depth
// code / (2^24 − 1), in double: `D TEST entry`.
constexpr double kDepthFull = static_cast<double>(kMaxDepthCode);

inline bool golden_depth_test(DepthTest t, double d, double b) {
  switch (t) {
    case DepthTest::Never:
      return false;
    case DepthTest::Less:
      return d < b;
    case DepthTest::LessEqual:
      return d <= b;
    case DepthTest::Equal:
      return d == b;
    case DepthTest::GreaterEqual:
      return d >= b;
    case DepthTest::Greater:
      return d > b;
    case DepthTest::NotEqual:
      return d != b;
    case DepthTest::Always:
      return true;
  }
  return false;
}

enum class DepthGate { Pass, Fail, Stop };

// The sample at depth D of pixel `pixel`: passes, fails, or fails with every later sample of
// its ray (combine And, a failed <, <= or = with D beyond the entry along the traversal's
// depth direction, or Never).
inline DepthGate depth_gate(const Pipeline& p, std::size_t pixel, double d) {
  const DepthBuffers& db = *p.depth;
  double b[2];
  bool t[2];
  for (int k = 0; k < 2; ++k) {
    b[k] = db.buffer[k].at(pixel) / kDepthFull;
    t[k] = golden_depth_test(db.buffer[k].test, d, b[k]);
  }
  bool pass = true;
  switch (db.combine) {
    case DepthCombine::All:
      pass = true;
      break;
    case DepthCombine::And:
      pass = t[0] && t[1];
      break;
    case DepthCombine::Or:
      pass = t[0] || t[1];
      break;
    case DepthCombine::Xor:
      pass = t[0] != t[1];
      break;
  }
  if (pass) return DepthGate::Pass;
  if (db.combine != DepthCombine::And) return DepthGate::Fail;
  for (int k = 0; k < 2; ++k) {
    if (t[k]) continue;
    const DepthTest x = db.buffer[k].test;
    if (x == DepthTest::Never) return DepthGate::Stop;
    if (p.depth_grows && d >= b[k] &&
        (x == DepthTest::Less || x == DepthTest::LessEqual || x == DepthTest::Equal))
      return DepthGate::Stop;
    if (!p.depth_grows && d <= b[k] &&
        (x == DepthTest::Greater || x == DepthTest::GreaterEqual || x == DepthTest::Equal))
      return DepthGate::Stop;
  }
  return DepthGate::Fail;
}

// The write filters after a blended sample of alpha a at depth D (px.c[3] already updated).
inline void record_depth(const Pipeline& p, Pixel& px, double a, double d) {
  if (!p.depth_writing) return;
  const bool btf = p.mode == BlendMode::BackToFront;
  if (a > 0.0 && (btf || px.hit < 0.0)) px.hit = d;
  if (!btf && px.pick < 0.0 && px.c[3] >= p.ert_threshold) px.pick = d;
}

// The rays start from the front layer (premultiplied RGBA); one whose alpha already reaches
// the termination threshold is done before its first sample.
inline void start_pixels(const Pipeline& p, std::vector<Pixel>& px) {
  const std::vector<double>& in = p.depth->colour_in;
  if (in.empty()) return;
  for (std::size_t i = 0; i < px.size(); ++i) {
    for (int k = 0; k < 4; ++k) px[i].c[k] = in[4 * i + k];
    if (p.ert && px[i].c[3] >= p.ert_threshold) px[i].done = true;
  }
}

// The gate at a sample of pixel `pixel` at depth d (only when p.depth_testing): true when the
// sample goes on; otherwise it is counted (failed; a Stop also ends the ray).
template <class Stats>
inline bool depth_pass(const Pipeline& p, Pixel& pix, std::size_t pixel, double d, Stats& st) {
  const DepthGate g = depth_gate(p, pixel, d);
  if (g == DepthGate::Pass) return true;
  ++st.samples;
  ++st.samples_failed_depth;
  if (g == DepthGate::Stop) {
    pix.done = true;
    pix.depth_stopped = true;
    ++st.rays_stopped_depth;
  }
  return false;
}

// A sample of a ray that has ended: counted by what ended it.
template <class Stats>
inline void count_ended(const Pixel& pix, Stats& st) {
  if (pix.depth_stopped)
    ++st.samples_skipped_depth;
  else
    ++st.samples_skipped_ert;
}

// The face filter (sim/scene.h FaceFilter): the sign of ∇v_w·V, ∇v_w = G_w·g the world
// gradient, V the unit direction towards the viewer. A dot product within kFaceTieRel of
// |∇v_w| (rounding of the view's matrices, ~1e-16 relative) is zero and passes neither face:
// at the views the chip's registers hold exactly, its exact integer test gives 0 there.
constexpr double kFaceTieRel = 1e-12;
inline bool faces(const Pipeline& p, const double* g) {
  if (p.filters.face == FaceFilter::Off) return true;
  const dvec3 gw = p.g2w * dvec3(g[0], g[1], g[2]);
  const double s = glm::dot(gw, p.to_viewer), tol = kFaceTieRel * glm::length(gw);
  return p.filters.face == FaceFilter::Front ? s < -tol : s > tol;
}

// Classifies, shades, corrects and composites one interpolated sample at depth D, of cut-plane
// weight `cut`, into px. Returns true when the ray terminates at this sample.
inline bool process_sample(const Pipeline& p, Pixel& px, const Rec& s, double depth,
                           double cut = 1.0) {
  double c[4];
  const double* g;
  if (p.classify_first) {
    c[3] = s[3];
    if (p.cf_weighted) {
      const double inv = s[3] > 0.0 ? 1.0 / s[3] : 0.0;
      for (int k = 0; k < 3; ++k) c[k] = s[3] > 0.0 ? s[k] * inv : 0.0;
    } else {
      for (int k = 0; k < 3; ++k) c[k] = s[k];
    }
    g = &s[4];
  } else if (p.leaves > 1) {
    classify_multi(p, &s[0], c);
    g = &s[4];
  } else {
    classify(p, s[0], c);
    g = &s[1];
  }

  // Gradient-magnitude modulation of the opacity, and the sample filters.
  double mag = 0.0, f = 1.0;
  if (p.need_magnitude) {
    mag = gradient_magnitude(p, g);
    if (p.gm.any()) f = modulation(p, mag);
    if (p.gm.opacity) c[3] *= f;
  }
  const bool filtered = p.filters.any();
  auto passes = [&](double a) {
    return faces(p, g) && p.filters.gradient_magnitude.pass(mag) &&
           p.filters.sample_alpha.pass(a) && p.filters.accumulated_alpha.pass(px.c[3]);
  };

  switch (p.mode) {
    case BlendMode::FrontToBack:
    case BlendMode::BackToFront: {
      double a = c[3];
      if (p.correct && a > 0.0 && a < 1.0) a = correct_opacity(a, p.oc_exponent);
      if (filtered && !passes(a)) return false;
      const bool contributes = a > 0.0 || !p.blend_weighted;
      if (contributes && p.shade) shade(p, g, c, f);
      c[3] = a;
      if (!apply_cut(p, c, cut)) return false;
      a = c[3];
      if (p.mode == BlendMode::FrontToBack) {
        const double t = 1.0 - px.c[3];
        const double w = p.blend_weighted ? t * a : t;
        for (int k = 0; k < 3; ++k) px.c[k] += w * c[k];
        px.c[3] += t * a;
        record_depth(p, px, a, depth);
        if (p.depth_mode == DepthOutput::Termination) {
          px.depth = depth;
          px.have_depth = true;
        } else if (!px.have_depth && a > 0.0) {
          px.depth = depth;
          px.have_depth = true;
        }
        if (p.ert && px.c[3] >= p.ert_threshold) {
          px.done = true;
          return true;
        }
      } else {
        const double t = 1.0 - a;
        for (int k = 0; k < 3; ++k) px.c[k] = (p.blend_weighted ? a * c[k] : c[k]) + t * px.c[k];
        px.c[3] = a + t * px.c[3];
        record_depth(p, px, a, depth);
        // Back to front: the front-most sample with alpha > 0 is the last one seen; the
        // ray's last (farthest) sample is the first one seen.
        if (p.depth_mode == DepthOutput::Termination) {
          if (!px.have_depth) {
            px.depth = depth;
            px.have_depth = true;
          }
        } else if (a > 0.0) {
          px.depth = depth;
          px.have_depth = true;
        }
      }
      return false;
    }
    case BlendMode::Mip:
    case BlendMode::MinIp: {
      if (filtered && !passes(c[3])) return false;
      if (p.shade) shade(p, g, c, f);
      if (!apply_cut(p, c, cut)) return false;
      // A later sample replaces the kept one only when its channel is larger (smaller) by
      // more than rounding: values equal to kTieRel relative are a tie and the first is kept.
      const double kept = px.c[p.ext], tol = kTieRel * std::abs(kept);
      const bool better = !px.have_sample || (p.mode == BlendMode::Mip ? c[p.ext] > kept + tol
                                                                       : c[p.ext] < kept - tol);
      if (better) {
        for (int k = 0; k < 4; ++k) px.c[k] = c[k];
        px.have_sample = true;
      }
      break;
    }
    case BlendMode::SumAndCount:
      if (filtered && !passes(c[3])) return false;
      if (!apply_cut(p, c, cut)) return false;
      px.c[0] += c[3];
      px.c[1] += 1.0;
      break;
    case BlendMode::None:  // the accumulator is never changed; only the depth below
      if (filtered && !passes(c[3])) return false;
      if (!apply_cut(p, c, cut)) return false;
      break;
    case BlendMode::Replace:  // the last composited sample (front to back: farthest) wins
      if (filtered && !passes(c[3])) return false;
      if (p.shade) shade(p, g, c, f);
      if (!apply_cut(p, c, cut)) return false;
      for (int k = 0; k < 3; ++k) px.c[k] = p.blend_weighted ? c[3] * c[k] : c[k];
      px.c[3] = c[3];
      px.have_sample = true;
      break;
  }
  // The modes that fall out of the switch: the write filters on the sample's alpha.
  record_depth(p, px, c[3], depth);
  if (p.depth_mode == DepthOutput::Termination) {
    px.depth = depth;
    px.have_depth = true;
  } else if (!px.have_depth && c[3] > 0.0) {
    px.depth = depth;
    px.have_depth = true;
  }
  return false;
}

// The counters of a render before its first sample: rays and the view's slices/permutation.
inline GoldenStats start_stats(const ViewSetup& view, std::size_t rays) {
  GoldenStats st;
  st.rays = rays;
  st.slices = view.slices;
  st.z_axis = view.axis[2];
  st.z_flipped = view.flip_z;
  return st;
}

// Adds the per-sample counters of the bands of one render.
inline void add_band_stats(const std::vector<GoldenStats>& bands, GoldenStats& st) {
  for (const GoldenStats& b : bands) {
    st.samples += b.samples;
    st.samples_skipped_ert += b.samples_skipped_ert;
    st.samples_failed_depth += b.samples_failed_depth;
    st.samples_skipped_depth += b.samples_skipped_depth;
    st.rays_stopped_depth += b.rays_stopped_depth;
    st.rays_terminated += b.rays_terminated;
    st.lerps += b.lerps;
  }
}

// The last blend (sim/scene.h LastBlend; docs/golden.md): the back layer's entry b, the sample
// the mode is given, combined with a ray's result c (the accumulator), in double.
inline void last_blend(double c[4], const double b[4], LastBlend m) {
  switch (m) {
    case LastBlend::FrontToBack:
    case LastBlend::FrontToBackUnweighted: {
      const double t = 1.0 - c[3];
      const double w = m == LastBlend::FrontToBack ? t : t * b[3];
      for (int k = 0; k < 3; ++k) c[k] += w * b[k];
      c[3] += t * b[3];
      break;
    }
    case LastBlend::BackToFront:
    case LastBlend::BackToFrontUnweighted: {
      const double t = 1.0 - b[3];
      const double w = m == LastBlend::BackToFront ? 1.0 : b[3];
      for (int k = 0; k < 3; ++k) c[k] = w * b[k] + t * c[k];
      c[3] = b[3] + t * c[3];
      break;
    }
    case LastBlend::Replace:
      for (int k = 0; k < 4; ++k) c[k] = b[k];
      break;
    case LastBlend::None:
      break;
  }
}

// Writes the accumulators into an image with metadata.
inline Image finish_image(const Pipeline& p, const std::vector<Pixel>& px, int w, int h,
                          const char* mode, const GoldenStats& st) {
  Image img(w, h);
  const std::vector<double>& back = p.depth->colour_back;
  for (int k = 0; k < 2; ++k)
    if (p.depth->buffer[k].write != DepthWrite::None) img.depth_written[k].resize(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) {
    for (int k = 0; k < 4; ++k) img.rgba[4 * i + k] = px[i].c[k];
    // Last blend: the back layer combined with the ray's result.
    if (!back.empty()) last_blend(&img.rgba[4 * i], &back[4 * i], p.depth->last_blend);
    for (int k = 0; k < 2; ++k) {
      const DepthWrite wr = p.depth->buffer[k].write;
      if (wr == DepthWrite::None) continue;
      const double v = wr == DepthWrite::FirstHit ? px[i].hit : px[i].pick;
      img.depth_written[k][i] = v >= 0.0 ? v : p.depth->buffer[k].at(i) / kDepthFull;
    }
    // MIP / MinIP keep the selected sample's colour: premultiplied by its alpha when the blend
    // is opacity-weighted, like the composite modes' colour (docs/golden.md).
    if (p.blend_weighted && (p.mode == BlendMode::Mip || p.mode == BlendMode::MinIp))
      for (int k = 0; k < 3; ++k) img.rgba[4 * i + k] *= px[i].c[3];
    img.depth[i] = px[i].have_depth ? px[i].depth : p.depth_far;
  }
  img.metadata["mode"] = mode;
  img.metadata["samples"] = std::to_string(st.samples);
  img.metadata["samples_skipped_ert"] = std::to_string(st.samples_skipped_ert);
  img.metadata["rays_terminated"] = std::to_string(st.rays_terminated);
  if (p.depth_testing) {
    img.metadata["samples_failed_depth"] = std::to_string(st.samples_failed_depth);
    img.metadata["samples_skipped_depth"] = std::to_string(st.samples_skipped_depth);
    img.metadata["rays_stopped_depth"] = std::to_string(st.rays_stopped_depth);
  }
  img.metadata["slices"] = std::to_string(st.slices);
  img.metadata["permutation"] = std::string(1, "xyz"[p.view.axis[0]]) + "xyz"[p.view.axis[1]] +
                                (p.view.flip_z ? "-" : "") + "xyz"[p.view.axis[2]];
  img.metadata["host_seconds"] = std::to_string(st.seconds);
  return img;
}

}  // namespace vpsim::golden::detail
