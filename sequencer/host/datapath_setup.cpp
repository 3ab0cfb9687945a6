#include "sequencer/host/datapath_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pipelines/dda.h"
#include "sim/error.h"

namespace vpsim::sequencer {

using namespace pipelines;

namespace {
FieldExtractor extractor(const Field& f) {
  return FieldExtractor{f.position, f.bits, f.format == FieldFormat::UnsignedFraction};
}

// The crop function's truth table: entry x + 2y + 4z (the slab tests) is inside.
std::uint8_t crop_truth_table(const CropBox& c) {
  std::uint8_t t = 0;
  for (int e = 0; e < 8; ++e) {
    bool in[3];
    for (int a = 0; a < 3; ++a) in[a] = ((e >> a) & 1) != c.invert[a];
    bool p[3];
    for (int k = 0; k < 3; ++k) {
      const bool x = in[k], y = in[(k + 1) % 3];
      p[k] = c.pair == CropOp::And ? (x && y) : (x || y);
    }
    const bool f = c.combine == CropOp::And ? (p[0] && p[1] && p[2]) : (p[0] || p[1] || p[2]);
    if (f != c.invert_output) t = static_cast<std::uint8_t>(t | (1u << e));
  }
  return t;
}
}  // namespace

DatapathSetup make_datapath_setup(const Scene& s, const DatapathConfig& cfg) {
  cfg.validate();
  DatapathSetup p;
  p.cfg = cfg;
  p.view = derive_view(s);
  const ViewSetup& v = p.view;
  p.nx = v.permuted_dims[0];
  p.ny = v.permuted_dims[1];
  p.nz = v.permuted_dims[2];
  p.pf = cfg.position_frac;
  p.wb = cfg.weight_bits;
  p.up = cfg.interp_extra_frac;
  p.cf = cfg.color_frac;

  // Fields.
  p.field = extractor(s.fields[s.classification.field]);
  p.cls = s.classification;
  p.leaves = p.cls.leaves();
  for (const ClassLeaf& leaf : p.cls.more) p.leaf_fields.push_back(extractor(s.fields[leaf.field]));
  p.grad_field = extractor(s.fields[p.cls.shading_field()]);
  p.same_field = p.cls.shading_field() == p.cls.field;
  p.forward_gradient = s.gradient_filter == GradientFilter::ForwardDifference;

  // Classification.
  p.classify_first = s.classification.order == ClassifyOrder::ClassifyFirst;
  p.cf_weighted = s.classification.opacity_weighted;
  p.multi = p.leaves > 1 && !p.classify_first;
  const int in_frac = p.classify_first ? 0 : p.up;
  p.classifier = Classifier(s.classification.table, p.field.fraction, in_frac, p.cf);
  for (std::size_t l = 0; l < p.cls.more.size(); ++l)
    p.leaf_classifier.emplace_back(p.cls.more[l].table, p.leaf_fields[l].fraction, in_frac, p.cf);

  // Opacity correction: exponent Δ/Δ₀ as the golden defines it.
  double ref = s.opacity_correction.reference_spacing;
  if (!(ref > 0.0)) {
    ref = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 3; ++c) ref = std::min(ref, glm::length(dvec3(s.correction[c])));
  }
  p.correct = s.opacity_correction.enabled &&
              (s.blend.mode == BlendMode::FrontToBack || s.blend.mode == BlendMode::BackToFront);
  p.opacity =
      OpacityCorrector(p.correct, v.sample_spacing_object / ref, cfg.opacity_index_bits, p.cf);

  // Gradient correction and illumination.
  p.shade = s.shading.enabled;
  p.gcorr =
      GradientCorrector(v.gradient_correction, v.gradient_correction_diagonal, cfg.gcorr_frac);
  p.g_double = v.gradient_correction;
  const dmat4 world_to_image = s.camera.viewport * s.camera.projection * s.camera.view;
  const dvec3 ray_world = dvec3(glm::inverse(world_to_image) * dvec4(0.0, 0.0, 1.0, 0.0));
  p.phong = make_phong_terms(s.shading, -glm::normalize(ray_world), v.lighting_rotation);
  if (p.shade) p.rmap = ReflectanceMap(p.phong, cfg);
  auto reg = [&](double x) { return register_code(std::clamp(x, 0.0, 15.0), cfg.rmap_frac); };
  p.material = {reg(s.shading.material.emissive), reg(s.shading.material.diffuse),
                reg(s.shading.material.specular)};
  for (int k = 0; k < 3; ++k)
    p.spec_color[k] = register_code(std::max(0.0, s.shading.material.specular_color[k]), p.cf);

