// Scene checks and the view factorisation of the golden renderers (paper Eq. 1–7).
#include <algorithm>
#include <cmath>

#include "sim/error.h"
#include "testbench/golden/golden.h"

namespace vpsim::golden {
namespace {

void require_finite(const dmat4& m, const char* what) {
  if (!all_finite(m)) fail("NonFiniteMatrix", "golden: the {} matrix has a non-finite entry", what);
}

double col_norm(const dmat4& m, int c) {
  return std::sqrt(m[c][0] * m[c][0] + m[c][1] * m[c][1] + m[c][2] * m[c][2]);
}

// Depth buffers and colour layers (docs/scene.md, "Depth buffers"): sizes equal to the
// image's, codes in [0, kMaxDepthCode], layer channels finite in [0, 1], enums in range, and
// the blend modes they need.
void check_depth_buffers(const Scene& s) {
  const DepthBuffers& d = s.depth;
  const std::size_t n = static_cast<std::size_t>(std::max(0, s.camera.width)) *
                        static_cast<std::size_t>(std::max(0, s.camera.height));
  for (int k = 0; k < 2; ++k) {
    const DepthBuffer& b = d.buffer[k];
    if (static_cast<unsigned>(b.test) > static_cast<unsigned>(DepthTest::Always))
      fail("BadDepthBuffer", "depth_buffers.d{}.test: value {} is not one of the 8 tests", k,
           static_cast<unsigned>(b.test));
    if (static_cast<unsigned>(b.write) > static_cast<unsigned>(DepthWrite::Termination))
      fail("BadDepthBuffer",
           "depth_buffers.d{}.write: value {} is not none, first_hit or "
           "termination",
           k, static_cast<unsigned>(b.write));
    if (b.clear > kMaxDepthCode)
      fail("BadDepthBuffer", "depth_buffers.d{}.clear: code {} outside [0, {}]", k, b.clear,
           kMaxDepthCode);
    if (!b.codes.empty() && b.codes.size() != n)
      fail("BadDepthBuffer", "depth_buffers.d{}: {} codes for a {}x{} image (it needs {})", k,
           b.codes.size(), s.camera.width, s.camera.height, n);
    for (std::size_t i = 0; i < b.codes.size(); ++i)
      if (b.codes[i] > kMaxDepthCode)
        fail("BadDepthBuffer", "depth_buffers.d{}: code {} at pixel ({}, {}) outside [0, {}]", k,
             b.codes[i], i % std::size_t(s.camera.width), i / std::size_t(s.camera.width),
             kMaxDepthCode);
    if (b.write == DepthWrite::Termination && s.blend.mode != BlendMode::FrontToBack)
      fail("DepthNeedsFrontToBack",
           "depth_buffers.d{}.write: termination (picking) needs front-to-back blending", k);
  }
  if (static_cast<unsigned>(d.combine) > static_cast<unsigned>(DepthCombine::Xor))
    fail("BadDepthBuffer", "depth_buffers.combine: value {} is not all, and, or or xor",
         static_cast<unsigned>(d.combine));
  if (static_cast<unsigned>(d.last_blend) > static_cast<unsigned>(LastBlend::None))
    fail("BadColourLayer",
         "last_blend: value {} is not front_to_back, front_to_back_unweighted, back_to_front, "
         "back_to_front_unweighted, replace or none (0..5)",
         static_cast<unsigned>(d.last_blend));
  const std::pair<const std::vector<double>*, const char*> layers[2] = {
      {&d.colour_in, "colour_in"}, {&d.colour_back, "colour_back"}};
  for (const auto& [v, name] : layers) {
    if (v->empty()) continue;
    if (s.blend.mode != BlendMode::FrontToBack)
      fail("DepthNeedsFrontToBack", "{}: colour layers need front-to-back blending", name);
    if (v->size() != 4 * n)
      fail("BadColourLayer", "{}: {} channels for a {}x{} image (it needs 4 per pixel, {})", name,
           v->size(), s.camera.width, s.camera.height, 4 * n);
    for (std::size_t i = 0; i < v->size(); ++i)
      if (!((*v)[i] >= 0.0 && (*v)[i] <= 1.0))
        fail("BadColourLayer", "{}: channel {} of pixel ({}, {}) is {}, outside [0, 1]", name,
             "RGBA"[i % 4], (i / 4) % std::size_t(s.camera.width),
             (i / 4) / std::size_t(s.camera.width), (*v)[i]);
  }
}

}  // namespace

void check_scene(const Scene& s) {
  if (!s.volume) fail("NoVolume", "golden: scene '{}' has no volume", s.name);
  s.volume->validate();
  const Volume& vol = *s.volume;
  if (s.active.enabled)
    for (int a = 0; a < 3; ++a)
      if (s.active.lo[a] < 0 || s.active.hi[a] < s.active.lo[a] || s.active.hi[a] >= vol.dims[a])
        fail("BadValue",
             "golden: active_subvolume {} = {}..{}: 0 <= lo <= hi <= {} (the volume's size - 1)",
             "xyz"[a], s.active.lo[a], s.active.hi[a], vol.dims[a] - 1);
  const int nf = static_cast<int>(s.fields.size());
  if (s.classification.field < 0 || s.classification.field >= nf)
    fail("BadField", "golden: classification uses field {} but the scene has {} field(s)",
         s.classification.field, nf);
  const Field& f = s.fields[s.classification.field];
  if (f.bits < 1 || f.bits > 16 || f.position < 0 || f.position + f.bits > vol.word_bits)
    fail("BadField", "golden: field of {} bits at bit {} does not fit a {}-bit voxel word", f.bits,
         f.position, vol.word_bits);
  if (s.classification.table.entries.empty())
    fail("EmptyTable", "golden: the classification table has no entries");
  {
    const Classification& c = s.classification;
    if (c.more.size() > 3)
      fail("BadClassifier", "golden: {} lookup tables (at most 4)", c.leaves());
    int big = c.table.size() == 4096 ? 1 : 0;
    for (const ClassLeaf& l : c.more) {
      if (l.field < 0 || l.field >= nf)
        fail("BadField", "golden: a classifier table uses field {} of {}", l.field, nf);
      const Field& lf = s.fields[l.field];
      if (lf.bits < 1 || lf.bits > 16 || lf.position < 0 || lf.position + lf.bits > vol.word_bits)
        fail("BadField", "golden: field of {} bits at bit {} does not fit a {}-bit voxel word",
             lf.bits, lf.position, vol.word_bits);
      if (l.table.entries.empty()) fail("EmptyTable", "golden: a classifier table is empty");
      big += l.table.size() == 4096 ? 1 : 0;
    }
    if (big > 1) fail("BadClassifier", "golden: only one lookup table may have 4096 entries");
    for (int u = 0; u < 2; ++u)
      for (CombineOp op : c.ops[u])
        if (is_multiply(op))
          fail("BadClassifier", "golden: multiply opcodes only in the final combining unit");
    if (c.gradient_field < -1 || c.gradient_field >= nf)
      fail("BadField", "golden: gradient field {} of {}", c.gradient_field, nf);
  }

  require_finite(s.camera.model, "model");
  require_finite(s.camera.view, "view");
  require_finite(s.camera.projection, "projection");
  require_finite(s.camera.viewport, "viewport");
  require_finite(s.correction, "correction");

  if (s.camera.width <= 0 || s.camera.height <= 0)
    fail("EmptyViewport", "golden: image of {}x{} pixels is empty", s.camera.width,
         s.camera.height);
  if (!(s.z_sampling >= 0.5 && s.z_sampling <= 8.0))
    fail("BadSamplingFactor", "golden: z sampling factor {} outside [0.5, 8]", s.z_sampling);
  if (s.ert.enabled && s.blend.mode == BlendMode::BackToFront)
    fail("ErtNeedsFrontToBack",
         "golden: early ray termination needs front-to-back compositing (blend is back-to-front)");
  if (s.ert.enabled && !(s.ert.threshold >= 0.0 && s.ert.threshold <= 1.0))
    fail("BadThreshold", "golden: early ray termination threshold {} outside [0, 1]",
         s.ert.threshold);
  check_depth_buffers(s);
  if (s.blend.extremum_channel < 0 || s.blend.extremum_channel > 3)
    fail("BadBlend", "golden: extremum channel {} (0..3)", s.blend.extremum_channel);
  if (!(s.opacity_correction.reference_spacing >= 0.0) ||
      !std::isfinite(s.opacity_correction.reference_spacing))
    fail("BadReferenceSpacing", "golden: opacity-correction reference spacing {} must be >= 0",
         s.opacity_correction.reference_spacing);
  if (s.shading.enabled) {
    for (const Light& l : s.shading.lights) {
      const double n = glm::length(l.direction);
      if (!(n > 0.0) || !std::isfinite(n) || !std::isfinite(l.intensity))
        fail("BadLight", "golden: light direction ({}, {}, {}) / intensity {} unusable",
             l.direction.x, l.direction.y, l.direction.z, l.intensity);
    }
    const Material& m = s.shading.material;
    if (!std::isfinite(m.emissive) || !std::isfinite(m.diffuse) || !std::isfinite(m.specular) ||
        !(m.exponent >= 0.0) || !std::isfinite(m.exponent))
      fail("BadLight", "golden: material coefficients must be finite, exponent >= 0");
  }
  {
    const GradientModulation& g = s.gradient_modulation;
    if (g.any() && (!(g.full_scale > 0.0) || !std::isfinite(g.full_scale) || g.table.size() < 2))
      fail("BadModulation",
           "golden: gradient modulation needs full_scale > 0 and at least 2 table entries");
    for (double v : g.table)
      if (g.any() && !(v >= 0.0 && v <= 1.0))
        fail("BadModulation", "golden: gradient modulation entry {} outside [0, 1]", v);
  }
  if (s.crop.enabled)
    for (int a = 0; a < 3; ++a)
      if (!(s.crop.lo[a] <= s.crop.hi[a]))
        fail("BadCropBox", "golden: crop box axis {}: lo {} > hi {}", "xyz"[a], s.crop.lo[a],
             s.crop.hi[a]);

  if (s.cut_planes.size() > std::size_t(kMaxCutPlanes))
    fail("TooManyCutPlanes", "golden: {} cut planes (at most {})", s.cut_planes.size(),
         kMaxCutPlanes);
  for (std::size_t i = 0; i < s.cut_planes.size(); ++i) {
    const CutPlane& c = s.cut_planes[i];
    if (!(c.norm() > 0.0) || !std::isfinite(c.norm()) || !std::isfinite(c.d()))
      fail("BadCutPlane", "golden: cut plane {}: (a, b, c) must be finite and not zero, d finite",
           i);
    if (!(c.thickness >= 0.0) || !std::isfinite(c.thickness) || !(c.falloff >= 0.0) ||
        !std::isfinite(c.falloff))
      fail("BadCutPlane", "golden: cut plane {}: thickness {} and falloff {} must be finite, >= 0",
           i, c.thickness, c.falloff);
  }

  // Orthographic only: the bottom row of T must be (0, 0, 0, w), w != 0.
  const dmat4 t = s.voxel_to_image();
  const std::array<int, 3> dims = s.active_dims();  // the active sub-volume's, if any
  const double extent = std::max({dims[0], dims[1], dims[2]});
  const double w = t[3][3];
  const double persp = std::max({std::abs(t[0][3]), std::abs(t[1][3]), std::abs(t[2][3])});
  if (w == 0.0 || persp * extent > 1e-12 * std::abs(w))
    fail("PerspectiveUnsupported",
         "golden: the projection is not parallel (bottom row of VP·P·V·M·C is {} {} {} {})",
         t[0][3], t[1][3], t[2][3], w);
  const double det = glm::determinant(dmat3(t));
  const double scale = col_norm(t, 0) * col_norm(t, 1) * col_norm(t, 2);
  if (!std::isfinite(det) || !(std::abs(det) > 1e-12 * scale) || !(scale > 0.0))
    fail("SingularTransform", "golden: VP·P·V·M·C is singular (det {})", det / w);
}

ViewSetup make_view_setup(const Scene& s) {
  check_scene(s);
  ViewSetup v;
  dmat4 t = s.voxel_to_image();
  t = t * (1.0 / t[3][3]);
  v.voxel_to_image = t;
  v.image_to_voxel = glm::inverse(t);
  // Ray direction d = T⁻¹·(0,0,1,0) = L⁻¹·e_z, L the 3×3 part of T: the cross product of L's
  // x_i and y_i rows over det L (orthogonal to both rows by construction).
  const dvec3 b0(t[0][0], t[1][0], t[2][0]), b1(t[0][1], t[1][1], t[2][1]);
  v.ray_dir_voxel = glm::cross(b0, b1) / glm::determinant(dmat3(t));
  const dvec3 ad = glm::abs(v.ray_dir_voxel);

  // Permutation: z_v = the axis with the largest |d| (exact ties prefer z, then y, then x).
  int zax = 0;
  if (ad.z >= ad.x && ad.z >= ad.y)
    zax = 2;
  else if (ad.y >= ad.x)
    zax = 1;
  v.axis = {(zax + 1) % 3, (zax + 2) % 3, zax};
  v.flip_z = v.ray_dir_voxel[zax] < 0.0;
  // The active sub-volume is the volume (sim/scene.h): its size, its voxels from base.
  const std::array<int, 3> dims = s.active_dims();
  for (int k = 0; k < 3; ++k) v.dims_p[k] = dims[v.axis[k]];

  dmat4 p(0.0);  // voxel -> permuted voxel; m[col][row]
  p[v.axis[0]][0] = 1.0;
  p[v.axis[1]][1] = 1.0;
  p[v.axis[2]][2] = v.flip_z ? -1.0 : 1.0;
  p[3][2] = v.flip_z ? static_cast<double>(v.dims_p[2] - 1) : 0.0;
  p[3][3] = 1.0;
  v.permute = p;

  // Eq. 1–2: M_p = VP·P·V·M·C·Perm⁻¹.
  const dmat4 mp = t * glm::inverse(p);
  v.mp = mp;

  // Eq. 4: the first two rows of R are those of M_p; z_s = z_sampling·z_v.
  v.z_sampling = s.z_sampling;
  dmat4 r(0.0);
  for (int c = 0; c < 4; ++c) {
    r[c][0] = mp[c][0];
    r[c][1] = mp[c][1];
  }
  r[2][2] = s.z_sampling;
  r[3][3] = 1.0;
  v.r = r;

  // Eq. 5: [dDxs dDys]ᵀ = [[dxs_xv dys_xv] [dxs_yv dys_yv]]⁻¹ [dDxv dDyv]ᵀ.
  const double a11 = mp[0][0], a12 = mp[0][1];  // dx_s x_v, dy_s x_v
  const double a21 = mp[1][0], a22 = mp[1][1];  // dx_s y_v, dy_s y_v
  const double det2 = a11 * a22 - a12 * a21;
  if (!(std::abs(det2) > 0.0))
    fail("SingularTransform", "golden: the slice-to-image mapping is singular");
  const double dDxv = mp[0][2], dDyv = mp[1][2], dDzv = mp[2][2];
  v.dDxs = (a22 * dDxv - a12 * dDyv) / det2;
  v.dDys = (-a21 * dDxv + a11 * dDyv) / det2;
  // Eq. 6 with Z⁰_{s,v} = 0 (slice 0 on z_v = 0) solved for dDz_s and depth0.
  v.dDzs = (dDzv - v.dDxs * mp[2][0] - v.dDys * mp[2][1]) / s.z_sampling;
  v.depth0 = mp[3][2] - v.dDxs * mp[3][0] - v.dDys * mp[3][1];
  dmat4 dw(1.0);  // Eq. 3
  dw[0][2] = v.dDxs;
  dw[1][2] = v.dDys;
  dw[2][2] = v.dDzs;
  dw[3][2] = v.depth0;
  v.dw = dw;
  v.r_inv = glm::inverse(r);  // Eq. 7

  // Slices z_s = 0, 1, ... with z_v = z_s / z_sampling <= N_z - 1.
  v.slices = static_cast<int>(std::floor((v.dims_p[2] - 1) * s.z_sampling + 1e-9)) + 1;

  // Sample spacing: |C·Perm⁻¹·(step per z_s)| in object units.
  const dvec4 step_p(v.r_inv[2][0], v.r_inv[2][1], v.r_inv[2][2], 0.0);
  const dvec4 step_obj = s.correction * (glm::inverse(p) * step_p);
  v.sample_spacing = glm::length(dvec3(step_obj));
  if (s.opacity_correction.reference_spacing > 0.0) {
    v.reference_spacing = s.opacity_correction.reference_spacing;
  } else {
    v.reference_spacing =
        std::min({col_norm(s.correction, 0), col_norm(s.correction, 1), col_norm(s.correction, 2)});
  }
  v.opacity_exponent = v.sample_spacing / v.reference_spacing;

  // Lighting: gradients map to world space by ((M·C)⁻¹)ᵀ; the viewer is at -D.
  const dmat3 mc(s.camera.model * s.correction);
  v.gradient_to_world = glm::transpose(glm::inverse(mc));
  const dmat4 world_to_image = s.camera.viewport * s.camera.projection * s.camera.view;
  const dvec3 ray_world = dvec3(glm::inverse(world_to_image) * dvec4(0.0, 0.0, 1.0, 0.0));
  v.to_viewer_world = -glm::normalize(ray_world);
  const dvec4 near4 = s.camera.viewport * dvec4(0.0, 0.0, -1.0, 1.0);
  const dvec4 far4 = s.camera.viewport * dvec4(0.0, 0.0, 1.0, 1.0);
  v.depth_near = near4.z / near4.w;
  v.depth_far = far4.z / far4.w;
  return v;
}

}  // namespace vpsim::golden
