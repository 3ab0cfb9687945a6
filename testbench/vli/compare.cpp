// scene_differences: two scenes compared field by field (doubles exactly), for the round-trip
// tests. Written from sim/scene.h alone: it shares nothing with the YAML writer or reader.
// `source` and `hash` describe the text a scene was read from, not the scene, and are not
// compared; a disabled sample filter's bounds have no effect and no place in a scene file, so
// they are compared only while the filter is enabled.
#include <fmt/format.h>

#include "testbench/vli/vli.h"

namespace vpsim::vli {
namespace {

class Diff {
 public:
  std::vector<std::string> out;
  template <typename T>
  void eq(const std::string& what, const T& a, const T& b) {
    if (!(a == b)) out.push_back(what);
  }
  void m4(const std::string& what, const dmat4& a, const dmat4& b) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) eq(fmt::format("{}[{}][{}]", what, r, c), a[c][r], b[c][r]);
  }
  void v3(const std::string& what, const dvec3& a, const dvec3& b) {
    for (int i = 0; i < 3; ++i) eq(fmt::format("{}[{}]", what, i), a[i], b[i]);
  }
  void table(const std::string& what, const ClassTable& a, const ClassTable& b) {
    if (a.size() != b.size()) return out.push_back(what + ".size");
    for (int i = 0; i < a.size(); ++i) {
      const auto &x = a.entries[i], &y = b.entries[i];
      if (x.r != y.r || x.g != y.g || x.b != y.b || x.a != y.a)
        out.push_back(fmt::format("{}[{}]", what, i));
    }
  }
  void filter(const std::string& what, const FilterRange& a, const FilterRange& b) {
    eq(what + ".enabled", a.enabled, b.enabled);
    if (a.enabled && b.enabled) {
      eq(what + ".lo", a.lo, b.lo);
      eq(what + ".hi", a.hi, b.hi);
    }
  }
};

}  // namespace