  // Gradient magnitude: world units per unit of G'·D (scale of G', of the extra fraction
  // bits, the 1/2 of the central difference and the value scale).
  p.gm = s.gradient_modulation;
  p.need_magnitude = p.gm.any() || s.filters.gradient_magnitude.enabled;
  if (p.need_magnitude) {
    const double value_scale = p.grad_field.fraction ? 1.0 / 65535.0 : 1.0;
    const double filter_scale = p.forward_gradient ? 1.0 : 0.5;
    const double scale =
        std::ldexp(filter_scale * value_scale, p.gcorr.exponent() - cfg.gcorr_frac - p.up);
    p.gmu = GradientMagnitudeUnit(scale, p.gm, cfg.gm_table_size);
  }
  const SampleFilters& sf = s.filters;
  FilterRegisters& fr = p.filters;
  fr.any = sf.any();
  fr.gm = sf.gradient_magnitude.enabled;
  fr.alpha = sf.sample_alpha.enabled;
  fr.acc = sf.accumulated_alpha.enabled;
  fr.face = sf.face;
  if (fr.gm) {
    fr.gm_lo = p.gmu.to_u(sf.gradient_magnitude.lo);
    fr.gm_hi = p.gmu.to_u(sf.gradient_magnitude.hi);
  }
  fr.alpha_lo = register_code(sf.sample_alpha.lo, p.cf);
  fr.alpha_hi = register_code(sf.sample_alpha.hi, p.cf);
  fr.acc_lo = register_code(sf.accumulated_alpha.lo, p.cf);
  fr.acc_hi = register_code(sf.accumulated_alpha.hi, p.cf);

  // Compositor and the depth of the far plane.
  p.comp = CompositorConfig::make(s, cfg);
  const dvec4 far4 = s.camera.viewport * dvec4(0.0, 0.0, 1.0, 1.0);
  p.depth_far = far4.z / far4.w;
  const std::int64_t dfull = (std::int64_t{1} << cfg.depth_bits) - 1;
  p.far_code = std::clamp<std::int64_t>(register_code(p.depth_far * double(dfull), 0), 0, dfull);