std::vector<std::string> scene_differences(const Scene& a, const Scene& b) {
  Diff d;
  d.eq("name", a.name, b.name);
  if (!a.volume || !b.volume) {
    d.eq("volume (present)", a.volume != nullptr, b.volume != nullptr);
  } else if (a.volume != b.volume) {
    d.eq("volume.dims", a.volume->dims, b.volume->dims);
    d.eq("volume.word_bits", a.volume->word_bits, b.volume->word_bits);
    d.eq("volume.value_bits", a.volume->value_bits, b.volume->value_bits);
    d.eq("volume.words", a.volume->words, b.volume->words);
  }
  d.m4("correction", a.correction, b.correction);
  d.eq("fields.size", a.fields.size(), b.fields.size());
  for (std::size_t i = 0; i < std::min(a.fields.size(), b.fields.size()); ++i) {
    const std::string f = fmt::format("fields[{}]", i);
    d.eq(f + ".position", a.fields[i].position, b.fields[i].position);
    d.eq(f + ".bits", a.fields[i].bits, b.fields[i].bits);
    d.eq(f + ".format", a.fields[i].format, b.fields[i].format);
  }
  d.m4("camera.model", a.camera.model, b.camera.model);
  d.m4("camera.view", a.camera.view, b.camera.view);
  d.m4("camera.projection", a.camera.projection, b.camera.projection);
  d.m4("camera.viewport", a.camera.viewport, b.camera.viewport);
  d.eq("camera.width", a.camera.width, b.camera.width);
  d.eq("camera.height", a.camera.height, b.camera.height);
  const Classification &ca = a.classification, &cb = b.classification;
  d.eq("classification.order", ca.order, cb.order);
  d.eq("classification.field", ca.field, cb.field);
  d.eq("classification.opacity_weighted", ca.opacity_weighted, cb.opacity_weighted);
  d.table("classification.table", ca.table, cb.table);
  d.eq("classification.tables.size", ca.more.size(), cb.more.size());
  for (std::size_t i = 0; i < std::min(ca.more.size(), cb.more.size()); ++i) {
    d.eq(fmt::format("classification.tables[{}].field", i), ca.more[i].field, cb.more[i].field);
    d.table(fmt::format("classification.tables[{}].table", i), ca.more[i].table, cb.more[i].table);
  }
  for (int u = 0; u < 3; ++u)
    for (int c = 0; c < 4; ++c)
      d.eq(fmt::format("classification.ops[{}][{}]", u, c), ca.ops[u][c], cb.ops[u][c]);
  d.eq("classification.gradient_field", ca.gradient_field, cb.gradient_field);
  d.eq("shading.enabled", a.shading.enabled, b.shading.enabled);
  d.eq("shading.bidirectional", a.shading.bidirectional, b.shading.bidirectional);
  d.eq("shading.lights.size", a.shading.lights.size(), b.shading.lights.size());
  for (std::size_t i = 0; i < std::min(a.shading.lights.size(), b.shading.lights.size()); ++i) {
    d.v3(fmt::format("shading.lights[{}].direction", i), a.shading.lights[i].direction,
         b.shading.lights[i].direction);
    d.eq(fmt::format("shading.lights[{}].intensity", i), a.shading.lights[i].intensity,
         b.shading.lights[i].intensity);
  }
  const Material &ma = a.shading.material, &mb = b.shading.material;
  d.eq("shading.material.emissive", ma.emissive, mb.emissive);
  d.eq("shading.material.diffuse", ma.diffuse, mb.diffuse);
  d.eq("shading.material.specular", ma.specular, mb.specular);
  d.eq("shading.material.exponent", ma.exponent, mb.exponent);
  d.v3("shading.material.specular_color", ma.specular_color, mb.specular_color);
  d.eq("blend.mode", a.blend.mode, b.blend.mode);
  d.eq("blend.opacity_weighted", a.blend.opacity_weighted, b.blend.opacity_weighted);
  d.eq("blend.extremum_channel", a.blend.extremum_channel, b.blend.extremum_channel);
  d.eq("last_blend", a.depth.last_blend, b.depth.last_blend);
  for (int k = 0; k < 2; ++k) {
    const std::string n = fmt::format("depth_buffers.d{}", k);
    const DepthBuffer &x = a.depth.buffer[k], &y = b.depth.buffer[k];
    d.eq(n + ".test", x.test, y.test);
    d.eq(n + ".clear", x.clear, y.clear);
    d.eq(n + ".write", x.write, y.write);
    d.eq(n + ".codes", x.codes, y.codes);
  }
  d.eq("depth_buffers.combine", a.depth.combine, b.depth.combine);
  d.eq("colour_in", a.depth.colour_in, b.depth.colour_in);
  d.eq("colour_back", a.depth.colour_back, b.depth.colour_back);
  d.eq("ert.enabled", a.ert.enabled, b.ert.enabled);
  d.eq("ert.threshold", a.ert.threshold, b.ert.threshold);
  d.eq("opacity_correction.enabled", a.opacity_correction.enabled, b.opacity_correction.enabled);
  d.eq("opacity_correction.reference_spacing", a.opacity_correction.reference_spacing,
       b.opacity_correction.reference_spacing);
  d.eq("z_sampling", a.z_sampling, b.z_sampling);
  d.eq("crop.enabled", a.crop.enabled, b.crop.enabled);
  d.v3("crop.lo", a.crop.lo, b.crop.lo);
  d.v3("crop.hi", a.crop.hi, b.crop.hi);
  for (int k = 0; k < 3; ++k)
    d.eq(fmt::format("crop.invert[{}]", k), a.crop.invert[k], b.crop.invert[k]);
  d.eq("crop.pair", a.crop.pair, b.crop.pair);
  d.eq("crop.combine", a.crop.combine, b.crop.combine);
  d.eq("crop.invert_output", a.crop.invert_output, b.crop.invert_output);
  d.eq("cut_planes.size", a.cut_planes.size(), b.cut_planes.size());
  for (std::size_t k = 0; k < std::min(a.cut_planes.size(), b.cut_planes.size()); ++k) {
    const vpsim::CutPlane &ca = a.cut_planes[k], &cb = b.cut_planes[k];
    for (int i = 0; i < 4; ++i)
      d.eq(fmt::format("cut_planes[{}].plane[{}]", k, i), ca.plane[i], cb.plane[i]);
    d.eq(fmt::format("cut_planes[{}].thickness", k), ca.thickness, cb.thickness);
    d.eq(fmt::format("cut_planes[{}].falloff", k), ca.falloff, cb.falloff);
    d.eq(fmt::format("cut_planes[{}].keep_inside", k), ca.keep_inside, cb.keep_inside);
  }
  const GradientModulation &ga = a.gradient_modulation, &gb = b.gradient_modulation;
  d.eq("gradient_modulation.opacity", ga.opacity, gb.opacity);
  d.eq("gradient_modulation.emissive", ga.emissive, gb.emissive);
  d.eq("gradient_modulation.diffuse", ga.diffuse, gb.diffuse);
  d.eq("gradient_modulation.specular", ga.specular, gb.specular);
  d.eq("gradient_modulation.full_scale", ga.full_scale, gb.full_scale);
  d.eq("gradient_modulation.table", ga.table, gb.table);
  d.filter("filters.gradient_magnitude", a.filters.gradient_magnitude,
           b.filters.gradient_magnitude);
  d.filter("filters.sample_alpha", a.filters.sample_alpha, b.filters.sample_alpha);
  d.filter("filters.accumulated_alpha", a.filters.accumulated_alpha, b.filters.accumulated_alpha);
  d.eq("filters.face", a.filters.face, b.filters.face);
  d.eq("depth_output", a.depth_output, b.depth_output);
  d.eq("gradient_filter", a.gradient_filter, b.gradient_filter);
  d.eq("border.mode", a.border.mode, b.border.mode);
  d.eq("border.value", a.border.value, b.border.value);
  d.eq("active_subvolume.enabled", a.active.enabled, b.active.enabled);
  d.eq("active_subvolume.lo", a.active.lo, b.active.lo);
  d.eq("active_subvolume.hi", a.active.hi, b.active.hi);
  return d.out;
}

}  // namespace vpsim::vli