  // DDA registers (Fig. 6), rounded once by the host.
  p.ox = register_code(v.origin_xv, p.pf);
  p.oy = register_code(v.origin_yv, p.pf);
  p.oz = register_code(v.origin_zv, p.pf);
  p.dxx = register_code(v.dxv_xs, p.pf);
  p.dxy = register_code(v.dxv_ys, p.pf);
  p.dxz = register_code(v.dxv_zs, p.pf);
  p.dyx = register_code(v.dyv_xs, p.pf);
  p.dyy = register_code(v.dyv_ys, p.pf);
  p.dyz = register_code(v.dyv_zs, p.pf);
  p.dzz = register_code(v.dzv_zs, p.pf);
  p.d0 = register_code(v.depth0, cfg.depth_frac);
  p.dDx = register_code(v.dD_xs, cfg.depth_frac);
  p.dDy = register_code(v.dD_ys, cfg.depth_frac);
  p.dDz = register_code(v.dD_zs, cfg.depth_frac);
  p.zmax = static_cast<std::int64_t>(p.nz - 1) << p.pf;
  // Depth unit: the tests compare 24-bit codes (row 28), so depth_bits must be 24 with them.
  {
    const DepthBuffers& db = s.depth;
    DepthTestConfig& dk = p.depth;
    for (int k = 0; k < 2; ++k) {
      dk.test[k] = db.buffer[k].test;
      dk.write[k] = db.buffer[k].write;
    }
    dk.combine = db.combine;
    const bool btf = s.blend.mode == BlendMode::BackToFront;
    dk.depth_grows = btf ? p.dDz < 0 : p.dDz > 0;
    p.depth_in = !db.colour_in.empty();
    p.depth_back = !db.colour_back.empty();
    p.last_blend = db.last_blend;
    p.depth_layers = p.depth_in || p.depth_back;
    if ((dk.testing() || dk.writing()) && cfg.depth_bits != 24)
      fail("BadDatapath",
           "datapath: depth_bits = {} with depth buffers; their tests and writes take 24-bit codes",
           cfg.depth_bits);
  }
  const std::int64_t one = std::int64_t{1} << p.pf;
  p.xlo = p.ylo = 1 - one;
  p.xhi = p.nx * one - 1;
  p.yhi = p.ny * one - 1;
  p.border_edge = s.border.mode == BorderMode::Edge;
  const std::uint32_t bw = p.border_word = s.border.value;
  if (p.classify_first) {
    Rgba leaf[4];
    for (int l = 0; l < p.leaves; ++l) {
      const Classifier& cl = l == 0 ? p.classifier : p.leaf_classifier[std::size_t(l - 1)];
      leaf[l] = cl.lookup(l == 0 ? p.field(bw) : p.leaf_fields[std::size_t(l - 1)](bw));
    }
    Rgba c = combine_tree(p.cls, leaf, p.leaves, p.cf);
    if (p.cf_weighted)
      for (int k = 0; k < 3; ++k) c[k] = weight_color(c[3], c[k], p.cf);
    for (int k = 0; k < 4; ++k) p.border_record[k] = static_cast<std::int32_t>(c[k]);
  } else {
    p.border_record[0] = static_cast<std::int32_t>(p.field(bw)) << p.up;
    if (p.multi)
      for (int l = 1; l < p.leaves; ++l)
        p.border_record[l] = static_cast<std::int32_t>(p.leaf_fields[std::size_t(l - 1)](bw))
                             << p.up;
  }
  p.crop = s.crop.enabled;
  for (int a = 0; a < 3; ++a) {
    p.crop_lo[a] = register_code(s.crop.lo[a], p.pf);
    p.crop_hi[a] = register_code(s.crop.hi[a], p.pf);
  }
  p.crop_function = crop_truth_table(s.crop);
  if (s.cut_planes.size() > std::size_t(kMaxCutPlanes))
    fail("TooManyCutPlanes", "datapath setup: {} cut planes; the chip has {}", s.cut_planes.size(),
         kMaxCutPlanes);
  if (!s.cut_planes.empty() && p.pf > 24)
    fail("BadDatapath",
         "datapath: position_frac = {} with cut planes: the plane distance unit takes 8..24", p.pf);
  p.cut_planes = static_cast<int>(s.cut_planes.size());
  for (int k = 0; k < p.cut_planes; ++k) {
    const CutPlane& c = s.cut_planes[std::size_t(k)];
    CutPlaneRegisters& r = p.cut[k];
    const dvec3 n = c.normal();
    for (int a = 0; a < 3; ++a) r.n[a] = register_code(n[a], CutPlaneRegisters::kNormalFrac);
    r.d = register_code(c.d(), p.pf);
    r.t = register_code(c.thickness, p.pf);
    r.r = c.falloff > 0.0 ? register_code(1.0 / c.falloff, CutPlaneRegisters::kInvFalloffFrac) : 0;
    r.keep_inside = c.keep_inside;
  }
  return p;
}

DepthInputs depth_inputs(const Scene& scene, const DatapathSetup& setup) {
  DepthInputs in;
  const pipelines::DepthTestConfig& k = setup.depth;
  const std::size_t n = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
  for (int b = 0; b < 2; ++b) {
    if (!k.holds(b)) continue;  // read by the tests or written back
    const DepthBuffer& d = scene.depth.buffer[b];
    in.depth[b].resize(n);
    for (std::size_t i = 0; i < n; ++i) in.depth[b][i] = d.at(i);
  }
  auto layer = [&](const std::vector<double>& v, std::vector<std::int64_t>& out) {
    out.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = pipelines::layer_code(v[i], setup.cf);
  };
  layer(scene.depth.colour_in, in.colour_in);
  layer(scene.depth.colour_back, in.colour_back);
  return in;
}

}  // namespace vpsim::sequencer
